//! The command line as a user meets it: machine-readable output, exit codes,
//! and errors that name the file and the key.

use std::path::PathBuf;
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
