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
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use autopilot::vehicle::{
    CommandOutcome, FlightMode, Notice, ParamKind, ParamTable, Severity, Ticket, VehicleCommand, VehicleTelemetry,
};
use mavlink::dialects::ardupilotmega::{
    MavMessage, MavModeFlag, MavParamError, MavParamType, MavResult, MavSeverity, MavType, FILE_TRANSFER_PROTOCOL_DATA,
    MESSAGE_INTERVAL_DATA, PARAM_ERROR_DATA, PARAM_VALUE_DATA, PING_DATA, STATUSTEXT_DATA, TIMESYNC_DATA,
};
use mavlink::{MAVLinkV2MessageRaw, MavHeader};
use tokio::net::UdpSocket;
use tokio::sync::{mpsc, oneshot, watch};
use tracing::{debug, info, warn};

use crate::identity::Identity;
use crate::link::{BridgeLink, CommandSender, SubmitError};
use crate::mission::{Effect, MissionOp, MissionService, PeerKey, VehicleView};
use crate::signing::{self, Signing, SigningKey, Verdict};
use crate::telemetry::{self, Context, StreamSpec, HEARTBEAT_ID, STREAMS};
use crate::tlog::Tlog;
use crate::translate::{self, Action};
use crate::wire::{self, Frame, RawCommand};
use missions::Mission;

/// Default listening address: loopback only; other interfaces need an explicit
/// `--listen`. Ground stations reply to this port (it is also the source port of all
/// telemetry).
pub const DEFAULT_LISTEN_PORT: u16 = 14555;
/// Default ground-station port (QGroundControl, MAVProxy), as PX4 and ArduPilot SITL.
pub const DEFAULT_GCS_PORT: u16 = 14550;
/// Default API port (MAVSDK), as PX4 SITL.
pub const DEFAULT_API_PORT: u16 = 14540;
/// How far `--instance` shifts every port, per instance.
pub const INSTANCE_PORT_STRIDE: u16 = 10;

/// Peers learnt from traffic that stay silent this long are dropped (ground stations
/// send a heartbeat every second).
const PEER_TIMEOUT: Duration = Duration::from_secs(30);
/// Most peers tracked at once; further talkers are served replies but get no stream.
const MAX_PEERS: usize = 32;
/// A command equal to the sender's previous one within this window is a retransmission:
/// it is answered again with the first outcome, not executed again. A COMMAND_LONG with
/// confirmation 0 is by definition a first transmission and always executes; COMMAND_INT
/// and SET_MODE have no such counter, so equality within the window decides.
const RETRANSMIT_WINDOW: Duration = Duration::from_secs(3);
/// How long a command may wait for the vehicle before it is answered FAILED.
const VEHICLE_TIMEOUT: Duration = Duration::from_secs(3);
/// How long a command the vehicle answered in progress may wait for its final
/// outcome (a controller build: seconds in a debug build) before it is answered FAILED.
const IN_PROGRESS_TIMEOUT: Duration = Duration::from_secs(60);
/// Stream scheduler resolution.
const TICK: Duration = Duration::from_millis(10);
/// SET_MODE (message 11) is acknowledged with this command number, as ArduPilot does.
const SET_MODE_MSG_ID: u16 = 11;

/// Everything the endpoint needs to start.
#[derive(Debug, Clone)]
pub struct BridgeConfig {
    /// Address the socket binds (telemetry also leaves from it).
    pub listen: SocketAddr,
    /// Permanent telemetry targets (`--out`), served whether or not they talk.
    pub outs: Vec<SocketAddr>,
    /// HEARTBEAT identity.
    pub identity: Identity,
    /// Our system id.
    pub system_id: u8,
    /// Our component id (MAV_COMP_ID_AUTOPILOT1 = 1).
    pub component_id: u8,
    /// Where to record every packet sent and received.
    pub tlog: Option<PathBuf>,
    /// MAVLink 2 signing secret (`--signing-key`). With it, only frames signed with it
    /// are acted on and everything sent is signed; without it, nothing is signed or
    /// checked.
    pub signing: Option<SigningKey>,
}

impl BridgeConfig {
    /// Defaults of instance `instance`: every port shifted by 10 per instance, system
    /// id 1 + instance.
    pub fn for_instance(instance: u16) -> Self {
        let shift = instance.saturating_mul(INSTANCE_PORT_STRIDE);
        let lo = |port: u16| SocketAddr::from(([127, 0, 0, 1], port.saturating_add(shift)));
        BridgeConfig {
            listen: lo(DEFAULT_LISTEN_PORT),
            outs: vec![lo(DEFAULT_GCS_PORT), lo(DEFAULT_API_PORT)],
            identity: Identity::ArdupilotPlane,
            system_id: u8::try_from(1 + instance).unwrap_or(u8::MAX),
            component_id: 1,
            tlog: None,
            signing: None,
        }
    }
}

impl Default for BridgeConfig {
    fn default() -> Self {
        Self::for_instance(0)
    }
}

/// Why the endpoint could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The socket could not be bound.
    #[error("cannot bind UDP {addr}: {source}")]
    Bind { addr: SocketAddr, source: io::Error },
    /// The tlog could not be created.
    #[error("cannot create tlog {path}: {source}")]
    Tlog { path: PathBuf, source: io::Error },
    /// The socket failed in a way that is not about one peer.
    #[error("UDP socket failed: {0}")]
    Socket(io::Error),
}

/// Counters, returned when the endpoint stops (and logged).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BridgeStats {
    /// Datagrams received.
    pub rx_datagrams: u64,
    /// Valid frames received.
    pub rx_frames: u64,
    /// Datagrams without one valid frame (garbage, bad CRC, unknown message).
    pub rx_bad_datagrams: u64,
    /// CRC-valid frames whose payload did not decode (e.g. an invalid enum value).
    pub rx_parse_errors: u64,
    /// Datagrams sent.
    pub tx_packets: u64,
    /// Sends that failed (logged).
    pub tx_errors: u64,
    /// Commands answered (ACKs sent, retransmissions included).
    pub acks: u64,
    /// Tlog writes that failed (logged).
    pub tlog_errors: u64,
    /// Commands received (COMMAND_LONG, COMMAND_INT, SET_MODE), retransmissions included.
    pub commands: u64,
    /// ACKs with MAV_RESULT_ACCEPTED.
    pub acks_accepted: u64,
    /// ACKs with MAV_RESULT_DENIED.
    pub acks_denied: u64,
    /// With a signing key: frames ignored because they were not signed.
    pub rx_unsigned: u64,
    /// With a signing key: frames ignored because their signature was wrong.
    pub rx_bad_signature: u64,
    /// With a signing key: correctly signed frames ignored as replays.
    pub rx_replayed: u64,
}

impl BridgeStats {
    /// Frames ignored by the signing checks.
    pub fn signing_rejects(&self) -> u64 {
        self.rx_unsigned + self.rx_bad_signature + self.rx_replayed
    }
}

/// A bound endpoint, ready to [`Bridge::run`].
#[derive(Debug)]
pub struct Bridge {
    socket: UdpSocket,
    config: BridgeConfig,
    link: BridgeLink,
    tlog: Option<Tlog>,
}

impl Bridge {
    /// Binds the socket and opens the tlog.
    pub async fn bind(config: BridgeConfig, link: BridgeLink) -> Result<Self, BridgeError> {
        let socket = UdpSocket::bind(config.listen).await.map_err(|source| BridgeError::Bind { addr: config.listen, source })?;
        let tlog = match &config.tlog {
            Some(path) => Some(Tlog::create(path).map_err(|source| BridgeError::Tlog { path: path.clone(), source })?),
            None => None,
        };
        Ok(Bridge { socket, config, link, tlog })
    }

    /// The address actually bound (the port, when `listen` asked for port 0).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// Serves until `shutdown` completes; flushes the tlog before returning.
    pub async fn run(self, shutdown: impl Future<Output = ()>) -> Result<BridgeStats, BridgeError> {
        let Bridge { socket, config, link, tlog } = self;
        let BridgeLink { commands, telemetry, params, mut notices, mission, mut reached, mut follow_ups } = link;
        let (done_tx, mut done_rx) = mpsc::channel(crate::link::COMMAND_QUEUE * 2);
        let mut server = Server::new(&socket, config, Vehicle { commands, telemetry, params, mission }, tlog, done_tx);
        // One byte more than the largest datagram we take, so a longer one shows.
        let mut rx_buf = [0u8; MAX_DATAGRAM + 1];
        let mut tick = tokio::time::interval(TICK);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let mut housekeeping = tokio::time::interval(Duration::from_secs(1));
        tokio::pin!(shutdown);
        let result = loop {
            tokio::select! {
                biased;
                () = &mut shutdown => break Ok(()),
                received = socket.recv_from(&mut rx_buf) => match received {
                    Ok((n, from)) => server.on_datagram(&rx_buf[..n], from),
                    Err(e) if transient(&e) => debug!("recv: {e}"),
                    Err(e) => break Err(BridgeError::Socket(e)),
                },
                Some(done) = done_rx.recv() => server.on_completion(done),
                Some((ticket, outcome)) = follow_ups.recv() => server.on_follow_up(ticket, outcome),
                Some(notice) = notices.recv() => server.on_notice(&notice),
                Some(seq) = reached.recv() => server.on_reached(seq),
                _ = tick.tick() => server.service_streams(),
                _ = housekeeping.tick() => server.housekeeping(),
            }
        };
        server.close_tlog();
        let stats = server.stats;
        info!(?stats, "MAVLink bridge stopped");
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
}

/// Link id of signed frames that go to no peer in the table (the tlog when nobody
/// listens, replies when the table is full); peers are numbered from 1.
const UNLISTED_LINK_ID: u8 = 0;

/// Who gets told when a vehicle request completes.
#[derive(Debug, Clone, Copy)]
enum Responder {
    /// COMMAND_ACK to the sender.
    Ack { to: SocketAddr, sysid: u8, compid: u8, command: u16, key: SenderKey, cmd_key: [u32; 10] },
    /// PARAM_VALUE of `index` to every peer.
    ParamValue { index: usize, to: SocketAddr, sysid: u8, compid: u8 },
    /// Nobody (SET_POSITION_TARGET has no ACK); denials still raise a STATUSTEXT.
    Silent,
    /// The mission protocol, which answers with a MISSION_ACK or MISSION_CURRENT.
    Mission { key: PeerKey, op: MissionOp },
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
    interval: Option<Duration>,
    next_due: Instant,
}

fn default_interval(spec: &StreamSpec) -> Option<Duration> {
    (spec.default_hz > 0.0).then(|| telemetry::interval_from_secs(1.0 / spec.default_hz))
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
    streams: Vec<StreamState>,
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
    /// MAVLink 2 signing state, with a key.
    signing: Option<Signing>,
    /// Link id the next new peer gets.
    next_link_id: u8,
    /// Signing rejects already announced by STATUSTEXT.
    rejects_reported: u64,
}

impl<'a> Server<'a> {
    fn new(
        socket: &'a UdpSocket,
        config: BridgeConfig,
        vehicle: Vehicle,
        tlog: Option<Tlog>,
        done_tx: mpsc::Sender<Completion>,
    ) -> Self {
        let now = Instant::now();
        let peers: Vec<Peer> = (1u8..)
            .zip(&config.outs)
            .map(|(link_id, &addr)| Peer { addr, last_heard: None, permanent: true, seq: 0, link_id })
            .collect();
        let next_link_id = (peers.len() % 255) as u8 + 1;
        let signing = config.signing.clone().map(Signing::new);
        let streams =
            STREAMS.iter().map(|spec| StreamState { spec: *spec, interval: default_interval(spec), next_due: now }).collect();
        let t = *vehicle.telemetry.borrow();
        let unix_now_us = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0);
        let missions = MissionService::new(config.identity);
        Server {
            signing,
            next_link_id,
            rejects_reported: 0,
            missions,
            effects: Vec::with_capacity(8),
            last_mission: (t.mission_seq, t.mission_count),
            socket,
            config,
            vehicle,
            tlog,
            done_tx,
            peers,
            streams,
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
        }
    }

    // ---- sending -------------------------------------------------------------------

    /// Sends the first `len` bytes of the transmit buffer to `to`.
    fn send_encoded(&mut self, len: usize, to: SocketAddr) {
        match self.socket.try_send_to(&self.tx_raw.raw_bytes()[..len], to) {
            Ok(_) => self.stats.tx_packets += 1,
            Err(e) => {
                self.stats.tx_errors += 1;
                // Log the first error and then every power of two, so a dead peer
                // cannot flood the log but the problem stays visible.
                if self.stats.tx_errors.is_power_of_two() {
                    warn!(%to, errors = self.stats.tx_errors, "send failed: {e}");
                }
            }
        }
    }

    fn record(&mut self, bytes: &[u8]) {
        record_into(&mut self.tlog, &mut self.stats, bytes);
    }

    /// Records the first `len` bytes of the transmit buffer (no copy: the tlog and the
    /// buffer are disjoint fields).
    fn record_encoded(&mut self, len: usize) {
        record_into(&mut self.tlog, &mut self.stats, &self.tx_raw.raw_bytes()[..len]);
    }

    fn peer_index(&mut self, addr: SocketAddr) -> Option<usize> {
        self.peers.iter().position(|p| p.addr == addr)
    }

    /// Encodes `msg` into the transmit buffer, signed for link `link_id` when signing;
    /// returns the frame's length.
    fn encode(&mut self, seq: u8, msg: &MavMessage, link_id: u8) -> usize {
        let header = self.header(seq);
        wire::encode(&mut self.tx_raw, header, msg, self.signing.is_some());
        self.seal(link_id)
    }

    /// Signs the frame in the transmit buffer (when signing) for link `link_id`; returns
    /// its length.
    fn seal(&mut self, link_id: u8) -> usize {
        if let Some(signing) = &mut self.signing {
            signing.sign(&mut self.tx_raw, link_id, signing::timestamp_now());
        }
        self.tx_raw.raw_bytes().len()
    }

    /// Encodes `msg` for peer `index` (its own sequence) and sends it.
    fn send_to_peer(&mut self, index: usize, msg: &MavMessage, log: bool) {
        let Some(peer) = self.peers.get_mut(index) else {
            return;
        };
        let seq = peer.seq;
        peer.seq = peer.seq.wrapping_add(1);
        let (to, link_id) = (peer.addr, peer.link_id);
        let len = self.encode(seq, msg, link_id);
        if log {
            self.record_encoded(len);
        }
        self.send_encoded(len, to);
    }

    /// Sends `msg` to `to` only (a reply). Replies to a peer not in the table (table
    /// full) use sequence 0.
    fn send_to(&mut self, to: SocketAddr, msg: &MavMessage) {
        match self.peer_index(to) {
            Some(i) => self.send_to_peer(i, msg, true),
            None => {
                let len = self.encode(0, msg, UNLISTED_LINK_ID);
                self.record_encoded(len);
                self.send_encoded(len, to);
            }
        }
    }

    /// Sends `msg` to every peer; the tlog gets it once.
    fn broadcast(&mut self, msg: &MavMessage) {
        if self.peers.is_empty() {
            if self.tlog.is_some() {
                let len = self.encode(0, msg, UNLISTED_LINK_ID);
                self.record_encoded(len);
            }
            return;
        }
        for i in 0..self.peers.len() {
            self.send_to_peer(i, msg, i == 0);
        }
    }

    fn send_ack(&mut self, to: SocketAddr, sysid: u8, compid: u8, command: u16, result: MavResult) {
        let (seq, link_id) = match self.peer_index(to) {
            Some(i) => {
                let s = self.peers[i].seq;
                self.peers[i].seq = s.wrapping_add(1);
                (s, self.peers[i].link_id)
            }
            None => (0, UNLISTED_LINK_ID),
        };
        let header = self.header(seq);
        // MAVLink: progress of an IN_PROGRESS answer, UINT8_MAX when unknown (a build's is).
        let progress = if result == MavResult::MAV_RESULT_IN_PROGRESS { u8::MAX } else { 0 };
        let signed = self.signing.is_some();
        wire::encode_command_ack(&mut self.tx_raw, header, command, (result as u8, progress), sysid, compid, signed);
        let len = self.seal(link_id);
        self.record_encoded(len);
        self.send_encoded(len, to);
        self.stats.acks += 1;
        match result {
            MavResult::MAV_RESULT_ACCEPTED => self.stats.acks_accepted += 1,
            MavResult::MAV_RESULT_DENIED => self.stats.acks_denied += 1,
            _ => {}
        }
    }

    fn statustext(&mut self, severity: MavSeverity, text: &str) {
        // One STATUSTEXT carries 50 bytes. Longer texts go out in chunks sharing a
        // non-zero id (MAVLink 2), ended by a chunk shorter than 50 bytes, so that
        // MAVProxy and QGroundControl show the whole reason, not its first 50 bytes.
        let text: String = text.chars().filter(char::is_ascii).collect();
        if text.len() <= STATUSTEXT_LEN {
            let msg = MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: text.as_str().into(), id: 0, chunk_seq: 0 });
            self.broadcast(&msg);
            return;
        }
        self.statustext_id = self.statustext_id.checked_add(1).unwrap_or(1);
        let id = self.statustext_id;
        let chunks: Vec<&str> = text.as_bytes().chunks(STATUSTEXT_LEN).filter_map(|c| std::str::from_utf8(c).ok()).collect();
        let ends_short = text.len() % STATUSTEXT_LEN != 0;
        for (seq, chunk) in chunks.iter().copied().chain((!ends_short).then_some("")).enumerate() {
            let msg = MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: chunk.into(), id, chunk_seq: seq as u8 });
            self.broadcast(&msg);
        }
    }

    // ---- receiving -----------------------------------------------------------------

    fn on_datagram(&mut self, data: &[u8], from: SocketAddr) {
        self.stats.rx_datagrams += 1;
        if data.len() > MAX_DATAGRAM {
            // The kernel cut it to our buffer: whatever it held is incomplete.
            self.stats.rx_bad_datagrams += 1;
            debug!(%from, "datagram longer than {MAX_DATAGRAM} bytes dropped");
            return;
        }
        let mut frames = std::mem::take(&mut self.frames);
        wire::frames(data, &mut frames);
        if frames.is_empty() {
            self.stats.rx_bad_datagrams += 1;
            debug!(%from, len = data.len(), "datagram without a valid MAVLink frame");
        } else {
            let mut touched = false;
            for frame in &frames {
                self.stats.rx_frames += 1;
                self.record(frame.bytes());
                if !self.authentic(frame) {
                    continue;
                }
                // Only an authentic frame makes its sender a peer (and gets it streams).
                if !touched {
                    self.touch_peer(from);
                    touched = true;
                }
                self.on_frame(frame, from);
            }
        }
        self.frames = frames;
    }

    /// Without a key every frame; with one, frames signed with it and new on their
    /// stream. Nothing unsigned is acted on, not even a heartbeat or a read request:
    /// ArduPilot accepts only RADIO_STATUS unsigned (radios do not sign), which the
    /// bridge does not handle, and a read (a parameter list, a mission download) would
    /// hand the vehicle's configuration to whoever asks and amplify one datagram into
    /// hundreds. Rejects are counted by reason.
    fn authentic(&mut self, frame: &Frame) -> bool {
        let Some(signing) = &mut self.signing else {
            return true;
        };
        let verdict = signing.check(&frame.raw, signing::timestamp_now());
        match verdict {
            Verdict::Accepted => return true,
            Verdict::Unsigned => self.stats.rx_unsigned += 1,
            Verdict::BadSignature => self.stats.rx_bad_signature += 1,
            Verdict::Replay => self.stats.rx_replayed += 1,
        }
        debug!(id = frame.message_id, sysid = frame.header.system_id, ?verdict, "frame refused by signing");
        false
    }

    fn touch_peer(&mut self, from: SocketAddr) {
        let now = Instant::now();
        if let Some(p) = self.peers.iter_mut().find(|p| p.addr == from) {
            p.last_heard = Some(now);
        } else if self.peers.len() < MAX_PEERS {
            info!(%from, "new MAVLink peer");
            let link_id = self.next_link_id;
            // 1..=255, then round again: link ids only need to differ between the peers
            // of the moment, and at most 32 are tracked.
            self.next_link_id = self.next_link_id % 255 + 1;
            self.peers.push(Peer { addr: from, last_heard: Some(now), permanent: false, seq: 0, link_id });
        }
    }

    fn for_us(&self, target_system: u8, target_component: u8) -> bool {
        (target_system == self.config.system_id || target_system == 0)
            && (target_component == self.config.component_id || target_component == 0)
    }

    fn on_frame(&mut self, frame: &Frame, from: SocketAddr) {
        let sysid = u8::try_from(frame.header.system_id).unwrap_or(u8::MAX);
        let compid = frame.header.component_id;
        if sysid == self.config.system_id && compid == self.config.component_id {
            // Our own packets echoed back by a router: not a client.
            return;
        }
        match frame.message_id {
            wire::COMMAND_LONG_ID => self.on_command(wire::decode_command_long(frame.payload()), from, sysid, compid),
            wire::COMMAND_INT_ID => self.on_command(wire::decode_command_int(frame.payload()), from, sysid, compid),
            wire::MISSION_ITEM_ID | wire::MISSION_ITEM_INT_ID => {
                let item = wire::decode_mission_item(frame.payload(), frame.message_id == wire::MISSION_ITEM_INT_ID);
                if self.for_us(item.target_system, item.target_component) {
                    let now = Instant::now();
                    self.with_missions(|m, view, out| m.on_item((from, sysid, compid), &item, view, now, out));
                }
            }
            _ => match frame.parse() {
                Ok(msg) => self.on_message(msg, from, sysid, compid),
                Err(e) => {
                    self.stats.rx_parse_errors += 1;
                    debug!(%from, id = frame.message_id, "undecodable payload: {e}");
                }
            },
        }
    }

    fn on_message(&mut self, msg: MavMessage, from: SocketAddr, sysid: u8, compid: u8) {
        match msg {
            MavMessage::SET_MODE(m) => {
                if m.target_system != self.config.system_id {
                    return;
                }
                let action = if m.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED) {
                    translate::mode_action(m.custom_mode)
                } else {
                    Action::Reply(MavResult::MAV_RESULT_DENIED, Some("set mode: only custom modes are supported".into()))
                };
                self.stats.commands += 1;
                let key = (from, sysid, compid);
                let cmd_key = [u32::from(SET_MODE_MSG_ID), m.custom_mode, 0, 0, 0, 0, 0, 0, 0, 0];
                self.dispatch(action, Responder::Ack { to: from, sysid, compid, command: SET_MODE_MSG_ID, key, cmd_key }, from);
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(m) => {
                if !self.for_us(m.target_system, m.target_component) {
                    return;
                }
                let t = *self.vehicle.telemetry.borrow();
                let action = translate::position_target(&m, &t);
                self.dispatch(action, Responder::Silent, from);
            }
            MavMessage::PARAM_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                let count = self.vehicle.params.borrow().len();
                for i in 0..count {
                    if let Some(v) = self.param_value(i) {
                        self.send_to(from, &v);
                    }
                }
            }
            MavMessage::PARAM_REQUEST_READ(m) => {
                if !self.for_us(m.target_system, m.target_component) {
                    return;
                }
                let index = if m.param_index >= 0 {
                    Some(m.param_index as usize)
                } else {
                    m.param_id.to_str().ok().and_then(|name| self.vehicle.params.borrow().index_of(name))
                };
                match index.and_then(|i| self.param_value(i)) {
                    Some(v) => self.send_to(from, &v),
                    None => debug!(%from, "PARAM_REQUEST_READ for an unknown parameter"),
                }
            }
            MavMessage::PARAM_SET(m) => {
                if !self.for_us(m.target_system, m.target_component) {
                    return;
                }
                let name = m.param_id.to_str().unwrap_or("");
                let index = self.vehicle.params.borrow().index_of(name);
                match index {
                    Some(index) => {
                        let command = VehicleCommand::SetParam { index, value: f64::from(m.param_value) };
                        let responder = Responder::ParamValue { index, to: from, sysid, compid };
                        self.dispatch(Action::Vehicle(command), responder, from);
                    }
                    None => {
                        let text = format!("PARAM_SET: no parameter {name}");
                        self.statustext(MavSeverity::MAV_SEVERITY_WARNING, &text);
                    }
                }
            }
            MavMessage::REQUEST_DATA_STREAM(m) if self.for_us(m.target_system, m.target_component) => {
                self.request_data_stream(m.req_stream_id as u8, m.req_message_rate, m.start_stop);
            }
            MavMessage::FILE_TRANSFER_PROTOCOL(m) if (m.target_system == self.config.system_id || m.target_system == 0) => {
                self.ftp_reply(&m, from, sysid, compid);
            }
            MavMessage::MISSION_COUNT(m) if self.for_us(m.target_system, m.target_component) => {
                let now = Instant::now();
                self.with_missions(|s, _, out| s.on_count((from, sysid, compid), &m, now, out));
            }
            MavMessage::MISSION_REQUEST_LIST(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_request_list((from, sysid, compid), m.mission_type, view, out));
            }
            MavMessage::MISSION_REQUEST_INT(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_request((from, sysid, compid), m.seq, m.mission_type, true, view, out));
            }
            MavMessage::MISSION_REQUEST(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_request((from, sysid, compid), m.seq, m.mission_type, false, view, out));
            }
            MavMessage::MISSION_CLEAR_ALL(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, _, out| s.on_clear_all((from, sysid, compid), m.mission_type, out));
            }
            MavMessage::MISSION_SET_CURRENT(m) if self.for_us(m.target_system, m.target_component) => {
                self.with_missions(|s, view, out| s.on_set_current((from, sysid, compid), m.seq, view, out));
            }
            MavMessage::MISSION_ACK(m) if self.for_us(m.target_system, m.target_component) => {
                self.missions.on_ack((from, sysid, compid), &m);
            }
            MavMessage::TIMESYNC(m) if m.tc1 == 0 => {
                let now_ns = (self.vehicle.telemetry.borrow().time_s.max(0.0) * 1e9) as i64;
                let reply = MavMessage::TIMESYNC(TIMESYNC_DATA {
                    tc1: now_ns.max(1),
                    ts1: m.ts1,
                    target_system: sysid,
                    target_component: compid,
                });
                self.send_to(from, &reply);
            }
            MavMessage::HEARTBEAT(m) if m.mavtype == MavType::MAV_TYPE_GCS => {
                self.gcs_last_heard = Some(Instant::now());
                if self.gcs_lost {
                    self.gcs_lost = false;
                    self.tell_ground_link(false);
                }
            }
            MavMessage::PING(m) if m.target_system == 0 && m.target_component == 0 => {
                let reply = MavMessage::PING(PING_DATA {
                    time_usec: m.time_usec,
                    seq: m.seq,
                    target_system: sysid,
                    target_component: compid,
                });
                self.send_to(from, &reply);
            }
            _ => {}
        }
    }

    fn on_command(&mut self, cmd: RawCommand, from: SocketAddr, sysid: u8, compid: u8) {
        if !self.for_us(cmd.target_system, cmd.target_component) {
            return;
        }
        self.stats.commands += 1;
        let key = (from, sysid, compid);
        let cmd_key = cmd.key();
        if let Some(r) = self.recent.get_mut(&key) {
            let fresh_long = cmd.frame.is_none() && cmd.confirmation == 0;
            if !fresh_long && r.cmd_key == cmd_key && r.at.elapsed() < RETRANSMIT_WINDOW {
                debug!(command = cmd.command, "retransmission");
                match r.result {
                    Some(result) => self.send_ack(from, sysid, compid, cmd.command, result),
                    None => r.owed += 1,
                }
                return;
            }
        }
        let action = {
            let t = *self.vehicle.telemetry.borrow();
            let params = self.vehicle.params.borrow();
            translate::translate(&cmd, &t, &params, self.config.identity)
        };
        self.dispatch(action, Responder::Ack { to: from, sysid, compid, command: cmd.command, key, cmd_key }, from);
    }

    /// Carries out `action`; `responder` hears the outcome exactly once.
    fn dispatch(&mut self, action: Action, responder: Responder, from: SocketAddr) {
        if let Responder::Ack { key, cmd_key, .. } = responder {
            self.recent.insert(key, Recent { cmd_key, at: Instant::now(), result: None, owed: 0 });
        }
        match action {
            Action::Reply(result, reason) => self.finish(responder, result, reason.as_deref()),
            Action::Vehicle(command) => match self.vehicle.commands.submit(command) {
                Ok(rx) => self.await_vehicle(rx, responder),
                Err(SubmitError::Busy) => {
                    self.finish(responder, MavResult::MAV_RESULT_TEMPORARILY_REJECTED, Some("vehicle busy, retry"))
                }
                Err(SubmitError::Gone) => self.finish(responder, MavResult::MAV_RESULT_FAILED, Some("vehicle stopped")),
            },
            Action::SetMessageInterval { message_id, interval_us } => {
                let (result, reason) = self.set_message_interval(message_id, interval_us);
                self.finish(responder, result, reason.as_deref());
            }
            Action::GetMessageInterval { message_id } => {
                let interval_us = match telemetry::stream_slot(message_id) {
                    Some(slot) => match self.streams[slot].interval {
                        Some(d) => d.as_micros().min(i32::MAX as u128) as i32,
                        None => -1,
                    },
                    None => 0,
                };
                self.finish(responder, MavResult::MAV_RESULT_ACCEPTED, None);
                let msg = MavMessage::MESSAGE_INTERVAL(MESSAGE_INTERVAL_DATA {
                    interval_us,
                    message_id: message_id.min(u32::from(u16::MAX)) as u16,
                });
                self.send_to(from, &msg);
            }
            Action::SetMissionCurrent { seq } => {
                let checked = {
                    let telemetry = *self.vehicle.telemetry.borrow();
                    let params = self.vehicle.params.borrow();
                    let mission = self.vehicle.mission.borrow();
                    let view = VehicleView { telemetry: &telemetry, params: &params, mission: &mission };
                    self.missions.set_current_command(seq, &view)
                };
                let action = match checked {
                    Ok(command) => Action::Vehicle(command),
                    Err(reason) => Action::Reply(MavResult::MAV_RESULT_DENIED, Some(reason)),
                };
                self.dispatch(action, responder, from);
            }
            Action::RequestMessage { message_id } => {
                if telemetry::stream_slot(message_id).is_some() {
                    self.finish(responder, MavResult::MAV_RESULT_ACCEPTED, None);
                    let t = *self.vehicle.telemetry.borrow();
                    let ctx = self.context();
                    let sysid = self.config.system_id;
                    let mut outbox = std::mem::take(&mut self.outbox);
                    telemetry::for_each(message_id, &t, &ctx, sysid, |m| outbox.push(m.clone()));
                    for m in outbox.drain(..) {
                        self.send_to(from, &m);
                    }
                    self.outbox = outbox;
                } else {
                    self.finish(responder, MavResult::MAV_RESULT_UNSUPPORTED, None);
                }
            }
        }
    }

    fn await_vehicle(&mut self, rx: oneshot::Receiver<CommandOutcome>, responder: Responder) {
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1);
        self.pending.insert(id, responder);
        let done = self.done_tx.clone();
        tokio::spawn(async move {
            let outcome = match tokio::time::timeout(VEHICLE_TIMEOUT, rx).await {
                Ok(Ok(outcome)) => outcome,
                Ok(Err(_)) => CommandOutcome::failed("vehicle stopped"),
                Err(_) => CommandOutcome::failed("vehicle did not answer"),
            };
            // The server may be shutting down; then nobody needs the answer.
            let _ = done.send(Completion { id, outcome }).await;
        });
    }

    fn on_completion(&mut self, done: Completion) {
        let Some(responder) = self.pending.remove(&done.id) else {
            return;
        };
        self.complete(responder, done.outcome);
    }

    /// A final outcome of a command answered in progress.
    fn on_follow_up(&mut self, ticket: Ticket, outcome: CommandOutcome) {
        match self.in_progress.remove(&ticket) {
            Some((responder, _)) => self.complete(responder, outcome),
            None => {
                self.early.insert(ticket, outcome);
            }
        }
    }

    /// Answers `responder` with the vehicle's `outcome`. In progress: an ACK saying so
    /// (nothing for a PARAM_SET, whose PARAM_VALUE waits for the final value), and the
    /// responder waits for the ticket's final outcome.
    fn complete(&mut self, responder: Responder, outcome: CommandOutcome) {
        if let CommandOutcome::InProgress { ticket } = outcome {
            if let Some(outcome) = self.early.remove(&ticket) {
                return self.complete(responder, outcome);
            }
            if let Responder::Ack { to, sysid, compid, command, key, cmd_key } = responder {
                let result = MavResult::MAV_RESULT_IN_PROGRESS;
                self.send_ack(to, sysid, compid, command, result);
                if let Some(r) = self.recent.get_mut(&key).filter(|r| r.cmd_key == cmd_key) {
                    r.result = Some(result);
                }
            }
            self.in_progress.insert(ticket, (responder, Instant::now()));
            return;
        }
        let (result, reason) = match &outcome {
            CommandOutcome::Accepted => (MavResult::MAV_RESULT_ACCEPTED, None),
            CommandOutcome::Denied { reason } => (MavResult::MAV_RESULT_DENIED, Some(reason.as_str())),
            CommandOutcome::Failed { reason } => (MavResult::MAV_RESULT_FAILED, Some(reason.as_str())),
            CommandOutcome::TemporarilyRejected { reason } => (MavResult::MAV_RESULT_TEMPORARILY_REJECTED, Some(reason.as_str())),
            CommandOutcome::Unsupported => (MavResult::MAV_RESULT_UNSUPPORTED, None),
            CommandOutcome::InProgress { .. } => (MavResult::MAV_RESULT_IN_PROGRESS, None),
        };
        self.finish(responder, result, reason);
    }

    /// Tells the operator (STATUSTEXT, before the ACK so a client that waits for the
    /// ACK finds the reason already queued) and the responder.
    fn finish(&mut self, responder: Responder, result: MavResult, reason: Option<&str>) {
        if let Some(reason) = reason {
            let severity = match result {
                MavResult::MAV_RESULT_ACCEPTED => MavSeverity::MAV_SEVERITY_INFO,
                _ => MavSeverity::MAV_SEVERITY_WARNING,
            };
            self.statustext(severity, reason);
        }
        match responder {
            Responder::Ack { to, sysid, compid, command, key, cmd_key } => {
                self.send_ack(to, sysid, compid, command, result);
                let owed = match self.recent.get_mut(&key) {
                    Some(r) if r.cmd_key == cmd_key => {
                        r.result = Some(result);
                        std::mem::take(&mut r.owed)
                    }
                    _ => 0,
                };
                for _ in 0..owed {
                    self.send_ack(to, sysid, compid, command, result);
                }
            }
            Responder::ParamValue { index, to, sysid, compid } => {
                // Always answer with the value now held (the new one, or the old one
                // after a refusal): the vehicle republished parameters before replying.
                if let Some(v) = self.param_value(index) {
                    self.broadcast(&v);
                }
                if result != MavResult::MAV_RESULT_ACCEPTED {
                    // The parameter protocol's own refusal, for the clients that read it.
                    let name = self.vehicle.params.borrow().descriptor(index).map_or("", |d| d.name);
                    let msg = MavMessage::PARAM_ERROR(PARAM_ERROR_DATA {
                        param_index: i16::try_from(index).unwrap_or(-1),
                        target_system: sysid,
                        target_component: compid,
                        param_id: name.into(),
                        error: MavParamError::MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE,
                    });
                    self.send_to(to, &msg);
                }
            }
            Responder::Silent => {}
            Responder::Mission { key, op } => {
                // Rare (one per upload, clear or set-current): a fresh buffer is fine.
                let mut effects = Vec::new();
                self.missions.on_outcome(key, op, result, Instant::now(), &mut effects);
                self.run_effects(&mut effects);
            }
        }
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
                Effect::Text { severity, text } => self.statustext(severity, &text),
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

    // ---- parameters ----------------------------------------------------------------

    fn param_value(&self, index: usize) -> Option<MavMessage> {
        let params = self.vehicle.params.borrow();
        let d = params.descriptor(index)?;
        let value = params.value(index)?;
        Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value as f32,
            param_count: params.len().min(usize::from(u16::MAX)) as u16,
            param_index: index.min(usize::from(u16::MAX)) as u16,
            param_id: d.name.into(),
            param_type: match d.kind {
                ParamKind::Float => MavParamType::MAV_PARAM_TYPE_REAL32,
                ParamKind::Int => MavParamType::MAV_PARAM_TYPE_INT32,
            },
        }))
    }

    // ---- streams -------------------------------------------------------------------

    fn set_message_interval(&mut self, message_id: u32, interval_us: f32) -> (MavResult, Option<String>) {
        let Some(slot) = telemetry::stream_slot(message_id) else {
            return (MavResult::MAV_RESULT_DENIED, Some(format!("message {message_id} is not streamed")));
        };
        let s = &mut self.streams[slot];
        s.interval = if interval_us == -1.0 {
            None
        } else if interval_us == 0.0 {
            default_interval(&s.spec)
        } else if interval_us > 0.0 {
            Some(telemetry::interval_from_secs(f64::from(interval_us) / 1e6))
        } else {
            return (MavResult::MAV_RESULT_DENIED, Some("interval must be -1, 0 or > 0".into()));
        };
        if s.spec.id == HEARTBEAT_ID {
            // Never slower than 1 Hz, never off.
            s.interval = Some(s.interval.unwrap_or(telemetry::HEARTBEAT_MAX_INTERVAL).min(telemetry::HEARTBEAT_MAX_INTERVAL));
        }
        s.next_due = Instant::now();
        (MavResult::MAV_RESULT_ACCEPTED, None)
    }

    fn request_data_stream(&mut self, group: u8, rate_hz: u16, start_stop: u8) {
        const ALL: u8 = 0;
        let now = Instant::now();
        for s in &mut self.streams {
            if s.spec.id == HEARTBEAT_ID || s.spec.default_hz == 0.0 {
                continue;
            }
            if group != ALL && s.spec.group as u8 != group {
                continue;
            }
            s.interval = if start_stop == 0 || rate_hz == 0 {
                None
            } else {
                Some(telemetry::interval_from_secs(1.0 / f64::from(rate_hz)))
            };
            s.next_due = now;
        }
    }

    fn service_streams(&mut self) {
        let t = *self.vehicle.telemetry.borrow();
        let now = Instant::now();
        let mut effects = std::mem::take(&mut self.effects);
        self.missions.poll(now, &mut effects);
        self.run_effects(&mut effects);
        self.effects = effects;
        if (t.mission_seq, t.mission_count) != self.last_mission {
            // The specification asks for MISSION_CURRENT whenever the current item changes.
            self.last_mission = (t.mission_seq, t.mission_count);
            if let Some(s) = self.streams.iter_mut().find(|s| s.spec.id == telemetry::MISSION_CURRENT_ID) {
                s.next_due = now;
            }
        }
        if t.mode != self.last_mode {
            self.last_mode = t.mode;
            let text = format!("Mode {}", t.mode.name());
            self.statustext(MavSeverity::MAV_SEVERITY_NOTICE, &text);
            // Send the new mode at once rather than at the next heartbeat.
            if let Some(s) = self.streams.iter_mut().find(|s| s.spec.id == HEARTBEAT_ID) {
                s.next_due = now;
            }
        }
        let ctx = self.context();
        let sysid = self.config.system_id;
        for slot in 0..self.streams.len() {
            let s = self.streams[slot];
            let Some(interval) = s.interval else {
                continue;
            };
            if now < s.next_due {
                continue;
            }
            // Catch up by whole intervals but never burst after a stall.
            let mut next = s.next_due + interval;
            if next <= now {
                next = now + interval;
            }
            self.streams[slot].next_due = next;
            // `broadcast` needs `&mut self`, which the builder's closure cannot hold:
            // collect into the reused outbox, then send.
            let mut outbox = std::mem::take(&mut self.outbox);
            telemetry::for_each(s.spec.id, &t, &ctx, sysid, |m| outbox.push(m.clone()));
            for m in outbox.drain(..) {
                self.broadcast(&m);
            }
            self.outbox = outbox;
        }
    }

    /// The ground link's state is measured here, in wall time (a GCS heartbeats at
    /// 1 Hz of wall time whatever the speed-up); what to do about it is the vehicle's.
    fn tell_ground_link(&mut self, lost: bool) {
        if let Err(e) = self.vehicle.commands.submit(VehicleCommand::GroundLink { lost }) {
            warn!("ground-link state not delivered: {e:?}");
        }
    }

    fn check_ground_link(&mut self, now: Instant) {
        let timeout_s = self.vehicle.params.borrow().get(autopilot::vehicle::names::FS_GCS_TIMEOUT).unwrap_or(5.0);
        if let Some(heard) = self.gcs_last_heard {
            if !self.gcs_lost && (now - heard).as_secs_f64() > timeout_s {
                self.gcs_lost = true;
                self.tell_ground_link(true);
            }
        }
    }

    fn housekeeping(&mut self) {
        let now = Instant::now();
        self.check_ground_link(now);
        self.peers.retain(|p| {
            let alive = p.permanent || p.last_heard.is_some_and(|t| now - t < PEER_TIMEOUT);
            if !alive {
                info!(addr = %p.addr, "peer timed out");
            }
            alive
        });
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

    /// The clean end of the tlog: flushed, synced, closed.
    fn close_tlog(&mut self) {
        if let Some(tlog) = self.tlog.take() {
            if let Err(e) = tlog.close() {
                self.stats.tlog_errors += 1;
                warn!("tlog close failed: {e}");
            }
        }
    }

    fn flush_tlog(&mut self) {
        if let Some(tlog) = &mut self.tlog {
            if let Err(e) = tlog.flush() {
                self.stats.tlog_errors += 1;
                warn!("tlog flush failed: {e}");
            }
        }
    }

    // ---- MAVLink FTP ---------------------------------------------------------------

    /// Answers every FTP request so clients fall back to the parameter protocol at once:
    /// session resets/terminations are ACKed, everything else is NAKed FileNotFound.
    fn ftp_reply(&mut self, req: &FILE_TRANSFER_PROTOCOL_DATA, to: SocketAddr, sysid: u8, compid: u8) {
        const OP_TERMINATE_SESSION: u8 = 1;
        const OP_RESET_SESSIONS: u8 = 2;
        const OP_ACK: u8 = 128;
        const OP_NAK: u8 = 129;
        const ERR_FILE_NOT_FOUND: u8 = 10;
        let p = &req.payload;
        let seq = u16::from_le_bytes([p[0], p[1]]).wrapping_add(1);
        let req_opcode = p[3];
        let mut payload = [0u8; 251];
        payload[0..2].copy_from_slice(&seq.to_le_bytes());
        payload[2] = p[2]; // session
        payload[5] = req_opcode;
        if matches!(req_opcode, OP_TERMINATE_SESSION | OP_RESET_SESSIONS) {
            payload[3] = OP_ACK;
            payload[4] = 0;
        } else {
            payload[3] = OP_NAK;
            payload[4] = 1; // size of the data: one error code
            payload[12] = ERR_FILE_NOT_FOUND;
        }
        let msg = MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: sysid,
            target_component: compid,
            payload,
        });
        self.send_to(to, &msg);
    }
}

fn record_into(tlog: &mut Option<Tlog>, stats: &mut BridgeStats, bytes: &[u8]) {
    if let Some(tlog) = tlog {
        if let Err(e) = tlog.record(bytes) {
            stats.tlog_errors += 1;
            if stats.tlog_errors.is_power_of_two() {
                warn!("tlog write failed: {e}");
            }
        }
    }
}
