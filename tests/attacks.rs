//! Round 3 of the attacks on the command line, each as a user or an attacker meets it:
//! a stderr nobody reads under a flood of refused commands, a sweep of a billion
//! flights, a `fly` stopped by a signal, parameter files of 100k names or one 5 MB
//! line, and scenarios with a million controllers or a 10 MB name. Each must end
//! quickly with the run's summary or a short error, and leave no file behind.

use std::io::{BufRead as _, BufReader};
use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, COMMAND_LONG_DATA};
use mavlink::{MAVLinkV2MessageRaw, MavHeader};

/// A measured figure for docs/hardening.md (`scripts/attacks.py` collects them).
fn figure(row: u8, text: &str) {
    eprintln!("attack-figure {row}: {text}");
}

fn morphsim() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_morphsim"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("morphsim-attacks-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill").args([&format!("-{name}"), &child.id().to_string()]).status().expect("kill runs");
    assert!(status.success());
}

/// Waits at most `within` for the child to end (killing it after).
fn wait_within(child: &mut Child, within: Duration) -> Option<std::process::ExitStatus> {
    let deadline = Instant::now() + within;
    while Instant::now() < deadline {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// Frames the socket receives within `within`.
fn frames_within(socket: &UdpSocket, within: Duration) -> usize {
    let mut buf = [0u8; 2048];
    let mut frames = Vec::new();
    let mut n = 0;
    let deadline = Instant::now() + within;
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        socket.set_read_timeout(Some(left.max(Duration::from_millis(1)))).unwrap();
        match socket.recv_from(&mut buf) {
            Ok((len, _)) => {
                mavlink_bridge::wire::frames(&buf[..len], &mut frames);
                n += frames.len();
            }
            Err(_) => break,
        }
    }
    n
}

fn refused_speed(seq: u8) -> Vec<u8> {
    let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param2: 1000.0,
        param3: -1.0,
        command: MavCmd::MAV_CMD_DO_CHANGE_SPEED,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    });
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message(MavHeader { system_id: 200, component_id: 190, sequence: seq }, &msg);
    raw.raw_bytes().to_vec()
}

#[test]
fn a_stderr_nobody_reads_stops_neither_the_flight_nor_sigterm() {
    let dir = scratch("stderr");
    let summary = dir.join("run.summary.json");
    let bystander = UdpSocket::bind("127.0.0.1:0").unwrap();
    let out = bystander.local_addr().unwrap().to_string();
    let mut child = morphsim()
        .args(["serve", "--listen", "127.0.0.1:0", "--tcp", "none", "--out", &out, "--summary", summary.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("serve starts");
    // Read up to the start line for the port, then never again: the pipe fills.
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while !line.contains("serving MAVLink") {
        line.clear();
        assert!(stderr.read_line(&mut line).unwrap() > 0, "serve ended before serving");
    }
    let listen = line.split("listen=").nth(1).and_then(|s| s.split_whitespace().next()).expect("listen= in the start line");
    let before = frames_within(&bystander, Duration::from_secs(1));
    // 64 peers, 16 refused commands each (each refusal is a WARN line with its reason).
    let peers: Vec<UdpSocket> = (0..64).map(|_| UdpSocket::bind("127.0.0.1:0").unwrap()).collect();
    for round in 0..16u8 {
        for p in &peers {
            p.send_to(&refused_speed(round), listen).unwrap();
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let during = frames_within(&bystander, Duration::from_secs(2)) as f64 / 2.0;
    assert!(during >= 0.9 * before as f64, "bystander telemetry {during:.0}/s under the flood, {before}/s before");
    let asked = Instant::now();
    signal(&child, "TERM");
    let status = wait_within(&mut child, Duration::from_secs(10)).expect("SIGTERM ended serve");
    assert!(status.success(), "{status:?}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&summary).expect("summary written")).unwrap();
    figure(
        1,
        &format!(
            "bystander {during:.0} frames/s under the flood ({before}/s before); SIGTERM to exit {:.2} s; {} log lines suppressed, {} dropped unread",
            asked.elapsed().as_secs_f64(),
            v["log_lines_suppressed"],
            v["log_lines_dropped"]
        ),
    );
    assert!(v["commands_received"].as_u64().unwrap() >= 64 * 16, "{v}");
    drop(stderr);
}

#[test]
fn a_sweep_of_a_billion_flights_is_refused_before_it_is_built() {
    let dir = scratch("sweep");
    let started = Instant::now();
    let out = morphsim()
        .args(["sweep", "missions/paper/model-check.toml", "--out", dir.to_str().unwrap()])
        .args(["--set", "initial.xi=0..0.999:0.001", "--set", "initial.airspeed_mps=40..49.99:0.01"])
        .args(["--set", "initial.altitude_m=5000..5999:1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("flights; at most"), "{err}");
    assert!(started.elapsed() < Duration::from_secs(5), "took {:?}", started.elapsed());
    figure(6, &format!("exit 2 in {:.2} s: {}", started.elapsed().as_secs_f64(), err.trim().rsplit(": ").next().unwrap_or("")));
}

/// A day-long flight (the longest a scenario may ask; far longer than the test waits),
/// stopped by `sig` after a second.
fn fly_stopped_by(sig: &str) {
    let dir = scratch(&format!("fly-{sig}"));
    let scenario = dir.join("long.toml");
    std::fs::write(
        &scenario,
        "name = \"long\"\nduration_s = 86400.0\ncontrollers = [\"lqr\"]\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\nxi = 0.0\n",
    )
    .unwrap();
    let out = dir.join("out");
    let mut child = morphsim()
        .args(["fly", scenario.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(1));
    signal(&child, sig);
    let asked = Instant::now();
    let status = wait_within(&mut child, Duration::from_secs(30)).unwrap_or_else(|| panic!("fly ignored SIG{sig}"));
    assert_eq!(status.code(), Some(130), "SIG{sig}: {status:?}");
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "SIG{sig} left temporary files: {left:?}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["interrupted"], true, "{v}");
    assert_eq!(v["passed"], false, "{v}");
    let ending = v["controllers"]["lqr"]["ending"].as_str().unwrap_or_default().to_owned();
    assert!(ending.starts_with("interrupted at"), "{ending}");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.lines().count() > 2, "the flight so far is in timeseries.csv");
    figure(
        7,
        &format!(
            "SIG{sig}: exit 130 in {:.2} s, summary.json interrupted ({ending}), {} CSV rows, no temporary file",
            asked.elapsed().as_secs_f64(),
            csv.lines().count() - 1
        ),
    );
}

#[test]
fn fly_stopped_by_sigint_sigterm_or_sighup_writes_its_summary_and_no_tmp_file() {
    for sig in ["INT", "TERM", "HUP"] {
        fly_stopped_by(sig);
    }
}

/// `serve --params FILE` on ephemeral ports: how long until it serves, or its error.
fn serve_with_params(file: &std::path::Path, within: Duration) -> Result<Duration, String> {
    let started = Instant::now();
    let mut child = morphsim()
        .args(["serve", "--listen", "127.0.0.1:0", "--tcp", "none", "--out", "127.0.0.1:9", "--params"])
        .arg(file)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut all = String::new();
        let mut line = String::new();
        while stderr.read_line(&mut line).unwrap_or(0) > 0 {
            if line.contains("serving MAVLink") {
                let _ = tx.send(Ok(()));
            }
            all.push_str(&line);
            line.clear();
        }
        let _ = tx.send(Err(all));
    });
    let result = match rx.recv_timeout(within) {
        Ok(Ok(())) => Ok(started.elapsed()),
        Ok(Err(all)) => Err(all),
        Err(_) => Err(format!("not serving after {within:?}")),
    };
    let _ = child.kill();
    let _ = child.wait();
    result
}

#[test]
fn a_params_file_of_100k_unknown_names_serves_in_seconds() {
    let dir = scratch("params-100k");
    let file = dir.join("many.parm");
    let text: String = (0..100_000).map(|i| format!("UNKNOWN_{i:06} 1\n")).collect();
    std::fs::write(&file, text).unwrap();
    let took = serve_with_params(&file, Duration::from_secs(15)).expect("serves");
    assert!(took < Duration::from_secs(15), "{took:?}");
    figure(8, &format!("serving after {:.2} s", took.as_secs_f64()));
}

#[test]
fn a_params_file_with_a_5_mb_line_is_refused_with_a_short_error() {
    let dir = scratch("params-line");
    let file = dir.join("long.parm");
    std::fs::write(&file, format!("AIRSPEED_CRUISE 40\n{} 1\n", "X".repeat(5_000_000))).unwrap();
    let err = serve_with_params(&file, Duration::from_secs(15)).expect_err("refused");
    assert!(err.len() < 1000, "the error is {} bytes", err.len());
    assert!(err.contains(":2:"), "names line 2: {err}");
    // Unknown names are skipped, and said in one short warning, however long they are.
    std::fs::write(&file, format!("AIRSPEED_CRUISE 40\nSHORT_UNKNOWN 1\n{}\n", "Y".repeat(5_000_000))).unwrap();
    let err = serve_with_params(&file, Duration::from_secs(15)).expect_err("refused");
    assert!(err.len() < 1000 && err.contains(":3:"), "{} bytes: {}", err.len(), &err[..err.len().min(300)]);
    figure(9, &format!("exit 2, an error of {} bytes naming the line", err.len()));
}

#[test]
fn scenarios_with_a_million_controllers_or_a_10_mb_name_are_refused_quickly() {
    let dir = scratch("scenarios");
    let base = "duration_s = 10.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\nxi = 0.0\n";
    let many = format!("name = \"x\"\ncontrollers = [{}]\n{base}", vec!["\"lqr\""; 1_000_000].join(","));
    let long_name = format!("name = \"{}\"\n{base}", "n".repeat(10_000_000));
    for (file, text) in [("many.toml", many), ("name.toml", long_name)] {
        let path = dir.join(file);
        std::fs::write(&path, text).unwrap();
        let started = Instant::now();
        let out = morphsim().args(["fly", path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {}", &err[..err.len().min(300)]);
        assert!(err.len() < 1000, "{file}: the error is {} bytes", err.len());
        assert!(started.elapsed() < Duration::from_secs(5), "{file}: {:?}", started.elapsed());
        figure(13, &format!("{file}: exit 2 in {:.2} s, an error of {} bytes", started.elapsed().as_secs_f64(), err.len()));
    }
    // Three of the same controller are an error, not one flight.
    let path = dir.join("dup.toml");
    std::fs::write(&path, format!("name = \"x\"\ncontrollers = [\"lqr\", \"lqr\", \"lqr\"]\n{base}")).unwrap();
    let out = morphsim().args(["fly", path.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("controllers[1]"), "{err}");
}
