//! `morphsim serve`: runs the vehicle on its own fixed-step thread and the MAVLink
//! bridge on a single-threaded tokio runtime; they talk over the bridge's bounded
//! channels. Ctrl-C or SIGTERM stops both cleanly (tlog flushed, exit code 0).
//!
//! The vehicle is [`SimVehicle`]: the nonlinear plant flown by the autopilot.

use std::net::{SocketAddr, ToSocketAddrs};
use std::path::PathBuf;
use std::thread;

use anyhow::{bail, Context as _};
use autopilot::vehicle::Vehicle;
use mavlink_bridge::link::{stop_flag, SPEEDUP_RANGE};
use mavlink_bridge::{run_paced, vehicle_link, Bridge, BridgeConfig, Identity};
use missions::Scenario;
use morphsim::vehicle::{SimVehicle, VehicleSetup};
use sim::Aircraft;
use tracing::info;

/// Arguments of `morphsim serve`.
#[derive(Debug, clap::Args)]
pub struct ServeArgs {
    /// Scenario file (initial state, home, disturbances, mission), or a mission file (`.plan`, `QGC WPL 110`).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Simulation speed relative to the wall clock, 0.1 to 100.
    #[arg(long, default_value_t = 1.0, value_parser = parse_speedup)]
    speedup: f64,
    /// Send telemetry to HOST:PORT (repeatable). Default 127.0.0.1:14550 (ground
    /// stations) and 127.0.0.1:14540 (APIs), shifted by --instance.
    #[arg(long = "out", value_name = "HOST:PORT", value_parser = parse_addr)]
    outs: Vec<SocketAddr>,
    /// UDP address to listen on (also the source of telemetry). Default 127.0.0.1:14555
    /// shifted by --instance; other interfaces only when given here.
    #[arg(long, value_name = "HOST:PORT", value_parser = parse_addr)]
    listen: Option<SocketAddr>,
    /// ardupilot-plane or generic.
    #[arg(long, default_value = "ardupilot-plane")]
    identity: Identity,
    /// MAVLink system id (default 1 + instance).
    #[arg(long, value_name = "N")]
    sysid: Option<u8>,
    /// Instance number: shifts every default port by 10 per instance.
    #[arg(long, value_name = "I", default_value_t = 0)]
    instance: u16,
    /// Aircraft definition (TOML); default: the embedded calibrated aircraft.
    #[arg(long, value_name = "FILE")]
    aircraft: Option<PathBuf>,
    /// Parameters to start with: MAVProxy/ArduPilot `.parm` (`NAME VALUE` lines) or
    /// QGroundControl `.params`; each is written as a PARAM_SET would be.
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Record every packet sent and received, MAVProxy tlog format.
    #[arg(long, value_name = "FILE")]
    tlog: Option<PathBuf>,
}

fn parse_speedup(s: &str) -> Result<f64, String> {
    let x: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if !(SPEEDUP_RANGE.0..=SPEEDUP_RANGE.1).contains(&x) {
        return Err(format!("speed-up must be in [{}, {}]", SPEEDUP_RANGE.0, SPEEDUP_RANGE.1));
    }
    Ok(x)
}

fn parse_addr(s: &str) -> Result<SocketAddr, String> {
    s.to_socket_addrs().map_err(|e| format!("{s}: {e}"))?.next().ok_or_else(|| format!("{s}: no address"))
}

/// Runs the server until Ctrl-C or SIGTERM.
pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    let mut config = BridgeConfig::for_instance(args.instance);
    config.identity = args.identity;
    config.tlog = args.tlog.clone();
    if let Some(listen) = args.listen {
        config.listen = listen;
    }
    if !args.outs.is_empty() {
        config.outs = args.outs.clone();
    }
    if let Some(sysid) = args.sysid {
        config.system_id = sysid;
    }

    let aircraft = match &args.aircraft {
        Some(p) => Aircraft::from_file(p)?,
        None => Aircraft::default_aircraft(),
    };
    let setup = match &args.scenario {
        Some(path) => VehicleSetup::from_scenario(aircraft, &Scenario::from_file(path)?),
        None => VehicleSetup::paper(aircraft),
    };
    let mut vehicle = SimVehicle::new(setup).context("building the vehicle")?;
    if let Some(path) = &args.params {
        load_params(&mut vehicle, path)?;
    }
    let (link, mut end) = vehicle_link(vehicle.telemetry(), vehicle.params().clone());
    let stop = stop_flag();
    let vehicle_stop = stop.clone();
    let speedup = args.speedup;
    let vehicle_thread = thread::Builder::new()
        .name("vehicle".into())
        .spawn(move || {
            let mut vehicle = vehicle;
            run_paced(&mut vehicle, &mut end, speedup, &vehicle_stop);
        })
        .context("starting the vehicle thread")?;

    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().context("starting the async runtime")?;
    let result = runtime.block_on(async {
        let bridge = Bridge::bind(config.clone(), link).await?;
        info!(
            listen = %bridge.local_addr()?,
            outs = ?config.outs,
            sysid = config.system_id,
            identity = ?config.identity,
            speedup,
            "morphsim serving MAVLink"
        );
        let stats = bridge.run(shutdown_signal()).await?;
        anyhow::Ok(stats)
    });
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    if vehicle_thread.join().is_err() {
        bail!("the vehicle thread panicked");
    }
    result.map(|_| ())
}

/// Writes every parameter of the file at `path`, through the same checks as a
/// PARAM_SET; the first bad one stops the start with its file, line and reason.
fn load_params(vehicle: &mut SimVehicle, path: &std::path::Path) -> anyhow::Result<()> {
    for entry in missions::params::read(path)? {
        let at = format!("{}:{}", path.display(), entry.line);
        let Some(index) = vehicle.params().index_of(&entry.name) else {
            bail!("{at}: no parameter {}", entry.name);
        };
        let outcome = vehicle.command(autopilot::vehicle::VehicleCommand::SetParam { index, value: entry.value });
        if let Some(reason) = outcome.reason() {
            bail!("{at}: {} = {}: {reason}", entry.name, entry.value);
        }
    }
    Ok(())
}

/// Completes on Ctrl-C, or SIGTERM on Unix (what test harnesses and service managers
/// send).
async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
    info!("shutting down");
}
