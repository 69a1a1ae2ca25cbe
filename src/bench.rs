//! `morphsim bench-load`: the load benchmark of `morphsim serve` (docs/hardening.md, "Load").
//!
//! It starts the server as a child process (this same executable, `serve --speedup
//! S`, loopback only, a free port) and talks to it like N ground stations at once, each
//! on its own socket: every streamed message asked at `--stream-hz` (one
//! SET_MESSAGE_INTERVAL per stream), a GCS heartbeat each second, and `--command-hz`
//! COMMAND_LONGs a second, alternating one the vehicle thread answers
//! (DO_CHANGE_SPEED to the airspeed it already flies, 40 m/s) and one the bridge
//! answers itself (GET_MESSAGE_INTERVAL), so both paths carry load. Confirmation 0
//! makes each a new command (never taken for a retransmission).
//!
//! Measured, over the window after a warm-up (the rates must be in force): messages
//! received per client and in total; each command's round trip (send to its
//! COMMAND_ACK, ACKs matched per client and command in order: both the bridge and the
//! vehicle answer a client's commands of one kind in order); ACKs missing after a
//! drain of 4 s (longer than the bridge's 3 s vehicle timeout, after which it answers
//! FAILED); simulation time over wall time, from SYSTEM_TIME's `time_boot_ms`
//! (simulation time) against the wall clock; the server's resident memory from
//! `/proc/<pid>/status` at the start and end of the window and its maximum. The server
//! is stopped with SIGTERM and its own run summary is included, so its count of
//! commands received and ACKed can be checked against the clients'.
//!
//! A separate process, not a thread: the server's memory is then its own, and it
//! is measured as users run it. The clients only split frames and decode the few
//! messages they need, so they cost a fraction of what the server spends encoding.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use anyhow::{bail, Context as _};
use mavlink::dialects::ardupilotmega::{
    MavAutopilot, MavCmd, MavMessage, MavModeFlag, MavState, MavType, COMMAND_LONG_DATA, HEARTBEAT_DATA,
};
use mavlink::{MAVLinkV2MessageRaw, MavHeader};
use mavlink_bridge::telemetry::{STREAMS, SYSTEM_TIME_ID};
use mavlink_bridge::wire;
use serde::Serialize;
use tokio::net::UdpSocket;
use tokio::time::{interval, sleep_until, Instant, MissedTickBehavior};

/// Arguments of `morphsim bench-load`.
#[derive(Debug, Clone, clap::Args)]
pub struct LoadArgs {
    /// Ground stations at once.
    #[arg(long, default_value_t = 8)]
    pub clients: u8,
    /// Length of the measured window, s.
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Rate each client asks of every streamed message, Hz.
    #[arg(long, default_value_t = 50.0)]
    pub stream_hz: f64,
    /// Commands each client sends per second.
    #[arg(long, default_value_t = 100.0)]
    pub command_hz: f64,
    /// The server's speed-up.
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// The executable to serve with (default: this one).
    #[arg(long, value_name = "FILE")]
    pub server: Option<PathBuf>,
}

/// How long the server may take to start and every client to have its stream rates
/// acknowledged.
const SETUP_TIMEOUT: Duration = Duration::from_secs(20);
/// Between the last client's setup and the window: the new rates settle.
const WARM_UP: Duration = Duration::from_secs(1);
/// Wait for late ACKs after the last command (the bridge answers within 3 s).
const DRAIN: Duration = Duration::from_secs(4);
/// The airspeed the vehicle starts with (paper trim): commanding it changes nothing.
const HOLD_AIRSPEED_MPS: f32 = 40.0;

/// What `bench-load` prints (JSON).
#[derive(Debug, Serialize)]
pub struct LoadReport {
    pub clients: u8,
    pub window_s: f64,
    pub stream_hz: f64,
    pub command_hz: f64,
    pub speedup: f64,
    /// Messages received per second over the window, per client.
    pub rate_per_client_msgs_s: Vec<f64>,
    /// Their sum.
    pub rate_total_msgs_s: f64,
    /// Commands sent during the window (all clients), ACKs received for them, missing.
    pub commands_sent: u64,
    pub acks_received: u64,
    pub acks_missing: u64,
    /// ACKs by MAV_RESULT (0 ACCEPTED, 1 TEMPORARILY_REJECTED: the vehicle's command
    /// queue was full, 2 DENIED, 4 FAILED...).
    pub acks_by_result: std::collections::BTreeMap<u8, u64>,
    /// Command round trip, ms, all commands.
    pub rtt_p50_ms: f64,
    pub rtt_p99_ms: f64,
    pub rtt_max_ms: f64,
    /// The same for the commands the vehicle thread answers (DO_CHANGE_SPEED: between
    /// its steps, as they arrive) and for those the bridge answers (GET_MESSAGE_INTERVAL).
    pub rtt_vehicle_p50_ms: f64,
    pub rtt_vehicle_p99_ms: f64,
    pub rtt_bridge_p50_ms: f64,
    pub rtt_bridge_p99_ms: f64,
    /// Simulation seconds per wall second over the window (1 = real time at speed-up 1).
    pub sim_wall_ratio: f64,
    /// Server resident memory, KiB: at the start and end of the window, and the largest
    /// sample (one a second).
    pub server_rss_start_kib: u64,
    pub server_rss_end_kib: u64,
    pub server_rss_max_kib: u64,
    /// CPU time the server used over the window, percent of one core
    /// (`/proc/<pid>/stat` utime + stime).
    pub server_cpu_pct: f64,
    /// The server's own run summary (`serve --summary`), as it wrote it.
    pub server_summary: serde_json::Value,
}

/// One client's result.
#[derive(Debug)]
struct ClientResult {
    received_in_window: u64,
    sent: u64,
    acked: u64,
    by_result: [u64; 256],
    /// Round trips, µs, by kind (0 vehicle, 1 bridge).
    rtt_us: [Vec<u32>; 2],
    /// (wall instant, sim ms) of the first and last SYSTEM_TIME in the window.
    first_time: Option<(Instant, u32)>,
    last_time: Option<(Instant, u32)>,
}

/// A free UDP port on loopback right now (the kernel picks it).
fn free_port() -> anyhow::Result<u16> {
    Ok(std::net::UdpSocket::bind("127.0.0.1:0")?.local_addr()?.port())
}

/// VmRSS of process `pid`, KiB.
pub fn rss_kib(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// utime + stime of process `pid`, s (clock ticks of USER_HZ = 100, as on every
/// Linux architecture in use).
pub fn cpu_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name, which is in parentheses and may hold spaces.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / 100.0)
}

fn quantile_ms(sorted_us: &[u32], q: f64) -> f64 {
    if sorted_us.is_empty() {
        return 0.0;
    }
    let i = ((sorted_us.len() - 1) as f64 * q).round() as usize;
    f64::from(sorted_us[i]) / 1000.0
}

struct ServerProcess {
    child: Child,
    summary: PathBuf,
    _dir: TempDir,
}

/// A scratch directory removed on drop.
struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

impl ServerProcess {
    fn start(exe: &Path, listen: SocketAddr, out: SocketAddr, speedup: f64) -> anyhow::Result<Self> {
        let dir = std::env::temp_dir().join(format!("morphsim-bench-{}-{}", std::process::id(), listen.port()));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let summary = dir.join("summary.json");
        let child = Command::new(exe)
            .args([
                "serve",
                "--listen",
                &listen.to_string(),
                "--tcp",
                "none",
                "--out",
                &out.to_string(),
                "--speedup",
                &speedup.to_string(),
            ])
            .arg("--summary")
            .arg(&summary)
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .with_context(|| format!("starting {} serve", exe.display()))?;
        Ok(ServerProcess { child, summary, _dir: TempDir(dir) })
    }

    /// SIGTERM, wait, and read the run summary it wrote.
    fn stop(mut self) -> anyhow::Result<serde_json::Value> {
        let status = Command::new("kill").args(["-TERM", &self.child.id().to_string()]).status().context("running kill")?;
        if !status.success() {
            bail!("kill -TERM {} failed", self.child.id());
        }
        let exit = self.child.wait().context("waiting for the server")?;
        if !exit.success() {
            bail!("the server exited with {exit}");
        }
        let text = std::fs::read_to_string(&self.summary).with_context(|| format!("reading {}", self.summary.display()))?;
        serde_json::from_str(&text).context("parsing the server's run summary")
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        // Reached with the child still running only on an error path.
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Runs the benchmark and returns its report.
pub fn run(args: &LoadArgs) -> anyhow::Result<LoadReport> {
    let within = |x: f64, max: f64| x.is_finite() && x > 0.0 && x <= max;
    if args.clients == 0 || !within(args.seconds, 86_400.0) || !within(args.stream_hz, 100.0) || !within(args.command_hz, 1000.0)
    {
        bail!("--clients must be at least 1, --seconds in (0, 86400], --stream-hz in (0, 100], --command-hz in (0, 1000]");
    }
    let (lo, hi) = crate::pacing::SPEEDUP_RANGE;
    if !(lo..=hi).contains(&args.speedup) {
        bail!("--speedup must be in [{lo}, {hi}]");
    }
    let exe = match &args.server {
        Some(p) => p.clone(),
        None => std::env::current_exe().context("locating this executable")?,
    };
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build().context("starting the async runtime")?;
    runtime.block_on(run_async(args, &exe))
}

async fn run_async(args: &LoadArgs, exe: &Path) -> anyhow::Result<LoadReport> {
    let mut sockets = Vec::new();
    for _ in 0..args.clients {
        sockets.push(UdpSocket::bind("127.0.0.1:0").await.context("binding a client socket")?);
    }
    let listen = SocketAddr::from(([127, 0, 0, 1], free_port()?));
    // The first client is also the server's --out, so no telemetry leaves for the
    // default ground-station ports.
    let server = ServerProcess::start(exe, listen, sockets[0].local_addr()?, args.speedup)?;
    let pid = server.child.id();

    let window = Duration::try_from_secs_f64(args.seconds).context("--seconds")?;
    let (ready_tx, mut ready_rx) = tokio::sync::mpsc::channel(usize::from(args.clients));
    let (window_tx, window_rx) = tokio::sync::watch::channel(None);
    let mut tasks = tokio::task::JoinSet::new();
    for (i, socket) in sockets.into_iter().enumerate() {
        let spec = ClientSpec {
            index: i as u8,
            server: listen,
            stream_interval_us: (1e6 / args.stream_hz) as f32,
            command_period: Duration::from_secs_f64(1.0 / args.command_hz),
        };
        tasks.spawn(client(socket, spec, ready_tx.clone(), window_rx.clone()));
    }
    // The window opens once every client has its stream rates acknowledged.
    let setup_deadline = Instant::now() + SETUP_TIMEOUT;
    for _ in 0..args.clients {
        match tokio::time::timeout_at(setup_deadline, ready_rx.recv()).await {
            Ok(Some(())) => {}
            _ => bail!("the clients could not set their stream rates within {SETUP_TIMEOUT:?} (server not answering?)"),
        }
    }
    let window_start = Instant::now() + WARM_UP;
    let window_end = window_start + window;
    window_tx.send_replace(Some((window_start, window_end)));
    // Memory, once a second, from the window's start to its end.
    let mut rss = Vec::new();
    sleep_until(window_start).await;
    let cpu_start = cpu_s(pid);
    let mut tick = interval(Duration::from_secs(1));
    loop {
        tick.tick().await;
        rss.push(rss_kib(pid).context("reading the server's /proc status (did it exit?)")?);
        if Instant::now() >= window_end {
            break;
        }
    }
    let cpu_end = cpu_s(pid);
    let mut results = Vec::new();
    while let Some(r) = tasks.join_next().await {
        results.push(r.context("client task")??);
    }
    let server_summary = server.stop()?;

    let wall_s = window.as_secs_f64();
    let rate_per_client: Vec<f64> = results.iter().map(|r| r.received_in_window as f64 / wall_s).collect();
    let sorted = |kinds: &[usize]| {
        let mut v: Vec<u32> = results.iter().flat_map(|r| kinds.iter().flat_map(|&k| r.rtt_us[k].iter().copied())).collect();
        v.sort_unstable();
        v
    };
    let rtt = sorted(&[0, 1]);
    let (rtt_vehicle, rtt_bridge) = (sorted(&[0]), sorted(&[1]));
    let sent: u64 = results.iter().map(|r| r.sent).sum();
    let acked: u64 = results.iter().map(|r| r.acked).sum();
    let mut by_result = std::collections::BTreeMap::new();
    for code in 0..=255u8 {
        let n: u64 = results.iter().map(|r| r.by_result[usize::from(code)]).sum();
        if n > 0 {
            by_result.insert(code, n);
        }
    }
    let sim_wall_ratio = results
        .iter()
        .filter_map(|r| {
            let ((w0, s0), (w1, s1)) = (r.first_time?, r.last_time?);
            let wall = (w1 - w0).as_secs_f64();
            (wall > 0.0).then(|| f64::from(s1.wrapping_sub(s0)) / 1000.0 / wall)
        })
        .next()
        .unwrap_or(0.0);
    Ok(LoadReport {
        clients: args.clients,
        window_s: wall_s,
        stream_hz: args.stream_hz,
        command_hz: args.command_hz,
        speedup: args.speedup,
        rate_total_msgs_s: rate_per_client.iter().sum(),
        rate_per_client_msgs_s: rate_per_client,
        commands_sent: sent,
        acks_received: acked,
        acks_missing: sent.saturating_sub(acked),
        acks_by_result: by_result,
        rtt_p50_ms: quantile_ms(&rtt, 0.5),
        rtt_p99_ms: quantile_ms(&rtt, 0.99),
        rtt_max_ms: rtt.last().map_or(0.0, |&us| f64::from(us) / 1000.0),
        rtt_vehicle_p50_ms: quantile_ms(&rtt_vehicle, 0.5),
        rtt_vehicle_p99_ms: quantile_ms(&rtt_vehicle, 0.99),
        rtt_bridge_p50_ms: quantile_ms(&rtt_bridge, 0.5),
        rtt_bridge_p99_ms: quantile_ms(&rtt_bridge, 0.99),
        sim_wall_ratio,
        server_rss_start_kib: rss.first().copied().unwrap_or(0),
        server_rss_end_kib: rss.last().copied().unwrap_or(0),
        server_rss_max_kib: rss.iter().copied().max().unwrap_or(0),
        server_cpu_pct: match (cpu_start, cpu_end) {
            (Some(a), Some(b)) => 100.0 * (b - a) / wall_s,
            _ => 0.0,
        },
        server_summary,
    })
}

#[derive(Debug, Clone, Copy)]
struct ClientSpec {
    index: u8,
    server: SocketAddr,
    stream_interval_us: f32,
    command_period: Duration,
}

/// The two commands a client alternates, by MAV_CMD number.
const VEHICLE_CMD: MavCmd = MavCmd::MAV_CMD_DO_CHANGE_SPEED;
// Deprecated in favour of REQUEST_MESSAGE but still sent by ground stations; the bridge
// answers it itself, which is what this half of the load is for.
#[allow(deprecated)]
const BRIDGE_CMD: MavCmd = MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL;

fn command(cmd: MavCmd, p: [f32; 3]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        command: cmd,
        target_system: 1,
        target_component: 1,
        confirmation: 0,
        ..COMMAND_LONG_DATA::DEFAULT
    })
}

/// SET_MESSAGE_INTERVAL, whose ACKs end a client's setup.
const SET_INTERVAL_CMD: MavCmd = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;

async fn client(
    socket: UdpSocket,
    spec: ClientSpec,
    ready: tokio::sync::mpsc::Sender<()>,
    mut window: tokio::sync::watch::Receiver<Option<(Instant, Instant)>>,
) -> anyhow::Result<ClientResult> {
    // Each client its own system id, as separate ground stations would be.
    let header = MavHeader { system_id: 200 + u32::from(spec.index), component_id: 190, sequence: 0 };
    let mut raw = MAVLinkV2MessageRaw::new();
    let mut seq = 0u8;
    let mut frame = |msg: &MavMessage| {
        wire::encode(&mut raw, MavHeader { sequence: seq, ..header }, msg, false);
        seq = seq.wrapping_add(1);
        raw.raw_bytes().to_vec()
    };
    let heartbeat = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    let mut buf = [0u8; 2048];
    let mut frames = Vec::new();
    // Setup: heartbeats until the server answers (it may still be starting), then the
    // stream rates, resent each second until every one is acknowledged.
    let streams: Vec<u32> = STREAMS.iter().filter(|s| s.default_hz > 0.0).map(|s| s.id).collect();
    let mut heard = false;
    let mut acked = 0usize;
    let mut retry = interval(Duration::from_millis(200));
    let mut last_rates_sent: Option<Instant> = None;
    while acked < streams.len() {
        tokio::select! {
            _ = retry.tick() => {
                if !heard {
                    socket.send_to(&frame(&heartbeat), spec.server).await.context("sending")?;
                } else if last_rates_sent.is_none_or(|t| t.elapsed() > Duration::from_secs(1)) {
                    acked = 0;
                    for &id in &streams {
                        let msg = command(SET_INTERVAL_CMD, [id as f32, spec.stream_interval_us, 0.0]);
                        socket.send_to(&frame(&msg), spec.server).await.context("sending")?;
                    }
                    last_rates_sent = Some(Instant::now());
                }
            }
            received = socket.recv_from(&mut buf) => {
                let Ok((n, _)) = received else { continue };
                wire::frames(&buf[..n], &mut frames);
                heard |= !frames.is_empty();
                acked += frames
                    .iter()
                    .filter(|f| f.message_id == wire::COMMAND_ACK_ID && f.payload().get(..2) == Some(&(SET_INTERVAL_CMD as u16).to_le_bytes()[..]))
                    .count();
            }
        }
    }
    let _ = ready.send(()).await;
    let (window_start, window_end) = loop {
        if let Some(w) = *window.borrow_and_update() {
            break w;
        }
        window.changed().await.context("the benchmark stopped")?;
    };
    let mut result = ClientResult {
        received_in_window: 0,
        sent: 0,
        acked: 0,
        by_result: [0; 256],
        rtt_us: [Vec::new(), Vec::new()],
        first_time: None,
        last_time: None,
    };
    // Send instants of the commands not yet answered, per kind, oldest first.
    let mut pending: [VecDeque<Instant>; 2] = [VecDeque::new(), VecDeque::new()];
    let mut heartbeats = interval(Duration::from_secs(1));
    let mut commands = tokio::time::interval_at(window_start, spec.command_period);
    // Burst: a late tick is made up, so every client sends its full count.
    commands.set_missed_tick_behavior(MissedTickBehavior::Burst);
    let stop_at = window_end + DRAIN;
    let mut n_sent = 0u64;
    loop {
        tokio::select! {
            () = sleep_until(stop_at) => break,
            _ = heartbeats.tick() => { socket.send_to(&frame(&heartbeat), spec.server).await.context("sending")?; }
            _ = commands.tick(), if Instant::now() < window_end => {
                let (kind, msg) = if n_sent % 2 == 0 {
                    (0, command(VEHICLE_CMD, [0.0, HOLD_AIRSPEED_MPS, -1.0]))
                } else {
                    (1, command(BRIDGE_CMD, [SYSTEM_TIME_ID as f32, 0.0, 0.0]))
                };
                let bytes = frame(&msg);
                pending[kind].push_back(Instant::now());
                socket.send_to(&bytes, spec.server).await.context("sending")?;
                n_sent += 1;
            }
            received = socket.recv_from(&mut buf) => {
                let Ok((n, _)) = received else { continue };
                let now = Instant::now();
                wire::frames(&buf[..n], &mut frames);
                let in_window = now >= window_start && now < window_end;
                for frame in &frames {
                    if in_window {
                        result.received_in_window += 1;
                    }
                    match frame.message_id {
                        wire::COMMAND_ACK_ID => {
                            let p = frame.payload();
                            let command = u16::from_le_bytes([p[0], p.get(1).copied().unwrap_or(0)]);
                            let kind = if command == VEHICLE_CMD as u16 { 0 } else if command == BRIDGE_CMD as u16 { 1 } else { continue };
                            if let Some(sent_at) = pending[kind].pop_front() {
                                result.acked += 1;
                                result.by_result[usize::from(p.get(2).copied().unwrap_or(0))] += 1;
                                result.rtt_us[kind].push((now - sent_at).as_micros().min(u128::from(u32::MAX)) as u32);
                            }
                        }
                        SYSTEM_TIME_ID if in_window => {
                            if let Ok(MavMessage::SYSTEM_TIME(t)) = frame.parse() {
                                result.first_time.get_or_insert((now, t.time_boot_ms));
                                result.last_time = Some((now, t.time_boot_ms));
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    // SET_MESSAGE_INTERVAL's ACKs (before the window) matched nothing pending.
    result.sent = n_sent;
    Ok(result)
}
