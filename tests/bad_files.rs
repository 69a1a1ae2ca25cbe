//! Malformed scenario, aircraft, mission and parameter files, as a user makes them:
//! each gets an error that names the file, the key (or line) and the reason, and exit
//! code 2, never a panic.

use std::path::PathBuf;
use std::process::Command;

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("morphsim-bad-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const GOOD_SCENARIO: &str = "name = \"x\"\nduration_s = 10.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\nxi = 0.0\n";

/// (file name, contents, command line with `{}` for the file, what stderr must name).
fn cases() -> Vec<(&'static str, String, &'static [&'static str], &'static [&'static str])> {
    let aircraft = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/sim/aircraft/default.toml")).unwrap();
    const FLY: &[&str] = &["fly", "{}"];
    const TRIM: &[&str] = &["trim", "--aircraft", "{}"];
    const SERVE_SCENARIO: &[&str] =
        &["serve", "--listen", "127.0.0.1:0", "--tcp", "127.0.0.1:0", "--out", "127.0.0.1:9", "--scenario", "{}"];
    const SERVE_PARAMS: &[&str] =
        &["serve", "--listen", "127.0.0.1:0", "--tcp", "127.0.0.1:0", "--out", "127.0.0.1:9", "--params", "{}"];
    const SERVE_STRICT: &[&str] = &[
        "serve",
        "--listen",
        "127.0.0.1:0",
        "--tcp",
        "127.0.0.1:0",
        "--out",
        "127.0.0.1:9",
        "--params-strict",
        "--params",
        "{}",
    ];
    vec![
        ("syntax.toml", "name = \"x\"\nduration_s = \n".into(), FLY, &["line 2"]),
        ("type.toml", GOOD_SCENARIO.replace("10.0", "\"ten\""), FLY, &["duration_s", "invalid type"]),
        ("typo.toml", GOOD_SCENARIO.replace("duration_s", "duraton_s"), FLY, &["duraton_s", "unknown field"]),
        ("nan.toml", GOOD_SCENARIO.replace("5000.0", "nan"), FLY, &["initial.altitude_m"]),
        ("range.toml", GOOD_SCENARIO.replace("xi = 0.0", "xi = 3.0"), FLY, &["initial.xi"]),
        ("negative.toml", GOOD_SCENARIO.replace("10.0", "-1.0"), FLY, &["duration_s"]),
        (
            "steps.toml",
            format!("{}\n[integration]\nstep_s = 1e-9\noutput_step_s = 0.1\n", GOOD_SCENARIO.replace("10.0", "86400.0")),
            FLY,
            &["duration_s", "integration.step_s", "at most"],
        ),
        ("served.toml", GOOD_SCENARIO.replace("40.0", "inf"), SERVE_SCENARIO, &["initial.airspeed_mps"]),
        ("home-lat.toml", GOOD_SCENARIO.replace("name = \"x\"\n", "name = \"x\"\nhome = \"95,8.5,488,0\"\n"), FLY, &["home", "latitude 95"]),
        (
            "home-lon.toml",
            GOOD_SCENARIO.replace("name = \"x\"\n", "name = \"x\"\nhome = \"47.4,500,488,0\"\n"),
            SERVE_SCENARIO,
            &["home", "longitude 500"],
        ),
        ("runway.toml", format!("{GOOD_SCENARIO}\n[runway]\nwidth_m = -30.0\n"), FLY, &["runway.width_m", "must be in"]),
        ("runway-key.toml", format!("{GOOD_SCENARIO}\n[runway]\nlenght_m = 500.0\n"), FLY, &["lenght_m", "unknown field"]),
        ("empty.toml", String::new(), FLY, &["missing field"]),
        ("plane.toml", aircraft.replace("span_max_m = 12.0", "span_max_m = 5.0"), TRIM, &["span_max_m"]),
        ("plane-nan.toml", aircraft.replace("span_max_m = 12.0", "span_max_m = nan"), TRIM, &["span_max_m"]),
        ("plane-syntax.toml", aircraft.replacen('=', "", 1), TRIM, &["line"]),
        ("not-json.plan", "not json".into(), FLY, &["not JSON"]),
        (
            "pole.plan",
            r#"{"fileType": "Plan", "mission": {"plannedHomePosition": [95, 8.5, 488], "items": []}}"#.into(),
            FLY,
            &["plannedHomePosition", "latitude 95"],
        ),
        ("lon.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.4\t500\t488\t1\n".into(), FLY, &["line 2", "longitude 500"]),
        (
            "bad-item.plan",
            r#"{"fileType": "Plan", "mission": {"items": [{"type":"SimpleItem","command":16,"frame":3,"params":[0,0,0,null,47.4,8.5,"x"]}]}}"#
                .into(),
            FLY,
            &["mission.items[0]", "params[6]"],
        ),
        (
            "unsupported.plan",
            r#"{"fileType": "Plan", "mission": {"items": [{"type":"SimpleItem","command":21,"frame":3,"params":[0,0,0,0,47.4,8.5,50]}]}}"#
                .into(),
            FLY,
            &["21"],
        ),
        ("bad.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.4\t8.5\t488\t1\n1\t0\t3\t16\t0\t0\t0\t0\t47.4\tabc\t100\t1\n".into(), FLY, &["line 3", "abc"]),
        ("short.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.4\t8.5\t488\t1\n1\t0\t3\t16\t0\t0\n".into(), FLY, &["line 3", "fields"]),
        ("unknown.parm", "AIRSPEED_CRUISE 42\nNO_SUCH 1\n".into(), SERVE_STRICT, &[":2", "NO_SUCH", "--params-strict"]),
        // morphsim's names before it took ArduPlane 4.5's are refused, naming the new one.
        ("renamed.parm", "ARSPD_CRUISE 42\n".into(), SERVE_PARAMS, &[":1", "ARSPD_CRUISE is now AIRSPEED_CRUISE"]),
        ("renamed.toml", format!("{GOOD_SCENARIO}[params]\nFS_GCS_ENABLE = 1\n"), FLY, &["FS_GCS_ENABLE is now FS_GCS_ENABL", "FS_LONG_ACTN"]),
        ("renamed-served.toml", format!("{GOOD_SCENARIO}[params]\nCLMB_RATE_MAX = 2\n"), SERVE_SCENARIO, &["CLMB_RATE_MAX is now TECS_CLMB_MAX"]),
        ("range.parm", "AIRSPEED_CRUISE 420\n".into(), SERVE_PARAMS, &[":1", "AIRSPEED_CRUISE", "outside"]),
        ("shape.parm", "AIRSPEED_CRUISE\n".into(), SERVE_PARAMS, &[":1", "NAME VALUE"]),
        ("nan.parm", "AIRSPEED_CRUISE nan\n".into(), SERVE_PARAMS, &[":1", "finite"]),
    ]
}

#[test]
fn malformed_files_name_file_key_and_reason_and_exit_2() {
    let dir = scratch();
    let mut failures = Vec::new();
    for (name, contents, args, needles) in cases() {
        let path = dir.join(name);
        std::fs::write(&path, contents).unwrap();
        let args: Vec<String> = args.iter().map(|a| a.replace("{}", path.to_str().unwrap())).collect();
        let out = Command::new(env!("CARGO_BIN_EXE_morphsim"))
            .args(&args)
            .args(if args[0] == "fly" { vec!["--out".to_owned(), dir.join("out").display().to_string()] } else { vec![] })
            .output()
            .expect("morphsim runs");
        let err = String::from_utf8_lossy(&out.stderr);
        if out.status.code() != Some(2) {
            failures.push(format!("{name}: exit {:?}, expected 2: {err}", out.status.code()));
        }
        if err.contains("panicked") {
            failures.push(format!("{name}: panicked: {err}"));
        }
        for needle in std::iter::once(&name).chain(needles) {
            if !err.contains(needle) {
                failures.push(format!("{name}: stderr does not name {needle:?}: {err}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn missing_and_unreadable_files_exit_2() {
    for args in [
        vec!["fly", "does-not-exist.toml"],
        vec!["trim", "--aircraft", "does-not-exist.toml"],
        vec!["serve", "--listen", "127.0.0.1:0", "--tcp", "127.0.0.1:0", "--params", "does-not-exist.parm"],
        vec!["serve", "--listen", "127.0.0.1:0", "--tcp", "127.0.0.1:0", "--scenario", "does-not-exist.toml"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_morphsim")).args(&args).output().expect("morphsim runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("does-not-exist"), "{args:?}: {err}");
    }
}
