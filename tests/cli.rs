//! The command line as a user meets it: machine-readable output, exit codes,
//! and errors that name the file and the key.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn morphsim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphsim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("morphsim runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("morphsim-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One `<testcase>` of junit.xml.
#[derive(Debug, PartialEq)]
struct Case {
    classname: String,
    name: String,
    /// The `<failure message>`, if it failed.
    failure: Option<String>,
}

/// junit.xml read by a real XML parser (Python's xml.etree, which rejects any
/// malformed document); checks the totals against the cases.
fn junit_cases(path: &Path) -> Vec<Case> {
    const SCRIPT: &str = r#"
import json, sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "testsuites", root.tag
cases = []
for suite in root.findall("testsuite"):
    mine = suite.findall("testcase")
    assert int(suite.get("tests")) == len(mine)
    assert int(suite.get("failures")) == sum(c.find("failure") is not None for c in mine)
    for c in mine:
        f = c.find("failure")
        cases.append({"classname": c.get("classname"), "name": c.get("name"), "failure": None if f is None else f.get("message")})
assert int(root.get("tests")) == len(cases)
print(json.dumps(cases))
"#;
    let out =
        Command::new("python3").args(["-c", SCRIPT]).arg(path).output().expect("python3 runs (tests/run-all.sh needs it too)");
    assert!(out.status.success(), "junit.xml does not parse: {}", String::from_utf8_lossy(&out.stderr));
    let cases: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = |v: &serde_json::Value| v.as_str().unwrap().to_owned();
    cases
        .as_array()
        .unwrap()
        .iter()
        .map(|c| Case {
            classname: text(&c["classname"]),
            name: text(&c["name"]),
            failure: c["failure"].as_str().map(str::to_owned),
        })
        .collect()
}

#[test]
fn trim_json_has_the_documented_shape_and_matches_the_paper() {
    let out = morphsim(&["trim", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["altitude_m"], 5000.0);
    assert_eq!(v["airspeed_mps"], 40.0);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 11);
    for p in points {
        let err = |a: &str, b: &str| (p[a].as_f64().unwrap() - p[b].as_f64().unwrap()).abs();
        assert!(err("alpha_deg", "paper_alpha_deg") < 0.05);
        assert!(err("elevator_deg", "paper_elevator_deg") < 0.1);
        assert!(err("throttle_pct", "paper_throttle_pct") < 0.2);
        assert_eq!(p["theta_deg"], p["alpha_deg"], "level flight: theta = alpha");
    }
}

#[test]
fn lpv_json_reports_matrices_residual_and_named_modes() {
    let out = morphsim(&["lpv", "--sample-time", "0.1", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["continuous"].as_array().unwrap().len(), 2, "A0 and A1");
    assert_eq!(v["discrete"].as_array().unwrap().len(), 11);
    assert!(v["residual"]["max_relative_a"].as_f64().unwrap() < 0.05);
    let names: Vec<&str> = v["modes"][0]["modes"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert!(names.contains(&"short period") && names.contains(&"phugoid"), "{names:?}");
}

#[test]
fn model_check_flight_writes_csv_and_summary_and_passes() {
    let dir = scratch("model-check");
    let out = morphsim(&["fly", "missions/paper/model-check.toml", "--controller", "open-loop", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "time_s",
        "xi",
        "airspeed_mps",
        "alpha_deg",
        "theta_deg",
        "pitch_rate_dps",
        "altitude_m",
        "elevator_deg",
        "throttle_pct",
        "lpv_alpha_deg",
    ] {
        assert!(header.split(',').any(|c| c == col), "missing column {col}");
    }
    assert_eq!(csv.lines().count(), 1 + 701, "one row per 0.1 s over 70 s, plus t = 0");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let lpv = &summary["controllers"]["open-loop"]["lpv_difference"];
    assert!(lpv["whole_run"]["max_abs"]["altitude_m"].as_f64().unwrap() > 0.0);
    assert_eq!(lpv["window_s"], 30.0);
    assert_eq!(summary["passed"], true);

    let cases = junit_cases(&dir.join("junit.xml"));
    let names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "pass[0].completes",
            "pass[0].lpv_agreement",
            "no_stall",
            "no_departure",
            "no_overspeed",
            "no_hard_landing",
            "stays_valid",
            "no_refused_item",
            "lifts_off_within_runway",
            "no_runway_excursion",
            "touchdown_on_runway",
            "touchdown_aligned"
        ]
    );
    assert!(cases.iter().all(|c| c.classname == "model-check.open-loop" && c.failure.is_none()), "{cases:?}");
    for col in [
        "north_m",
        "east_m",
        "lat_deg",
        "lon_deg",
        "heading_deg",
        "bank_deg",
        "gyro_x_dps",
        "gyro_y_dps",
        "gyro_z_dps",
        "accel_x_mps2",
        "accel_y_mps2",
        "accel_z_mps2",
        "sideslip_deg",
    ] {
        assert!(header.split(',').any(|c| c == col), "missing column {col}");
    }
    for png in ["morph.png", "inputs.png", "states.png", "track.png", "altitude.png"] {
        let bytes = std::fs::read(dir.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png} is a PNG");
    }
}

#[test]
fn the_scenario_built_to_fail_fails_on_exactly_its_criterion() {
    let dir = scratch("must-fail");
    let out = morphsim(&["fly", "missions/tests/must-fail.toml", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let cases = junit_cases(&dir.join("junit.xml"));
    let failed: Vec<&Case> = cases.iter().filter(|c| c.failure.is_some()).collect();
    assert_eq!(failed.len(), 1, "{cases:?}");
    assert_eq!((failed[0].classname.as_str(), failed[0].name.as_str()), ("must-fail.mpc", "pass[1].airspeed_band_mps"));
    // The message gives the measured range against the band.
    let message = failed[0].failure.as_deref().unwrap();
    assert!(message.contains("outside [39.5, 40.5]"), "{message}");
    let passed: Vec<&str> = cases.iter().filter(|c| c.failure.is_none()).map(|c| c.name.as_str()).collect();
    for name in ["pass[0].completes", "pass[0].waypoints_reached", "pass[0].altitude_band_m", "pass[0].max_fallbacks"] {
        assert!(passed.contains(&name), "{name} should pass: {cases:?}");
    }
}

/// A flight a real aircraft could not fly does not pass: the scenario built to
/// stall fails `no_stall` by name, and passes only where it waives it with a reason.
#[test]
fn a_stall_fails_no_stall_unless_waived_with_a_reason() {
    let dir = scratch("stall");
    let out = morphsim(&["fly", "missions/tests/stall.toml", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    let cases = junit_cases(&dir.join("junit.xml"));
    let failed: Vec<&str> = cases.iter().filter(|c| c.failure.is_some()).map(|c| c.name.as_str()).collect();
    assert_eq!(failed, ["no_stall"], "{cases:?}");
    let message = cases.iter().find(|c| c.name == "no_stall").and_then(|c| c.failure.as_deref()).unwrap();
    assert!(message.contains("STALL: AoA"), "{message}");

    let dir = scratch("stall-waived");
    let out = morphsim(&["fly", "missions/tests/stall-waived.toml", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stdout));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let criteria = summary["controllers"]["open-loop"]["criteria"].as_array().unwrap();
    let no_stall = criteria.iter().find(|c| c["name"] == "no_stall").unwrap();
    let detail = no_stall["detail"].as_str().unwrap();
    assert!(detail.starts_with("waived (built to show a stall)") && detail.contains("1 stall(s)"), "{detail}");

    let bad = dir.join("bad-waiver.toml");
    let text = std::fs::read_to_string("missions/tests/stall-waived.toml").unwrap();
    for (waiver, key) in [("no_stall = \"  \"", "waive.no_stall"), ("completes = \"no\"", "waive.completes")] {
        std::fs::write(&bad, text.replace("no_stall = \"built to show a stall\"", waiver)).unwrap();
        let out = morphsim(&["fly", bad.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(key), "{err}");
    }
}

/// A landing the gear cannot take does not pass: the 12 deg glide path flown
/// without a flare fails `no_hard_landing`, and only it, with the sink rate named.
#[test]
fn a_too_steep_landing_fails_no_hard_landing() {
    let dir = scratch("steep-landing");
    let out = morphsim(&["fly", "missions/tests/steep-landing.toml", "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    let cases = junit_cases(&dir.join("junit.xml"));
    let failed: Vec<&str> = cases.iter().filter(|c| c.failure.is_some()).map(|c| c.name.as_str()).collect();
    assert_eq!(failed, ["no_hard_landing"], "{cases:?}");
    let message = cases.iter().find(|c| c.name == "no_hard_landing").and_then(|c| c.failure.as_deref()).unwrap();
    assert!(message.contains("HARD LANDING: sink"), "{message}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let landing = &summary["controllers"]["mpc"]["landings"][0];
    assert!(landing["hard"] == true && landing["sink_rate_mps"].as_f64().unwrap() > 3.05, "{landing}");
}

#[test]
fn bad_files_get_a_named_error_and_exit_code_2() {
    let dir = scratch("bad");
    let scenario = dir.join("bad.toml");
    std::fs::write(&scenario, "name = \"x\"\nduration_s = 10.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\nxi = 3.0\n")
        .unwrap();
    let out = morphsim(&["fly", scenario.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("initial.xi") && err.contains("bad.toml"), "{err}");

    let aircraft = dir.join("plane.toml");
    let text = std::fs::read_to_string("sim/aircraft/default.toml").unwrap().replace("span_max_m = 12.0", "span_max_m = 5.0");
    std::fs::write(&aircraft, text).unwrap();
    let out = morphsim(&["trim", "--aircraft", aircraft.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(err.contains("span_max_m") && err.contains("plane.toml"), "{err}");

    let out = morphsim(&["fly", "does-not-exist.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does-not-exist.toml"));

    // A home off the globe, on the command line.
    for (home, named) in [("95,8.5,488,0", "latitude 95"), ("47.4,500,488,0", "longitude 500")] {
        let out = morphsim(&["serve", "--listen", "127.0.0.1:0", "--home", home]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("--home") && err.contains(named), "{err}");
    }
}

/// Peak resident memory, KiB, of `morphsim args` (getrusage of the child, through
/// Python's resource module: the workspace forbids the unsafe a wait4 would need).
fn peak_rss_kib(args: &[&str]) -> u64 {
    const SCRIPT: &str = r#"
import resource, subprocess, sys
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
if r.returncode != 0:
    sys.exit(r.stderr.decode())
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"#;
    let out = Command::new("python3")
        .args(["-c", SCRIPT, env!("CARGO_BIN_EXE_morphsim")])
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("python3 runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
}

/// A flight's memory does not grow with its length: the same flight over 10 min and
/// over 70 min (6 000 and 42 000 integration steps) peaks within 3 MiB of each other
/// (what grows is 8 bytes of solve time per controller step: 0.3 MB here). A record
/// of every step, as before, added 10 MB (measured: 1 h 25.6 MB, 6 h 82.8 MB; now
/// 14.5 MB and 16.8 MB).
#[test]
fn a_longer_flight_takes_no_more_memory() {
    let dir = scratch("memory");
    // 70 minutes of cruise at 32 kW needs more than the default 21.6 kWh pack.
    let peak_kib = |minutes: u32| {
        let scenario = dir.join(format!("long-{minutes}.toml"));
        std::fs::write(
            &scenario,
            format!(
                "name = \"long\"\nduration_s = {}.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n\
                 [integration]\nstep_s = 0.1\noutput_step_s = 60.0\n[params]\nBATT_CAPACITY = 150000.0\n",
                minutes * 60
            ),
        )
        .unwrap();
        let out = dir.join(format!("out-{minutes}"));
        let kib = peak_rss_kib(&["fly", scenario.to_str().unwrap(), "--controller", "lqr", "--out", out.to_str().unwrap()]);
        let rows = std::fs::read_to_string(out.join("timeseries.csv")).unwrap().lines().count();
        assert_eq!(rows, 1 + minutes as usize + 1, "a row a minute, t = 0 included");
        kib
    };
    let (short, long) = (peak_kib(10), peak_kib(70));
    eprintln!("peak RSS: 10 min {short} KiB, 70 min {long} KiB");
    assert!(long < short + 3072, "10 min: {short} KiB, 70 min: {long} KiB");
}

#[test]
fn a_failing_criterion_exits_1() {
    let dir = scratch("fail");
    let scenario = dir.join("strict.toml");
    let text = std::fs::read_to_string("missions/paper/model-check.toml")
        .unwrap()
        .replace("airspeed_mps = 0.4, alpha_deg", "airspeed_mps = 0.0001, alpha_deg");
    std::fs::write(&scenario, text).unwrap();
    let out = morphsim(&["fly", scenario.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    assert!(String::from_utf8_lossy(&out.stdout).contains("lpv_agreement"));
}

#[test]
fn sweep_writes_a_row_per_flight_in_grid_order() {
    let dir = scratch("sweep");
    // Two open-loop flights of 70 s: the model check with 1 deg and 3 deg of elevator pulse.
    let out = morphsim(&[
        "sweep",
        "missions/paper/model-check.toml",
        "--set",
        "input_offset[0].elevator_deg=1..3:2",
        "--jobs",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "failures are data: {}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| rows[0].iter().position(|c| *c == name).unwrap_or_else(|| panic!("no column {name}: {:?}", rows[0]));
    assert_eq!(rows.len(), 1 + 2, "{csv}");
    let (key, passed, failed, dh) =
        (col("input_offset[0].elevator_deg"), col("passed"), col("failed_criteria"), col("max_abs_dev_altitude_m"));
    assert_eq!((rows[1][key], rows[2][key]), ("1", "3"));
    assert_eq!(rows[1][col("controller")], "open-loop");
    assert_eq!(rows[1][col("seed")], "0");
    // 1 deg is the scenario as written (it passes); 3 deg leaves the LPV bounds.
    assert_eq!((rows[1][passed], rows[1][failed]), ("true", ""));
    assert_eq!((rows[2][passed], rows[2][failed]), ("false", "pass[0].lpv_agreement"));
    let h = |r: usize| rows[r][dh].parse::<f64>().unwrap();
    assert!(h(2) > h(1) && h(1) > 0.0, "a larger pulse drifts further: {} vs {}", h(2), h(1));
    let png = std::fs::read(dir.join("sweep.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    assert!(!dir.join("flights").exists(), "per-flight outputs are off by default");
}

#[test]
fn sweep_seeds_are_a_monte_carlo_over_the_gusts() {
    let dir = scratch("sweep-seeds");
    let scenario = dir.join("gusty.toml");
    std::fs::write(
        &scenario,
        "name = \"gusty\"\nduration_s = 10.0\nseed = 5\ncontrollers = [\"lqr\"]\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n\
         [[disturbance]]\nkind = \"gust\"\nlift_sigma_n = 80.0\nmoment_sigma_nm = 40.0\ncorrelation_time_s = 1.0\n",
    )
    .unwrap();
    let sweep = |out: &Path| {
        let args = ["sweep", scenario.to_str().unwrap(), "--set", "initial.xi=1", "--seeds", "2", "--out", out.to_str().unwrap()];
        let run = morphsim(&args);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        std::fs::read_to_string(out.join("sweep.csv")).unwrap()
    };
    let csv = sweep(&dir);
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert_eq!((rows[0][1], rows[1][1]), ("5", "6"), "seeds count up from the scenario's");
    assert_ne!(rows[0][4..9], rows[1][4..9], "another seed, other gusts: {csv}");
    assert_eq!(csv, sweep(&dir.join("again")), "each seed replays bit for bit");
}

#[test]
fn sweep_refuses_bad_keys_with_exit_2_naming_them() {
    let dir = scratch("sweep-bad");
    for (set, named) in [
        ("disturbance[4].lift_n=1..2:1", "disturbance[4].lift_n"),
        ("initial.airspeed=30..40:5", "airspeed"),
        ("name=1", "name"),
        ("initial.xi=0..2:1", "initial.xi"),
        ("initial.xi=1..0:0.5", "END must be >= START"),
    ] {
        let out = morphsim(&["sweep", "missions/paper/model-check.toml", "--set", set, "--out", dir.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(named), "{set}: the error should name {named}: {err}");
    }
    assert!(!dir.join("sweep.csv").exists(), "nothing flies on bad input");
}

/// `morphsim serve` on an ephemeral port with `extra` arguments, stderr piped; returns
/// once it logged that it serves, with what it logged so far.
fn serve_started(extra: &[&str]) -> (std::process::Child, std::io::BufReader<std::process::ChildStderr>, String) {
    use std::io::BufRead as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_morphsim"))
        .args(["serve", "--listen", "127.0.0.1:0", "--tcp", "127.0.0.1:0", "--out", "127.0.0.1:9", "--speedup", "4"])
        .args(extra)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("serve starts");
    let mut stderr = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut logged = String::new();
    while !logged.contains("serving MAVLink") {
        let mut line = String::new();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "serve ended before serving: {logged}");
        logged.push_str(&line);
    }
    (child, stderr, logged)
}

fn signal(child: &std::process::Child, name: &str) {
    let status = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().expect("kill runs");
    assert!(status.success());
}

/// Waits at most `within` for the child to end.
fn wait_within(child: &mut std::process::Child, within: std::time::Duration) -> Option<std::process::ExitStatus> {
    let deadline = std::time::Instant::now() + within;
    while std::time::Instant::now() < deadline {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

#[test]
fn a_closed_stderr_is_counted_and_the_run_ends_cleanly_with_its_summary() {
    let dir = scratch("closed-stderr");
    let summary = dir.join("run.summary.json");
    let _ = std::fs::remove_file(&summary);
    let (mut child, stderr, logged) = serve_started(&["--summary", summary.to_str().unwrap()]);
    assert!(!logged.contains('\u{1b}'), "colour codes on a stderr that is not a terminal: {logged:?}");
    // The log collector goes away: every further log line meets EPIPE.
    drop(stderr);
    std::thread::sleep(std::time::Duration::from_millis(300));
    signal(&child, "TERM");
    let status = wait_within(&mut child, std::time::Duration::from_secs(20)).expect("serve stops");
    assert!(status.success(), "{status:?}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).expect("summary written")).unwrap();
    assert!(v["log_write_errors"].as_u64().unwrap() > 0, "{v}");
}

#[test]
fn sighup_stops_serve_like_sigterm() {
    let dir = scratch("sighup");
    let summary = dir.join("run.summary.json");
    let _ = std::fs::remove_file(&summary);
    let (mut child, _stderr, _) = serve_started(&["--summary", summary.to_str().unwrap()]);
    signal(&child, "HUP");
    let status = wait_within(&mut child, std::time::Duration::from_secs(20)).expect("serve stops");
    assert!(status.success(), "{status:?}");
    assert!(summary.exists(), "no run summary after SIGHUP");
}

#[test]
fn an_unwritable_summary_path_is_refused_at_the_start() {
    let dir = scratch("summary-path");
    let bad = dir.join("no-such-dir").join("run.summary.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_morphsim"))
        .args([
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--tcp",
            "127.0.0.1:0",
            "--out",
            "127.0.0.1:9",
            "--summary",
            bad.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let status = wait_within(&mut child, std::time::Duration::from_secs(10)).expect("refused at once, not after the run");
    assert_eq!(status.code(), Some(2));
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(err.contains("run.summary.json"), "{err}");
}

#[test]
fn a_lost_tlog_is_reported_and_serve_exits_non_zero() {
    let dir = scratch("tlog-full");
    let summary = dir.join("run.summary.json");
    let _ = std::fs::remove_file(&summary);
    let (mut child, mut stderr, _) = serve_started(&["--tlog", "/dev/full", "--summary", summary.to_str().unwrap()]);
    // The tlog is flushed every second: let it fail.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    signal(&child, "TERM");
    let mut logged = String::new();
    std::io::Read::read_to_string(&mut stderr, &mut logged).unwrap();
    let status = wait_within(&mut child, std::time::Duration::from_secs(20)).expect("serve stops");
    assert!(!status.success(), "a lost tlog must not exit 0");
    assert!(logged.contains("ERROR") && logged.contains("tlog"), "{logged}");
    assert!(logged.contains("/dev/full is incomplete"), "{logged}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).expect("summary written")).unwrap();
    assert!(v["tlog_errors"].as_u64().unwrap() > 0, "{v}");
}

#[test]
fn an_os_error_is_said_once() {
    let taken = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let out = morphsim(&["serve", "--listen", &addr, "--out", "127.0.0.1:9"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&addr), "{err}");
    assert_eq!(err.matches("os error").count(), 1, "{err}");
}

/// Three shards flown as separate processes merge into the unsharded run's
/// sweep.csv byte for byte (and a sweep.png); the merge refuses a set that
/// misses or repeats a shard, or mixes in a shard of another sweep, naming them.
#[test]
fn sweep_shards_merge_into_the_unsharded_csv() {
    let dir = scratch("sweep-shards");
    let sweep = |set: &str, out: &Path, shard: Option<&str>| {
        let mut args =
            vec!["sweep", "missions/paper/model-check.toml", "--set", set, "--jobs", "1", "--out", out.to_str().unwrap()];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let run = morphsim(&args);
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
        String::from_utf8_lossy(&run.stdout).into_owned()
    };
    // Four open-loop flights: shard 0 of 3 gets plans 0 and 3.
    let set = "input_offset[0].elevator_deg=1..2.5:0.5";
    let said = sweep(set, &dir.join("all"), None);
    assert!(said.contains("flights/s"), "{said}");
    let timing: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("all/sweep-timing.json")).unwrap()).unwrap();
    assert_eq!(timing["flights"], 4);
    assert!(timing["flights_per_s"].as_f64().unwrap() > 0.0);
    let shard_dirs: Vec<PathBuf> = (0..3).map(|k| dir.join(format!("shard{k}"))).collect();
    let children: Vec<_> = shard_dirs
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let shard = format!("{k}/3");
            let args = ["sweep", "missions/paper/model-check.toml", "--set", set, "--jobs", "1", "--shard", &shard, "--out"];
            Command::new(env!("CARGO_BIN_EXE_morphsim"))
                .args(args)
                .arg(d)
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .output()
                .expect("morphsim runs")
        })
        .collect();
    for c in &children {
        assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    }
    assert!(!shard_dirs[0].join("sweep.csv").exists(), "a shard writes shard.json only");
    let merge = |dirs: &[&Path], out: &Path| {
        let mut args = vec!["sweep".to_owned(), "merge".to_owned()];
        args.extend(dirs.iter().map(|d| d.to_str().unwrap().to_owned()));
        args.extend(["--out".to_owned(), out.to_str().unwrap().to_owned()]);
        morphsim(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let [s0, s1, s2] = [&shard_dirs[0], &shard_dirs[1], &shard_dirs[2]].map(|p| p.as_path());
    let merged = merge(&[s2, s0, s1], &dir.join("merged"));
    assert!(merged.status.success(), "{}", String::from_utf8_lossy(&merged.stderr));
    let csv = |d: &str| std::fs::read(dir.join(d).join("sweep.csv")).unwrap();
    assert_eq!(csv("merged"), csv("all"), "the merge writes the unsharded CSV byte for byte");
    assert_eq!(&std::fs::read(dir.join("merged/sweep.png")).unwrap()[..4], b"\x89PNG");
    let refused = |dirs: &[&Path], says: &str| {
        let out = merge(dirs, &dir.join("refused"));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(says), "expected `{says}` in: {err}");
    };
    refused(&[s0, s2], "missing shard(s) 1/3");
    refused(&[s0, s1, s1, s2], "duplicated: shard 1/3");
    // Another grid is another sweep, even for the same shard count.
    sweep("input_offset[0].elevator_deg=1..2:0.5", &dir.join("other"), Some("1/3"));
    refused(&[s0, &dir.join("other"), s2], "not the same scenario");
    assert!(!dir.join("refused/sweep.csv").exists());
}

#[test]
fn log_format_json_writes_one_json_object_a_line_and_the_summary_as_fields() {
    let (mut child, mut stderr, mut logged) = serve_started(&["--log-format", "json"]);
    // Serving starts before the first step: give it simulated time to count.
    std::thread::sleep(std::time::Duration::from_secs(1));
    signal(&child, "TERM");
    std::io::Read::read_to_string(&mut stderr, &mut logged).unwrap();
    let status = wait_within(&mut child, std::time::Duration::from_secs(20)).expect("serve stops");
    assert!(status.success(), "{status:?}: {logged}");
    let lines: Vec<serde_json::Value> =
        logged.lines().map(|line| serde_json::from_str(line).unwrap_or_else(|e| panic!("not JSON ({e}): {line:?}"))).collect();
    for v in &lines {
        assert!(v["level"].is_string() && v["fields"]["message"].is_string(), "{v}");
    }
    let summary = lines.iter().find(|v| v["fields"]["message"] == "run summary").expect("a run summary line");
    assert!(summary["fields"]["sim_s"].as_f64().unwrap() > 0.0, "{summary}");
}

#[test]
fn quiet_serve_logs_no_info_lines_and_no_summary_table() {
    let dir = scratch("quiet");
    let tlog = dir.join("run.tlog");
    let summary = dir.join("run.summary.json");
    let _ = std::fs::remove_file(&tlog);
    let _ = std::fs::remove_file(&summary);
    let mut child = Command::new(env!("CARGO_BIN_EXE_morphsim"))
        .args(["serve", "--listen", "127.0.0.1:0", "--tcp", "127.0.0.1:0", "--out", "127.0.0.1:9", "--speedup", "4", "--quiet"])
        .args(["--tlog", tlog.to_str().unwrap(), "--summary", summary.to_str().unwrap()])
        .env("RUST_LOG", "info")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("serve starts");
    // Nothing is logged to say it serves: the tlog, flushed every second, says it.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while std::fs::metadata(&tlog).map_or(0, |m| m.len()) == 0 {
        assert!(std::time::Instant::now() < deadline, "serve never wrote its tlog");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    signal(&child, "TERM");
    let mut logged = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut logged).unwrap();
    let status = wait_within(&mut child, std::time::Duration::from_secs(20)).expect("serve stops");
    assert!(status.success(), "{status:?}: {logged}");
    assert!(!logged.contains("INFO") && !logged.contains("run summary"), "{logged}");
    assert!(summary.exists(), "the summary file is written when quiet too");
}
