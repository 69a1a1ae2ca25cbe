//! How a bridge is set up (ports, fleets, identity, signing, the start-up wait) and what
//! it counts.

use super::*;

/// Default listening address: loopback only; other interfaces need an explicit
/// `--listen`. Ground stations reply to this port (it is also the source port of all
/// telemetry).
pub const DEFAULT_LISTEN_PORT: u16 = 14555;
/// Default ground-station port (QGroundControl, MAVProxy), as PX4 and ArduPilot SITL.
pub const DEFAULT_GCS_PORT: u16 = 14550;
/// Default API port (MAVSDK), as PX4 SITL.
pub const DEFAULT_API_PORT: u16 = 14540;
/// Default TCP port, as ArduPilot SITL's first serial port (MAVProxy's and
/// dronekit's `tcp:127.0.0.1:5760`).
pub const DEFAULT_TCP_PORT: u16 = 5760;
/// How far `--instance` shifts the ports an instance binds (listen, TCP), per instance.
pub const INSTANCE_PORT_STRIDE: u16 = 10;
/// The last instance: its system id 1 + instance is 254, the last below 255, which
/// ground stations use.
pub const LAST_INSTANCE: u16 = 253;
/// Instances below this one send to an API port of their own, `DEFAULT_API_PORT` +
/// instance (PX4's convention), which stays below the ground stations' port.
pub const API_PORT_INSTANCES: u16 = DEFAULT_GCS_PORT - DEFAULT_API_PORT;

/// Why an instance cannot be served.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum FleetError {
    #[error("--instance {instance} would be system id {sysid}; ids above 254 are not free (255 is the ground station's): the last instance is {LAST_INSTANCE}", sysid = u32::from(*instance) + 1)]
    InstanceTooHigh { instance: u16 },
}

/// Peers learnt from traffic that stay silent this long are dropped (ground stations
/// send a heartbeat every second).
pub(super) const PEER_TIMEOUT: Duration = Duration::from_secs(30);
/// Most peers tracked at once. A new talker when the table is full takes the place
/// of the least recently heard peer that is neither an `--out` target nor a recent
/// commander (see [`COMMANDER_GRACE`]).
pub(super) const MAX_PEERS: usize = 32;
/// A peer that sent a command this recently is not evicted for a newcomer: a ground
/// station in use keeps its telemetry.
pub(super) const COMMANDER_GRACE: Duration = Duration::from_secs(10);
/// Reply bytes (everything sent to one peer only, except COMMAND_ACKs and the reasons
/// of refusals, which answer the peer's own commands one for one) per peer per second,
/// and the burst allowed: a parameter list is about 1.8 kB, a 100-item mission
/// download about 5 kB, so clients never meet it, while one datagram can no longer
/// make the server send thousands of packets.
pub(super) const REPLY_BYTES_PER_S: f64 = 16_384.0;
/// Reply bytes a peer may save up: the requests of an upload and a download of the
/// largest mission accepted (its home and [`MAX_ITEMS`] items), back to back, so that
/// both complete at the clients' usual retry without a dropped item.
pub(super) const REPLY_BURST_BYTES: f64 = ((MAX_ITEMS + 2) * (MISSION_ITEM_FRAME_MAX + MISSION_REQUEST_FRAME_MAX)) as f64;
/// The longest MISSION_ITEM_INT and MISSION_REQUEST_INT frames: MAVLink 2 header and
/// CRC, payload, signature.
pub(super) const MISSION_ITEM_FRAME_MAX: usize = 12 + 38 + 13;
pub(super) const MISSION_REQUEST_FRAME_MAX: usize = 12 + 5 + 13;
/// Log lines the replies to one peer may cause per second (the reasons of its refused
/// commands), and the burst; beyond them the lines are counted, not logged.
pub(super) const LOG_LINES_PER_S: f64 = 2.0;
pub(super) const LOG_LINES_BURST: f64 = 10.0;
/// PARAM_VALUEs of one peer's parameter list sent per scheduler tick (10 ms): the list
/// is queued and paced, as ArduPilot's `queued_param_send` does, not sent at once.
pub(super) const PARAMS_PER_TICK: usize = 4;
/// A command equal to the sender's previous one within this window is a retransmission:
/// it is answered again with the first outcome, not executed again. A COMMAND_LONG with
/// confirmation 0 is by definition a first transmission and always executes; COMMAND_INT
/// and SET_MODE have no such counter, so equality within the window decides.
pub(super) const RETRANSMIT_WINDOW: Duration = Duration::from_secs(3);
/// How long a command may wait for the vehicle before it is answered FAILED.
pub(super) const VEHICLE_TIMEOUT: Duration = Duration::from_secs(3);
/// How long a command the vehicle answered in progress may wait for its final
/// outcome (a controller build: seconds in a debug build) before it is answered FAILED.
pub(super) const IN_PROGRESS_TIMEOUT: Duration = Duration::from_secs(60);
/// Stream scheduler resolution in simulated time (in wall time at speed-ups above 1,
/// down to [`clock::MIN_TICK`]).
pub(super) const TICK: Duration = Duration::from_millis(10);
/// SET_MODE (message 11) is acknowledged with this command number, as ArduPilot does.
pub(super) const SET_MODE_MSG_ID: u16 = 11;

/// Everything the endpoint needs to start.
#[derive(Debug, Clone)]
pub struct BridgeConfig {
    /// Address the socket binds (telemetry also leaves from it).
    pub listen: SocketAddr,
    /// Permanent telemetry targets (`--out`), served whether or not they talk.
    pub outs: Vec<SocketAddr>,
    /// Address the TCP listener binds (`--tcp`); None: no TCP.
    pub tcp: Option<SocketAddr>,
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
    /// The directory of DataFlash logs the log protocol serves (None: no logs, an
    /// empty list).
    pub log_dir: Option<PathBuf>,
    /// ArduPlane's start-up on the runway ([`crate::startup`]): its milestones
    /// stretched to this wait (s of simulation time, while disarmed on the ground),
    /// after which the arming checks pass. 0: ready at once, no boot texts.
    pub prearm_wait_s: f64,
}

impl BridgeConfig {
    /// Defaults of instance `instance` (0 to [`LAST_INSTANCE`]), as PX4 runs a fleet:
    /// system id 1 + instance; every instance sends to the ground stations' port 14550,
    /// so one ground station sees the whole fleet by system id, and instances below
    /// [`API_PORT_INSTANCES`] to an API port of their own, 14540 + instance, so each
    /// MAVSDK sees its vehicle alone; the ports it binds (listen, TCP) shift by 10 per
    /// instance. No two instances bind the same port.
    pub fn for_instance(instance: u16) -> Result<Self, FleetError> {
        if instance > LAST_INSTANCE {
            return Err(FleetError::InstanceTooHigh { instance });
        }
        let lo = |port: u16| SocketAddr::from(([127, 0, 0, 1], port));
        let shifted = |port: u16| lo(port + instance * INSTANCE_PORT_STRIDE);
        let mut outs = vec![lo(DEFAULT_GCS_PORT)];
        if instance < API_PORT_INSTANCES {
            outs.push(lo(DEFAULT_API_PORT + instance));
        }
        Ok(BridgeConfig {
            listen: shifted(DEFAULT_LISTEN_PORT),
            outs,
            tcp: Some(shifted(DEFAULT_TCP_PORT)),
            identity: Identity::ArdupilotPlane,
            system_id: (instance + 1) as u8,
            component_id: 1,
            tlog: None,
            signing: None,
            log_dir: None,
            prearm_wait_s: 0.0,
        })
    }
}

impl Default for BridgeConfig {
    fn default() -> Self {
        match Self::for_instance(0) {
            Ok(config) => config,
            Err(e) => unreachable!("instance 0 is always served: {e}"),
        }
    }
}

/// Why the endpoint could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The socket could not be bound.
    #[error("cannot bind UDP {addr}: {source}")]
    Bind { addr: SocketAddr, source: io::Error },
    /// The TCP listener could not be bound.
    #[error("cannot listen on TCP {addr}: {source}")]
    BindTcp { addr: SocketAddr, source: io::Error },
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
    /// Replies not sent because their peer had used its reply budget.
    pub replies_dropped: u64,
    /// Peers dropped from a full table for a new talker.
    pub peers_evicted: u64,
    /// New talkers not taken into a table full of `--out` targets and recent commanders.
    pub peers_refused: u64,
    /// With a signing key: frames ignored because they were not signed.
    pub rx_unsigned: u64,
    /// With a signing key: frames ignored because their signature was wrong.
    pub rx_bad_signature: u64,
    /// With a signing key: correctly signed frames ignored as replays.
    pub rx_replayed: u64,
    /// Log lines about one peer's requests not logged, over its log budget.
    pub log_lines_suppressed: u64,
}

impl BridgeStats {
    /// Frames ignored by the signing checks.
    pub fn signing_rejects(&self) -> u64 {
        self.rx_unsigned + self.rx_bad_signature + self.rx_replayed
    }
}
