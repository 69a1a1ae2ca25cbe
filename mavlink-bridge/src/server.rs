//! The UDP endpoint: one socket, one task, no locks. It owns the peer table, the stream
//! schedule, command bookkeeping (one ACK per command, retransmissions recognised), the
//! mission protocol's state ([`crate::mission`]) and the tlog; the vehicle is reached
//! only through [`crate::link::BridgeLink`].
//!
//! A command the vehicle answers [`CommandOutcome::InProgress`] gets COMMAND_ACK
//! MAV_RESULT_IN_PROGRESS (progress UINT8_MAX: unknown) and waits, by its ticket, for
//! the final outcome on the link's follow-up channel, which is then answered as any
//! outcome (COMMAND_ACK, or the PARAM_VALUE of a PARAM_SET, which sends nothing before).

// Ground stations still use the legacy messages and commands the dialect marks
// deprecated (SET_MODE, REQUEST_DATA_STREAM, PING, GET_MESSAGE_INTERVAL): serve them.
#![allow(deprecated)]

use std::collections::HashMap;
use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use crate::rc::{RcEcho, RcOverride, PULSE_VALID_US};
use interface::battery::MonitorKind;
use interface::names;
use interface::{CommandOutcome, FlightMode, Notice, ParamKind, ParamTable, Severity, Ticket, VehicleCommand, VehicleTelemetry};
use mavlink::dialects::ardupilotmega::{
    MavMessage, MavModeFlag, MavParamError, MavParamType, MavResult, MavSeverity, MavType, FILE_TRANSFER_PROTOCOL_DATA,
    MESSAGE_INTERVAL_DATA, PARAM_ERROR_DATA, PARAM_VALUE_DATA, PING_DATA, STATUSTEXT_DATA, TIMESYNC_DATA,
};
use mavlink::{MAVLinkV2MessageRaw, MavHeader};
use tokio::net::UdpSocket;
use tokio::sync::{mpsc, oneshot, watch};
use tracing::{debug, error, info, warn};

use crate::identity::Identity;
use crate::link::{BridgeLink, CommandSender, SubmitError};
use crate::mission::{Effect, MissionOp, MissionService, PeerKey, VehicleView};
use crate::signing::{self, Signing, SigningKey, Verdict};
use crate::telemetry::{self, Context, StreamSpec, HEARTBEAT_ID, STREAMS};
use crate::tlog::Tlog;
use crate::translate::{self, Action};
use crate::wire::{self, Frame, RawCommand};
use missions::mission::MAX_ITEMS;
use missions::Mission;

mod clock;
mod commands;
mod config;
mod logs;
mod params;
mod peers;
mod receive;
mod startup;
mod streams;
mod tcp;

pub use tcp::{frame_len, split_stream};

pub use config::*;

/// A bound endpoint, ready to [`Bridge::run`].
#[derive(Debug)]
pub struct Bridge {
    socket: UdpSocket,
    listener: Option<tokio::net::TcpListener>,
    config: BridgeConfig,
    link: BridgeLink,
    tlog: Option<Tlog>,
    peers_heard: Arc<AtomicUsize>,
}

impl Bridge {
    /// Binds the socket and opens the tlog.
    pub async fn bind(config: BridgeConfig, link: BridgeLink) -> Result<Self, BridgeError> {
        let socket = UdpSocket::bind(config.listen).await.map_err(|source| BridgeError::Bind { addr: config.listen, source })?;
        let listener = match config.tcp {
            Some(addr) => {
                Some(tokio::net::TcpListener::bind(addr).await.map_err(|source| BridgeError::BindTcp { addr, source })?)
            }
            None => None,
        };
        let tlog = match &config.tlog {
            Some(path) => Some(Tlog::create(path).map_err(|source| BridgeError::Tlog { path: path.clone(), source })?),
            None => None,
        };
        Ok(Bridge { socket, listener, config, link, tlog, peers_heard: Arc::default() })
    }

    /// The address actually bound (the port, when `listen` asked for port 0).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The TCP address actually bound, if TCP is on.
    pub fn tcp_local_addr(&self) -> Option<io::Result<SocketAddr>> {
        self.listener.as_ref().map(tokio::net::TcpListener::local_addr)
    }

    /// Peers heard within the peer timeout, updated once a second while it runs (for
    /// a console).
    pub fn peers_heard(&self) -> Arc<AtomicUsize> {
        self.peers_heard.clone()
    }

    /// Serves until `shutdown` completes; flushes the tlog before returning.
    pub async fn run(self, shutdown: impl Future<Output = ()>) -> Result<BridgeStats, BridgeError> {
        let Bridge { socket, listener, config, link, tlog, peers_heard } = self;
        let BridgeLink { commands, telemetry, params, mut notices, mission, mut reached, mut follow_ups } = link;
        let (done_tx, mut done_rx) = mpsc::channel(crate::link::COMMAND_QUEUE * 2);
        let (tcp_tx, mut tcp_rx) = mpsc::channel(crate::link::COMMAND_QUEUE * 8);
        let mut server = Server::new(&socket, config, Vehicle { commands, telemetry, params, mission }, tlog, done_tx, tcp_tx);
        server.peers_heard = peers_heard;
        // One byte more than the largest datagram we take, so a longer one shows.
        let mut rx_buf = [0u8; MAX_DATAGRAM + 1];
        let tick = tokio::time::sleep(TICK);
        tokio::pin!(tick);
        let mut housekeeping = tokio::time::interval(Duration::from_secs(1));
        tokio::pin!(shutdown);
        let result = loop {
            // Biased toward the timers and the vehicle, receiving last: a socket that
            // stays readable (a flood) must never starve the streams, the heartbeat
            // or the answers to commands already taken.
            tokio::select! {
                biased;
                () = &mut shutdown => break Ok(()),
                () = &mut tick => {
                    server.service_streams();
                    tick.as_mut().reset(tokio::time::Instant::now() + server.clock.wall_tick(TICK));
                }
                _ = housekeeping.tick() => server.housekeeping(),
                Some(done) = done_rx.recv() => server.on_completion(done),
                Some((ticket, outcome)) = follow_ups.recv() => server.on_follow_up(ticket, outcome),
                Some(notice) = notices.recv() => server.on_notice(&notice),
                Some(seq) = reached.recv() => server.on_reached(seq),
                Some(event) = tcp_rx.recv() => server.on_tcp_event(event),
                accepted = tcp::accept(listener.as_ref()) => match accepted {
                    Ok((stream, from)) => server.on_tcp_connect(stream, from),
                    Err(e) => warn!("TCP accept: {e}"),
                },
                received = socket.recv_from(&mut rx_buf) => match received {
                    Ok((n, from)) => server.on_datagram(&rx_buf[..n], from),
                    Err(e) if transient(&e) => debug!("recv: {e}"),
                    Err(e) => break Err(BridgeError::Socket(e)),
                },
            }
        };
        server.close_tlog();
        let stats = server.stats;
        info!(rx_frames = stats.rx_frames, tx_packets = stats.tx_packets, commands = stats.commands, "MAVLink bridge stopped");
        result.map(|()| stats)
    }
}

/// The longest datagram taken: a few MAVLink frames (280 bytes at most each) packed
/// by a router fit; anything longer is not MAVLink traffic and is dropped whole.
pub const MAX_DATAGRAM: usize = 2048;

/// Errors about one datagram or one peer (ICMP port unreachable reported on some
/// systems, an interrupted call): logged, not fatal.
fn transient(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionRefused
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::Interrupted
            | io::ErrorKind::WouldBlock
    )
}

/// The vehicle side as the server sees it.
struct Vehicle {
    commands: CommandSender,
    telemetry: watch::Receiver<VehicleTelemetry>,
    params: watch::Receiver<ParamTable>,
    mission: watch::Receiver<Mission>,
}

#[derive(Debug)]
struct Peer {
    addr: SocketAddr,
    /// `None` for `--out` targets that have not talked.
    last_heard: Option<Instant>,
    permanent: bool,
    /// Per-peer MAVLink sequence, so each peer sees a gap-free stream.
    seq: u8,
    /// Signing link id of the frames sent to this peer: each peer is its own link.
    link_id: u8,
    /// When it last sent a command (COMMAND_LONG, COMMAND_INT, SET_MODE).
    commanded: Option<Instant>,
    /// Index of the next PARAM_VALUE of a parameter list in flight.
    param_next: Option<usize>,
    /// The LOG_DATA still to send of its last LOG_REQUEST_DATA.
    log_send: Option<logs::LogSend>,
    /// What it may still be sent as replies.
    replies: peers::ReplyBudget,
    /// Log lines its requests may still cause.
    log_lines: peers::ReplyBudget,
    /// Its own stream schedule: message intervals are per peer, as ArduPilot's are
    /// per channel, so one client's SET_MESSAGE_INTERVAL changes nothing for another.
    streams: Vec<StreamState>,
    /// A TCP client's frame queue (None: a UDP peer).
    tcp: Option<mpsc::Sender<Vec<u8>>>,
    /// A TCP client's reader task, ended when the peer is dropped (timed out,
    /// evicted), which closes the connection.
    tcp_reader: Option<tokio::task::AbortHandle>,
    /// The ignored message kinds it has been told of ([`receive::Ignored`] bits).
    told_ignored: u8,
}

/// Link id of signed frames that go to no peer in the table (the tlog when nobody
/// listens, replies when the table is full); peers are numbered from 1.
const UNLISTED_LINK_ID: u8 = 0;

/// Who gets told when a vehicle request completes.
#[derive(Debug, Clone, Copy)]
enum Responder {
    /// COMMAND_ACK to the sender.
    Ack { to: SocketAddr, sysid: u8, compid: u8, command: u16, key: SenderKey, cmd_key: [u32; 10] },
    /// PARAM_VALUE of `index` (a PARAM_SET from `to`, when the value was `old`): to
    /// `to`, and to every other peer within its reply budget when the value changed;
    /// PARAM_ERROR to `to` on a refusal.
    ParamValue { index: usize, old: Option<f64>, to: SocketAddr, sysid: u8, compid: u8 },
    /// Nobody (SET_POSITION_TARGET has no ACK); denials still raise a STATUSTEXT to `to`.
    Silent { to: SocketAddr },
    /// The mission protocol, which answers with a MISSION_ACK or MISSION_CURRENT.
    Mission { key: PeerKey, op: MissionOp },
}

impl Responder {
    /// The command answered, for a COMMAND_ACK.
    fn command(&self) -> Option<u16> {
        match *self {
            Responder::Ack { command, .. } => Some(command),
            _ => None,
        }
    }

    /// Who asked: the reason of a refusal goes to it alone, as ArduPilot sends a
    /// command's replies on the channel it came from (one client's refused commands
    /// must not flood every operator's console).
    fn requester(&self) -> SocketAddr {
        match *self {
            Responder::Ack { to, .. } | Responder::ParamValue { to, .. } | Responder::Silent { to } => to,
            Responder::Mission { key, .. } => key.0,
        }
    }
}

type SenderKey = (SocketAddr, u8, u8);

/// The sender's most recent command, for retransmission detection.
#[derive(Debug)]
struct Recent {
    cmd_key: [u32; 10],
    at: Instant,
    /// `None` while the vehicle has not answered.
    result: Option<MavResult>,
    /// Retransmissions received while in flight, each owed its own ACK.
    owed: u32,
}

#[derive(Debug)]
pub(crate) struct Completion {
    id: u64,
    outcome: CommandOutcome,
}

#[derive(Debug, Clone, Copy)]
struct StreamState {
    spec: StreamSpec,
    /// Simulated time between messages.
    interval: Option<Duration>,
    /// When it is next due, on the stream clock, s.
    next_due_s: f64,
    /// Wall time it was last sent (the heartbeat's wall-time floor).
    last_sent: Option<Instant>,
}

fn default_interval(spec: &StreamSpec) -> Option<Duration> {
    (spec.default_hz > 0.0).then(|| telemetry::interval_from_secs(1.0 / spec.default_hz))
}

/// Every stream at its default rate, due at once.
fn default_streams() -> Vec<StreamState> {
    STREAMS
        .iter()
        .map(|spec| StreamState { spec: *spec, interval: default_interval(spec), next_due_s: f64::NEG_INFINITY, last_sent: None })
        .collect()
}

/// Bytes of text one STATUSTEXT carries.
const STATUSTEXT_LEN: usize = 50;

struct Server<'a> {
    socket: &'a UdpSocket,
    config: BridgeConfig,
    vehicle: Vehicle,
    tlog: Option<Tlog>,
    done_tx: mpsc::Sender<Completion>,
    peers: Vec<Peer>,
    /// The default schedule, for the tlog while no peer is listening.
    streams: Vec<StreamState>,
    /// Simulated time, as the streams count it.
    clock: clock::StreamClock,
    recent: HashMap<SenderKey, Recent>,
    pending: HashMap<u64, Responder>,
    /// Commands the vehicle answered in progress, by ticket, and when.
    in_progress: HashMap<Ticket, (Responder, Instant)>,
    /// Final outcomes that overtook their in-progress answer.
    early: HashMap<Ticket, CommandOutcome>,
    next_id: u64,
    frames: Vec<Frame>,
    outbox: Vec<MavMessage>,
    tx_raw: MAVLinkV2MessageRaw,
    stats: BridgeStats,
    last_mode: FlightMode,
    unix_epoch_us: u64,
    /// Id of the last multi-chunk STATUSTEXT (0 is reserved for single ones).
    statustext_id: u16,
    /// Wall time of the last HEARTBEAT from a ground station (MAV_TYPE_GCS).
    gcs_last_heard: Option<Instant>,
    /// The vehicle has been told the ground link is lost.
    gcs_lost: bool,
    missions: MissionService,
    /// Reused buffer of the mission service's effects.
    effects: Vec<Effect>,
    /// Current item and item count last seen, to send MISSION_CURRENT on change.
    last_mission: (u16, u16),
    /// FENCE_STATUS's breach count when last seen.
    last_breach_count: u16,
    /// MAVLink 2 signing state, with a key.
    signing: Option<Signing>,
    /// Link id the next new peer gets.
    next_link_id: u8,
    /// Signing rejects already announced by STATUSTEXT.
    rejects_reported: u64,
    /// The reply budget and log budget all peers outside the table share.
    unlisted_replies: peers::ReplyBudget,
    unlisted_log_lines: peers::ReplyBudget,
    /// Tlog errors already announced by STATUSTEXT.
    tlog_errors_reported: u64,
    /// Peers heard within the peer timeout, for [`Bridge::peers_heard`].
    peers_heard: Arc<AtomicUsize>,
    /// Handed to each TCP client's reader.
    tcp_events: mpsc::Sender<tcp::TcpEvent>,
    /// ArduPlane's start-up and what of it has been sent.
    startup: startup::StartupProgress,
    /// The RC overrides in force, for RC_CHANNELS.
    rc: RcEcho,
    /// An out-of-range override has been announced.
    rc_range_reported: bool,
}

impl<'a> Server<'a> {
    fn new(
        socket: &'a UdpSocket,
        config: BridgeConfig,
        vehicle: Vehicle,
        tlog: Option<Tlog>,
        done_tx: mpsc::Sender<Completion>,
        tcp_events: mpsc::Sender<tcp::TcpEvent>,
    ) -> Self {
        let now = Instant::now();
        let peers: Vec<Peer> =
            (1u8..).zip(&config.outs).map(|(link_id, &addr)| Peer::new(addr, None, true, link_id, now)).collect();
        let next_link_id = (peers.len() % 255) as u8 + 1;
        let signing = config.signing.clone().map(Signing::new);
        let streams = default_streams();
        let t = *vehicle.telemetry.borrow();
        let unix_now_us = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0);
        let missions = MissionService::new(config.identity);
        let startup = startup::StartupProgress::new(config.prearm_wait_s);
        Server {
            startup,
            signing,
            next_link_id,
            rejects_reported: 0,
            unlisted_replies: peers::ReplyBudget::full(now),
            unlisted_log_lines: peers::ReplyBudget::log_lines(now),
            tlog_errors_reported: 0,
            peers_heard: Arc::default(),
            tcp_events,
            rc: RcEcho::default(),
            rc_range_reported: false,
            missions,
            effects: Vec::with_capacity(8),
            last_mission: (t.mission_seq, t.mission_count),
            last_breach_count: t.fence.breach_count,
            socket,
            config,
            vehicle,
            tlog,
            done_tx,
            peers,
            streams,
            clock: clock::StreamClock::new(t.time_s, now),
            recent: HashMap::new(),
            pending: HashMap::new(),
            in_progress: HashMap::new(),
            early: HashMap::new(),
            next_id: 0,
            statustext_id: 0,
            gcs_last_heard: None,
            gcs_lost: false,
            frames: Vec::with_capacity(8),
            outbox: Vec::with_capacity(8),
            tx_raw: MAVLinkV2MessageRaw::new(),
            stats: BridgeStats::default(),
            last_mode: t.mode,
            unix_epoch_us: unix_now_us.saturating_sub((t.time_s.max(0.0) * 1e6) as u64),
        }
    }

    fn header(&self, sequence: u8) -> MavHeader {
        MavHeader { system_id: u32::from(self.config.system_id), component_id: self.config.component_id, sequence }
    }

    fn context(&self) -> Context {
        let rx = self.stats.rx_datagrams.max(1);
        Context {
            identity: self.config.identity,
            unix_epoch_us: self.unix_epoch_us,
            rx_errors: self.stats.rx_bad_datagrams + self.stats.rx_parse_errors,
            rx_drop_rate_cpct: ((self.stats.rx_bad_datagrams * 10_000) / rx).min(10_000) as u16,
            signing_rejects: self.signing.is_some().then(|| self.stats.signing_rejects()),
            startup: self.startup_state(),
            battery_monitor: MonitorKind::from_param(self.vehicle.params.borrow().read(names::BATT_MONITOR)),
            rc_pulses_us: self.rc_pulses_us(),
        }
    }

    /// The live overrides per channel, us (0: none), on the vehicle's clock and its
    /// `RC_OVERRIDE_TIME`.
    fn rc_pulses_us(&self) -> [u16; crate::rc::RC_CHANNELS] {
        let now_s = self.vehicle.telemetry.borrow().time_s;
        let timeout_s = self.vehicle.params.borrow().read(interface::names::RC_OVERRIDE_TIME);
        self.rc.pulses(now_s, timeout_s)
    }

    /// An RC override from the ground station: kept for RC_CHANNELS and handed to the
    /// vehicle as sticks; an out-of-range field is not taken, and said once.
    fn take_rc_override(&mut self, o: RcOverride, from: SocketAddr) {
        if let Some((channel, pulse)) = o.out_of_range() {
            if !self.rc_range_reported {
                self.rc_range_reported = true;
                let (lo, hi) = (PULSE_VALID_US.start(), PULSE_VALID_US.end());
                let text = format!("RC override ignored: ch{channel} {pulse} outside {lo}-{hi} us");
                self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &text);
            }
        }
        let now_s = self.vehicle.telemetry.borrow().time_s;
        self.rc.apply(&o, now_s);
        self.dispatch(Action::Vehicle(VehicleCommand::Sticks(o.stick_input())), Responder::Silent { to: from }, from);
    }

    // ---- mission protocol ------------------------------------------------------------

    /// Runs a mission-protocol handler against the vehicle's current state, then
    /// carries out what it asked for. The watch borrows end before anything is sent.
    fn with_missions(&mut self, f: impl FnOnce(&mut MissionService, &VehicleView, &mut Vec<Effect>)) {
        let mut effects = std::mem::take(&mut self.effects);
        {
            let telemetry = *self.vehicle.telemetry.borrow();
            let params = self.vehicle.params.borrow();
            let mission = self.vehicle.mission.borrow();
            let view = VehicleView { telemetry: &telemetry, params: &params, mission: &mission };
            f(&mut self.missions, &view, &mut effects);
        }
        self.run_effects(&mut effects);
        self.effects = effects;
    }

    fn run_effects(&mut self, effects: &mut Vec<Effect>) {
        for effect in effects.drain(..) {
            match effect {
                Effect::Reply { to, msg } => self.send_to(to, &msg),
                Effect::Text { to, severity, text } => self.statustext_to(to, severity, &text),
                Effect::Submit { key, op, command } => {
                    self.dispatch(Action::Vehicle(command), Responder::Mission { key, op }, key.0)
                }
            }
        }
    }

    fn on_reached(&mut self, seq: u16) {
        let msg = self.missions.reached(seq);
        self.broadcast(&msg);
    }

    fn on_notice(&mut self, notice: &Notice) {
        let severity = match notice.severity {
            Severity::Critical => MavSeverity::MAV_SEVERITY_CRITICAL,
            Severity::Error => MavSeverity::MAV_SEVERITY_ERROR,
            Severity::Warning => MavSeverity::MAV_SEVERITY_WARNING,
            Severity::Notice => MavSeverity::MAV_SEVERITY_NOTICE,
            Severity::Info => MavSeverity::MAV_SEVERITY_INFO,
        };
        self.statustext(severity, &notice.text);
    }

    fn housekeeping(&mut self) {
        let now = Instant::now();
        self.check_ground_link(now);
        // TCP clients too: a connection that sends no whole frame for the timeout is
        // closed, or eight silent ones would lock every real client out.
        let mut i = 0;
        while i < self.peers.len() {
            let p = &self.peers[i];
            if p.permanent || p.last_heard.is_some_and(|t| now - t < PEER_TIMEOUT) {
                i += 1;
                continue;
            }
            let p = self.peers.remove(i);
            info!(addr = %p.addr, tcp = p.tcp.is_some(), "peer timed out");
            p.close();
        }
        let heard = self.peers.iter().filter(|p| p.last_heard.is_some_and(|t| now - t < PEER_TIMEOUT)).count();
        self.peers_heard.store(heard, Ordering::Relaxed);
        self.recent.retain(|_, r| now - r.at < RETRANSMIT_WINDOW || r.result.is_none());
        let overdue: Vec<Ticket> =
            self.in_progress.iter().filter(|(_, (_, at))| now - *at > IN_PROGRESS_TIMEOUT).map(|(t, _)| *t).collect();
        for ticket in overdue {
            if let Some((responder, _)) = self.in_progress.remove(&ticket) {
                self.finish(responder, MavResult::MAV_RESULT_FAILED, Some("vehicle did not finish the command"));
            }
        }
        self.early.clear();
        self.report_signing_rejects();
        self.flush_tlog();
        self.report_tlog_loss();
    }

    /// At most once a second, and only when the count grew: a STATUSTEXT with the
    /// signing rejects so far, so an operator sees that someone talks without the key.
    fn report_signing_rejects(&mut self) {
        let total = self.stats.signing_rejects();
        if self.signing.is_none() || total == self.rejects_reported {
            return;
        }
        self.rejects_reported = total;
        let s = self.stats;
        let text = format!(
            "Signing: {total} frames ignored (unsigned {}, bad signature {}, replay {})",
            s.rx_unsigned, s.rx_bad_signature, s.rx_replayed
        );
        warn!("{text}");
        self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &text);
    }

    /// At most once a second, when the count grew: a STATUSTEXT that the tlog is
    /// losing records (a full disk), so the operator knows the log is incomplete.
    fn report_tlog_loss(&mut self) {
        let errors = self.stats.tlog_errors;
        if errors == self.tlog_errors_reported {
            return;
        }
        self.tlog_errors_reported = errors;
        let text = format!("Tlog incomplete: {errors} writes failed");
        self.statustext(MavSeverity::MAV_SEVERITY_ERROR, &text);
    }

    /// The clean end of the tlog: flushed, synced, closed.
    fn close_tlog(&mut self) {
        if let Some(tlog) = self.tlog.take() {
            if let Err(e) = tlog.close() {
                self.stats.tlog_errors += 1;
                error!("tlog close failed, the log is incomplete: {e}");
            }
        }
    }

    fn flush_tlog(&mut self) {
        if let Some(tlog) = &mut self.tlog {
            if let Err(e) = tlog.flush() {
                self.stats.tlog_errors += 1;
                if self.stats.tlog_errors.is_power_of_two() {
                    error!(errors = self.stats.tlog_errors, "tlog flush failed, the log is incomplete: {e}");
                }
            }
        }
    }
}
