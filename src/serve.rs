//! `morphsim serve`: runs the vehicle on its own fixed-step thread and the MAVLink
//! bridge on a single-threaded tokio runtime; they talk over the bridge's bounded
//! channels. Ctrl-C, SIGTERM or SIGHUP stops both cleanly: the tlog is flushed and synced,
//! the run summary ([`RunSummary`], `--summary`, or beside the tlog) written
//! atomically, exit code 0. A killed run (SIGKILL) loses at most the last second of
//! tlog (it is flushed every second) and may end in half a frame, which readers skip.
//!
//! The vehicle is [`SimVehicle`]: the nonlinear plant flown by the autopilot.
//!
//! On a terminal a console thread redraws a status line ([`morphsim::console`]) from
//! the published telemetry; at the end the key numbers are printed as a table.

use std::net::{SocketAddr, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _};
use autopilot::vehicle::{MissionEnd, Vehicle, VehicleTelemetry};
use mavlink_bridge::link::stop_flag;
use mavlink_bridge::signing::SigningKey;
use mavlink_bridge::{vehicle_link, Bridge, BridgeConfig, BridgeStats, Identity};
use missions::{HomeLocation, Scenario, Start};
use morphsim::console::{status_line, StatusInputs};
use morphsim::dataflash::FlightLog;
use morphsim::logging::{self, LogFormat, LogOptions};
use morphsim::output::{check_writable, write_atomic};
use morphsim::pacing::{self, Pacing, SPEEDUP_RANGE};
use morphsim::vehicle::{Builds, SimVehicle, VehicleSetup};
use serde::Serialize;
use sim::Aircraft;
use tracing::info;

mod summary;
pub use summary::RunSummary;

/// Arguments of `morphsim serve`.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Scenario file (initial state, home, disturbances, faults, mission), or a mission
    /// file (`.plan`, `QGC WPL 110`). One without a mission is flown by its controller
    /// bare, exactly as `fly` flies it.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// The controller that flies a scenario without a mission (default: the first of
    /// its `controllers`): mpc, rmpc, tube, lqr or open-loop.
    #[arg(long, value_name = "KIND", requires = "scenario")]
    controller: Option<autopilot::control::ControllerKind>,
    /// Simulation speed relative to the wall clock, 0.1 to 100.
    #[arg(long, default_value_t = 1.0, value_parser = parse_speedup)]
    speedup: f64,
    /// Send telemetry to HOST:PORT (repeatable). Default 127.0.0.1:14550 (ground
    /// stations, every instance) and 127.0.0.1:14540 + instance (APIs).
    #[arg(long = "out", value_name = "HOST:PORT", value_parser = parse_addr)]
    outs: Vec<SocketAddr>,
    /// UDP address to listen on (also the source of telemetry). Default 127.0.0.1:14555
    /// shifted by --instance; other interfaces only when given here.
    #[arg(long, value_name = "HOST:PORT", value_parser = parse_addr)]
    listen: Option<SocketAddr>,
    /// TCP address to listen on for MAVLink clients (each its own peer), or `none`.
    /// Default 127.0.0.1:5760 (ArduPilot SITL's) shifted by --instance.
    #[arg(long, value_name = "HOST:PORT|none", value_parser = parse_tcp)]
    tcp: Option<TcpListen>,
    /// ardupilot-plane or generic.
    #[arg(long, default_value = "ardupilot-plane")]
    identity: Identity,
    /// MAVLink system id, 1 to 254 (default 1 + instance).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=254))]
    sysid: Option<u8>,
    /// Instance number, 0 to 253, of a fleet: system id 1 + instance, telemetry to the
    /// ground stations' 14550 (all instances) and the API port 14540 + instance
    /// (instances 0-9), listen and TCP ports shifted by 10 per instance.
    #[arg(long, value_name = "I", default_value_t = 0)]
    instance: u16,
    /// Aircraft definition (TOML); default: the embedded calibrated aircraft.
    #[arg(long, value_name = "FILE")]
    aircraft: Option<PathBuf>,
    /// Parameters to start with: MAVProxy/ArduPilot `.parm` (`NAME VALUE` lines) or
    /// QGroundControl `.params`; each is written as a PARAM_SET would be. Names
    /// morphsim does not model (most of a saved ArduPlane file) are reported and
    /// skipped.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// With --params: a name morphsim does not model is an error, not skipped.
    #[arg(long, requires = "params")]
    params_strict: bool,
    /// Directory of the DataFlash logs (ArduPilot SITL's `logs/`): each run writes the
    /// next numbered `.BIN`, and LOG_REQUEST_LIST/DATA serve them all; `none`: no log.
    #[arg(long, value_name = "DIR|none", default_value = "logs")]
    logs: PathBuf,
    /// Record every packet sent and received, MAVProxy tlog format.
    #[arg(long, value_name = "FILE")]
    tlog: Option<PathBuf>,
    /// MAVLink 2 signing: a file holding the 32-byte secret as 64 hexadecimal
    /// characters, or a passphrase (hashed with SHA-256, as MAVProxy's `signing setup`).
    /// Only frames signed with it are acted on; everything sent is signed.
    #[arg(long, value_name = "FILE")]
    signing_key: Option<PathBuf>,
    /// Home, as ArduPilot SITL takes it: LAT,LON,ALT_M,HEADING_DEG (over the scenario's).
    #[arg(long, value_name = "LAT,LON,ALT_M,HEADING_DEG", allow_hyphen_values = true)]
    home: Option<HomeLocation>,
    /// air: the scenario's initial condition, armed; ground: on the runway at home,
    /// pointing along its heading, disarmed (default: the scenario's, else air).
    #[arg(long, value_name = "air|ground")]
    start: Option<Start>,
    /// ArduPlane's start-up on the runway (`--start ground`, ArduPlane identity): boot
    /// texts, INITIALISING, the GPS fix, home and the EKF converging over this many
    /// seconds of simulation time (default ArduPlane SITL's), an arm refused with
    /// ArduPlane's texts until then; 0 skips it (CI flights, the tests).
    #[arg(long, value_name = "S", default_value_t = PREARM_WAIT_S, value_parser = parse_prearm_wait)]
    prearm_wait: f64,
    /// Write the run summary (JSON) here when serve ends. Default: beside the tlog
    /// (`X.tlog` -> `X.summary.json`) when there is one, else none.
    #[arg(long, value_name = "FILE")]
    summary: Option<PathBuf>,
    /// Log only warnings and errors: no status line, no summary table.
    #[arg(long)]
    quiet: bool,
    /// text: plain lines (colour and a live status line on a terminal); json: one
    /// JSON object per line.
    #[arg(long, value_enum, value_name = "text|json", default_value_t = LogFormat::Text)]
    log_format: LogFormat,
}

impl ServeArgs {
    /// What the flags ask of the log (installed before `run`).
    pub fn log_options(&self) -> LogOptions {
        LogOptions { quiet: self.quiet, format: self.log_format }
    }
}

/// Reads a `--signing-key` file; the error names the file and the reason.
pub fn read_signing_key(path: &Path) -> anyhow::Result<SigningKey> {
    let text = std::fs::read_to_string(path).with_context(|| format!("signing key {}: cannot read", path.display()))?;
    SigningKey::parse(&text).with_context(|| format!("signing key {}", path.display()))
}

/// Where the run summary goes: `--summary`, else beside the tlog.
fn summary_path(args: &ServeArgs) -> Option<PathBuf> {
    args.summary.clone().or_else(|| args.tlog.as_ref().map(|t| t.with_extension("summary.json")))
}

/// The default start-up wait, s of simulation time: ArduPlane SITL's.
const PREARM_WAIT_S: f64 = mavlink_bridge::startup::ARDUPLANE_WAIT_S;

fn parse_prearm_wait(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if !(x.is_finite() && (0.0..=600.0).contains(&x)) {
        return Err("the start-up wait must be 0 to 600 s".into());
    }
    Ok(x)
}

fn parse_speedup(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if !(SPEEDUP_RANGE.0..=SPEEDUP_RANGE.1).contains(&x) {
        return Err(format!("speed-up must be in [{}, {}]", SPEEDUP_RANGE.0, SPEEDUP_RANGE.1));
    }
    Ok(x)
}

/// `--tcp`: an address, or no TCP at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TcpListen {
    Off,
    At(SocketAddr),
}

fn parse_tcp(s: &str) -> Result<TcpListen, String> {
    if s.eq_ignore_ascii_case("none") {
        return Ok(TcpListen::Off);
    }
    parse_addr(s).map(TcpListen::At)
}

fn parse_addr(s: &str) -> Result<SocketAddr, String> {
    s.to_socket_addrs().map_err(|e| format!("{s}: {e}"))?.next().ok_or_else(|| format!("{s}: no address"))
}

/// Runs the server until Ctrl-C, SIGTERM or SIGHUP.
pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    let mut config = BridgeConfig::for_instance(args.instance)?;
    config.identity = args.identity;
    config.tlog = args.tlog.clone();
    if let Some(listen) = args.listen {
        config.listen = listen;
    }
    if !args.outs.is_empty() {
        config.outs = args.outs.clone();
    }
    match args.tcp {
        Some(TcpListen::Off) => config.tcp = None,
        Some(TcpListen::At(addr)) => config.tcp = Some(addr),
        None => {}
    }
    if let Some(sysid) = args.sysid {
        config.system_id = sysid;
    }
    if let Some(path) = &args.signing_key {
        config.signing = Some(read_signing_key(path)?);
    }
    let summary_file = summary_path(&args);
    if let Some(path) = &summary_file {
        check_writable(path).with_context(|| format!("run summary {}: cannot be written", path.display()))?;
    }

    let aircraft = match &args.aircraft {
        Some(p) => Aircraft::from_file(p)?,
        None => Aircraft::default_aircraft(),
    };
    let mut setup = match &args.scenario {
        Some(path) => morphsim::flight::served_setup(&aircraft, &Scenario::from_file(path)?, args.controller)
            .with_context(|| format!("{}: building the vehicle", path.display()))?,
        None => VehicleSetup::paper(aircraft),
    };
    if let Some(home) = &args.home {
        setup.home = morphsim::vehicle::home_at(home);
    }
    if let Some(start) = args.start {
        setup.start = start;
    }
    if setup.start == Start::Ground && config.identity == Identity::ArdupilotPlane {
        config.prearm_wait_s = args.prearm_wait;
    }
    if let Some(path) = &args.params {
        // The file's start conditions (the day, SIM_ISA_OFFSET) build the vehicle.
        let start_only = |name: &str| sim::sitl::SimParams::spec(name).is_some_and(|s| s.at_start_only);
        setup.params.extend(missions::params::read(path)?.into_iter().filter(|e| start_only(&e.name)).map(|e| (e.name, e.value)));
    }
    let mut vehicle = SimVehicle::new(setup).with_context(|| match &args.scenario {
        // A scenario's [params] are checked here: name the file.
        Some(path) => format!("{}: building the vehicle", path.display()),
        None => "building the vehicle".to_owned(),
    })?;
    // SYSID_THISMAV reads the id served; a --params file's applies, as ArduPlane's at
    // boot, unless --sysid says otherwise.
    let sysid_param = autopilot::vehicle::names::SYSID_THISMAV;
    vehicle.set_param_by_name(sysid_param, f64::from(config.system_id))?;
    if let Some(path) = &args.params {
        load_params(&mut vehicle, path, args.params_strict)?;
        match (args.sysid, vehicle.params().get(sysid_param)) {
            (None, Some(from_file)) => config.system_id = from_file as u8,
            (Some(sysid), _) => vehicle.set_param_by_name(sysid_param, f64::from(sysid))?,
            (None, None) => {}
        }
    }
    // Start-up writes are decided before the first step; from here on builds run
    // off the paced control step.
    vehicle.set_builds(Builds::Threaded);
    if config.identity == Identity::ArdupilotPlane {
        // Scripts and ground stations wait for ArduPlane's RTL at the mission's end.
        vehicle.set_mission_end(MissionEnd::Rtl);
    }
    let log_dir = (args.logs.as_os_str() != "none").then(|| args.logs.clone());
    // As ArduPilot, a log that cannot be written does not keep the vehicle on the ground.
    let flight_log = log_dir
        .as_deref()
        .and_then(|dir| FlightLog::create_in(dir).map_err(|e| tracing::warn!("{e}: serving without a DataFlash log")).ok());
    config.log_dir = log_dir;
    let (link, mut end) = vehicle_link(vehicle.telemetry(), vehicle.params().clone());
    // Before the bridge binds: a download must not find the empty mission of a vehicle
    // thread not yet scheduled.
    end.publish_mission(vehicle.mission());
    let telemetry = link.watch_telemetry();
    let stop = stop_flag();
    let vehicle_stop = stop.clone();
    let speedup = args.speedup;
    let vehicle_thread = thread::Builder::new()
        .name("vehicle".into())
        .spawn(move || {
            let mut vehicle = vehicle;
            let mut flight_log = flight_log;
            pacing::run_logged(&mut vehicle, &mut end, Pacing::Paced { speedup }, &vehicle_stop, flight_log.as_mut());
            (vehicle.telemetry(), flight_log.map(FlightLog::finish))
        })
        .context("starting the vehicle thread")?;

    let started = Instant::now();
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().context("starting the async runtime")?;
    let mut console = None;
    let result = runtime.block_on(async {
        let bridge = Bridge::bind(config.clone(), link).await?;
        // Handlers in place before the start is announced: a signal sent on that line must stop us cleanly.
        let shutdown = shutdown_signal();
        let outs: Vec<String> = config.outs.iter().map(ToString::to_string).collect();
        let tcp = match bridge.tcp_local_addr() {
            Some(addr) => addr?.to_string(),
            None => "none".into(),
        };
        info!(
            listen = %bridge.local_addr()?,
            tcp = %tcp,
            outs = %outs.join(","),
            sysid = config.system_id,
            identity = %config.identity,
            speedup,
            signing = config.signing.is_some(),
            "morphsim serving MAVLink"
        );
        if logging::status_line_allowed() {
            console = Some(spawn_console(telemetry, bridge.peers_heard(), stop.clone())?);
        }
        let stats = bridge.run(shutdown).await?;
        anyhow::Ok(stats)
    });
    stop.store(true, Ordering::Relaxed);
    // Joined before any error is said, so no redraw follows it.
    if let Some(console) = console {
        let _ = console.join();
    }
    logging::clear_status();
    let Ok((last, log)) = vehicle_thread.join() else {
        bail!("the vehicle thread panicked");
    };
    match log {
        Some(Ok(log)) if log.dropped > 0 => tracing::warn!(
            "DataFlash log {}: {} records, {} dropped (the writer fell behind)",
            log.path.display(),
            log.written,
            log.dropped
        ),
        Some(Ok(log)) => info!("DataFlash log {}: {} records", log.path.display(), log.written),
        Some(Err(e)) => tracing::error!("{e}"),
        None => {}
    }
    let stats = result?;
    let summary = RunSummary::new(&stats, started.elapsed().as_secs_f64(), speedup, config.signing.is_some(), &last);
    match args.log_format {
        LogFormat::Json => info!(
            wall_s = summary.wall_s,
            sim_s = summary.sim_s,
            commands_received = summary.commands_received,
            rx_frames = summary.rx_frames,
            tx_packets = summary.tx_packets,
            controller_fallbacks = summary.controller_fallbacks,
            deadline_misses = summary.deadline_misses,
            "run summary"
        ),
        LogFormat::Text if !args.quiet => {
            for line in summary.table().lines() {
                logging::eprint_line(line);
            }
        }
        LogFormat::Text => {}
    }
    if let Some(path) = summary_file {
        let json = serde_json::to_vec_pretty(&summary).context("encoding the run summary")?;
        write_atomic(&path, &json).with_context(|| format!("writing the run summary {}", path.display()))?;
    }
    if let (Some(path), true) = (&args.tlog, stats.tlog_errors > 0) {
        bail!("tlog {} is incomplete: {} writes failed", path.display(), stats.tlog_errors);
    }
    Ok(())
}

/// How often the status line is redrawn, and over how many redraws the speed-up is
/// measured (a second).
const CONSOLE_PERIOD: Duration = Duration::from_millis(250);
const SPEEDUP_WINDOW: usize = 4;

/// Redraws the terminal status line from the published telemetry until `stop`.
fn spawn_console(
    telemetry: tokio::sync::watch::Receiver<VehicleTelemetry>,
    peers: Arc<AtomicUsize>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<thread::JoinHandle<()>> {
    let terminal = console::Term::stderr();
    thread::Builder::new()
        .name("console".into())
        .spawn(move || {
            // (wall, sim time) of the last redraws, oldest first, for the speed-up.
            let mut window = [(Instant::now(), telemetry.borrow().time_s); SPEEDUP_WINDOW];
            while !stop.load(Ordering::Relaxed) {
                thread::sleep(CONSOLE_PERIOD);
                let t = *telemetry.borrow();
                let now = Instant::now();
                let (then, sim_then) = window[0];
                window.rotate_left(1);
                window[SPEEDUP_WINDOW - 1] = (now, t.time_s);
                let wall_s = (now - then).as_secs_f64();
                let speedup = if wall_s > 0.0 { (t.time_s - sim_then) / wall_s } else { 0.0 };
                let (_, columns) = terminal.size();
                let inputs = StatusInputs::new(&t, peers.load(Ordering::Relaxed), speedup);
                logging::show_status(&status_line(&inputs, usize::from(columns).saturating_sub(1)));
            }
        })
        .context("starting the console thread")
}

/// Writes every parameter of the file at `path`, through the same checks as a
/// PARAM_SET; the first refused value, or a name morphsim renamed, stops the start with
/// its file, line and reason. Names morphsim does not model (a saved ArduPlane file
/// holds some 1400) are skipped and listed in one warning, or, `strict`, stop the start.
fn load_params(vehicle: &mut SimVehicle, path: &std::path::Path, strict: bool) -> anyhow::Result<()> {
    let mut skipped: Vec<String> = Vec::new();
    let mut loaded = 0usize;
    for entry in missions::params::read(path)? {
        let at = format!("{}:{}", path.display(), entry.line);
        let index = match vehicle.params().lookup(&entry.name) {
            Ok(index) => index,
            Err(e @ autopilot::vehicle::ParamError::Renamed { .. }) => bail!("{at}: {e}"),
            Err(e) if strict => bail!("{at}: {e}, not modelled by morphsim (--params-strict)"),
            Err(_) => {
                skipped.push(entry.name);
                continue;
            }
        };
        let outcome = vehicle.command(autopilot::vehicle::VehicleCommand::SetParam { index, value: entry.value });
        if let Some(reason) = outcome.reason() {
            bail!("{at}: {} = {}: {reason}", entry.name, entry.value);
        }
        loaded += 1;
    }
    info!("{}: {loaded} parameters loaded", path.display());
    if !skipped.is_empty() {
        const SHOWN: usize = 8;
        let more = if skipped.len() > SHOWN { format!(" and {} more", skipped.len() - SHOWN) } else { String::new() };
        tracing::warn!(
            "{}: {} parameters morphsim does not model, skipped: {}{more} (--params-strict refuses them)",
            path.display(),
            skipped.len(),
            skipped[..skipped.len().min(SHOWN)].join(", "),
        );
    }
    Ok(())
}

/// Registers for Ctrl-C, and SIGTERM and SIGHUP on Unix (what test harnesses and
/// service managers send; a closed terminal or SSH session), now; the future
/// completes on the first of them. Call inside the runtime.
fn shutdown_signal() -> impl std::future::Future<Output = ()> {
    #[cfg(unix)]
    let unix = {
        use tokio::signal::unix::{signal, SignalKind};
        (signal(SignalKind::terminate()), signal(SignalKind::hangup()))
    };
    async move {
        #[cfg(unix)]
        match unix {
            (Ok(mut term), Ok(mut hup)) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                    _ = hup.recv() => {}
                }
            }
            _ => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
        #[cfg(not(unix))]
        {
            let _ = tokio::signal::ctrl_c().await;
        }
        info!("shutting down");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> RunSummary {
        RunSummary {
            wall_s: 10.0,
            sim_s: 39.8,
            speedup: 4.0,
            commands_received: 12,
            commands_acked: 12,
            commands_accepted: 10,
            commands_denied: 2,
            rx_datagrams: 300,
            rx_frames: 310,
            frames_bad: 1,
            payloads_undecodable: 0,
            signing: false,
            signing_rejects: 0,
            signing_unsigned: 0,
            signing_bad_signature: 0,
            signing_replayed: 0,
            tx_packets: 5000,
            tx_errors: 3,
            tlog_errors: 0,
            log_write_errors: 0,
            log_lines_dropped: 0,
            log_lines_suppressed: 0,
            replies_dropped: 4,
            peers_evicted: 0,
            peers_refused: 0,
            controller_fallbacks: 7,
            deadline_misses: 1,
        }
    }

    #[test]
    fn the_shutdown_table_is_aligned_and_says_the_key_numbers() {
        let table = summary().table();
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines[0], "run summary");
        assert_eq!(lines[1], "  flown       39.8 s in 10.0 s of wall time (x3.98, x4 asked)");
        assert!(lines.contains(&"  commands    12 received, 12 answered: 10 accepted, 2 denied, 0 other refusals"), "{table}");
        assert!(lines.contains(&"  sent        5000 datagrams, 3 failed"), "{table}");
        assert!(lines.contains(&"  signing     off"), "{table}");
        assert!(lines.contains(&"  controller  7 fallbacks, 1 deadline misses"), "{table}");
        // Every value starts in the same column, after the longest name ("controller").
        for line in &lines[1..] {
            assert!(line.len() > 14 && line[..14].ends_with("  ") && !line[14..].starts_with(' '), "{line:?}");
        }
        assert!(!table.contains('{') && !table.contains("RunSummary"), "no debug structs: {table}");
    }

    #[test]
    fn the_shutdown_table_breaks_down_signing_rejects_when_signing() {
        let s = RunSummary { signing: true, signing_rejects: 5, signing_unsigned: 3, signing_bad_signature: 2, ..summary() };
        assert!(
            s.table().contains("  signing     on, 5 frames ignored (3 unsigned, 2 bad signature, 0 replayed)"),
            "{}",
            s.table()
        );
    }
}
