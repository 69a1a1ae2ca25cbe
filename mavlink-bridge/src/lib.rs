//! morphsim's MAVLink endpoint: makes the simulated morphing aircraft look like an
//! ArduPilot Plane to pymavlink, MAVProxy, MAVSDK and QGroundControl.
//!
//! The bridge only translates: it has no physics or control. It talks to the vehicle
//! thread over bounded channels ([`link`]) in the domain types of
//! [`interface`], and to ground stations over one UDP socket it owns.
//!
//! # Layout
//! - [`link`]: the channels (commands with one-shot replies, latest-value telemetry and
//!   parameters, notices) and the vehicle thread's end of them.
//! - [`server`]: [`Bridge`], the tokio UDP endpoint: peers, streams, commands, params,
//!   FTP refusal, TIMESYNC/PING, tlog.
//! - [`translate`]: COMMAND_LONG/COMMAND_INT/SET_MODE/SET_POSITION_TARGET_GLOBAL_INT to
//!   [`interface::VehicleCommand`] (pure).
//! - [`mission`]: the mission protocol (upload, download, clear, set current), a state
//!   machine per peer that the server drives; items are translated by
//!   [`missions::item`] (the same translation `.plan` and `QGC WPL` files use) and
//!   checked by [`missions::Mission::validate`].
//! - [`telemetry`]: messages built from a [`interface::VehicleTelemetry`], the
//!   stream table and default rates.
//! - [`identity`]: HEARTBEAT identity and ArduPlane `custom_mode` numbers.
//! - [`startup`]: ArduPlane's start-up on the runway (boot texts, fix, home, EKF,
//!   arming refusals) as a function of simulation time.
//! - [`wire`]: datagram to frames, frame encoding, hand-coded COMMAND_* and
//!   MISSION_ITEM(_INT) layouts.
//! - [`tlog`]: MAVProxy-format telemetry log.
//! - [`signing`]: MAVLink 2 message signing: key files, timestamps, signing sent
//!   frames and checking received ones (unsigned, bad signature, replay).
//!
//! # Ports
//! One socket, bound to `127.0.0.1:14555` by default (`--listen` to change it; other
//! interfaces only when asked). Telemetry leaves from it to the permanent `--out`
//! targets, by default `127.0.0.1:14550` (ground stations) and `127.0.0.1:14540` (APIs
//! such as MAVSDK), and to every peer that sent a valid MAVLink frame (dropped after 30
//! s of silence, at most 32). `--instance I` adds `10 I` to every default port and uses
//! system id `1 + I`. Replies (ACK, PARAM_VALUE of a read, FTP, TIMESYNC, PING) go to
//! the sender only; streams, STATUSTEXT and PARAM_VALUE after a write go to all peers.
//! Each peer has its own sequence numbers. Stream rates are per vehicle, not per link.
//!
//! # Identity
//! HEARTBEAT type FIXED_WING, autopilot ARDUPILOTMEGA (or GENERIC), system id 1,
//! component id 1, `base_mode` with CUSTOM_MODE_ENABLED, SAFETY_ARMED when armed and
//! GUIDED/AUTO flags by mode; `custom_mode` uses ArduPlane numbers (FBWB 6, CRUISE 7,
//! AUTO 10, RTL 11, LOITER 12, GUIDED 15). Receives MAVLink 1 and 2, sends 2. The
//! vehicle starts in the air, armed, in CRUISE (or, started on the ground, disarmed in MANUAL).
//!
//! # Messages sent
//! Streamed (default Hz): HEARTBEAT (1, at least 1 Hz on the wall clock whatever is
//! asked), SYS_STATUS (1), SYSTEM_TIME (1), GPS_RAW_INT (2), ATTITUDE (10),
//! GLOBAL_POSITION_INT (5), SERVO_OUTPUT_RAW (2), MISSION_CURRENT (1),
//! NAV_CONTROLLER_OUTPUT (2; `alt_error`/`aspd_error` show the tracked setpoints), VFR_HUD (5),
//! ALTITUDE (2), HOME_POSITION (0.5), EXTENDED_SYS_STATE (1), NAMED_VALUE_FLOAT `XI`,
//! `XI_CMD`, `MORPH_TGT`, `CTRL_US`, `CTRL_FAIL`, `CTRL_FAST` (2), ACTUATOR_OUTPUT_STATUS (2), BATTERY_STATUS (1),
//! WIND (1; ArduPilot's: from-direction in -180..180 deg). Rates change with
//! MAV_CMD_SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM (ArduPilot's groups); any of
//! them and AUTOPILOT_VERSION once with MAV_CMD_REQUEST_MESSAGE. STATUSTEXT on mode
//! changes, refusals and vehicle notices. MISSION_CURRENT also at once when the current
//! item or the mission changes (`seq` in link numbering, `total` without home,
//! UINT16_MAX without a mission); MISSION_ITEM_REACHED to all peers when an item
//! completes. Timestamps are simulation time.
//!
//! # Messages handled
//! COMMAND_LONG and COMMAND_INT (one COMMAND_ACK each, to the sender, target fields
//! set; addressed to our system or 0 and component 1 or 0; a command equal to the
//! sender's previous one within 3 s is a retransmission, answered with the first result
//! and not executed again, except a COMMAND_LONG with confirmation 0, which is a new
//! command by definition; unknown commands UNSUPPORTED): DO_SET_MODE, COMPONENT_ARM_DISARM,
//! NAV_TAKEOFF, NAV_LAND, NAV_RETURN_TO_LAUNCH, NAV_LOITER_UNLIM, MISSION_START,
//! DO_CHANGE_ALTITUDE, GUIDED_CHANGE_ALTITUDE, DO_REPOSITION (COMMAND_INT only: fly to the point in GUIDED),
//! DO_CHANGE_SPEED and GUIDED_CHANGE_SPEED (airspeed or ground speed), DO_SET_ACTUATOR
//! (actuator 1: [-1, 1] to xi [0, 1]), DO_SET_SERVO (channel `MORPH_SERVO_CH`, 1000-2000
//! µs to xi), SET/GET_MESSAGE_INTERVAL, REQUEST_MESSAGE, REQUEST_AUTOPILOT_CAPABILITIES,
//! GET_HOME_POSITION, DO_FENCE_ENABLE (p1 0 off, 1 on, 2 the floor off; else FAILED). SET_MODE (ACKed with command 11, as ArduPilot does),
//! SET_POSITION_TARGET_GLOBAL_INT (position and altitude in GUIDED), MISSION_ITEM with `current` 2 (fly to it in GUIDED), PARAM_REQUEST_LIST, PARAM_REQUEST_READ (by
//! name or index), PARAM_SET (always answered with PARAM_VALUE holding the current
//! value; a refusal adds a STATUSTEXT), REQUEST_DATA_STREAM, FILE_TRANSFER_PROTOCOL
//! (NAK FileNotFound, so clients fall back to the parameter list), TIMESYNC, PING,
//! LOG_REQUEST_LIST / LOG_REQUEST_DATA / LOG_REQUEST_END / LOG_ERASE (the DataFlash
//! logs in [`BridgeConfig::log_dir`], as ArduPilot serves them).
//! Garbage, bad-CRC, truncated, undecodable and oversized (more than 2048 bytes)
//! datagrams are counted (SYS_STATUS errors_comm) and dropped.
//!
//! # Signing
//! With a key ([`BridgeConfig::signing`], `--signing-key`), every frame sent is signed
//! (link id per peer, wall-clock timestamps) and only frames signed with the key and
//! newer than the last one of their stream are acted on. Everything else, reads and
//! heartbeats included, is ignored and counted by reason ([`BridgeStats`]; STATUSTEXT
//! at most once a second while the count grows; NAMED_VALUE_FLOAT `SIG_REJ`); its
//! sender does not become a peer. The `--out` targets still get (signed) telemetry.
//!
//! # Missions
//! The mission protocol (mavlink.io "Mission Protocol") for mission types MISSION, FENCE
//! and RALLY (the geofence's zones and rally points, numbered from 0; checked whole by
//! [`missions::fence`] and enforced by the autopilot). Under the ArduPilot identity item 0
//! is home, as ArduPilot and QGroundControl expect: a download starts with home, an
//! upload's item 0 is read and ignored, and every sequence number on the link is the
//! mission's plus one (the generic identity has no home item).
//! - Upload: MISSION_COUNT (0, or home alone, clears; more than 1000 items: NO_SPACE),
//!   then MISSION_REQUEST under ArduPilot (as ArduPilot asks), MISSION_REQUEST_INT
//!   otherwise (MISSION_REQUEST once the peer answers with MISSION_ITEM); MISSION_ITEM
//!   and MISSION_ITEM_INT both accepted, positions degE7 in the latter. A request not
//!   answered in 1.5 s is resent, 5 times at most, then the upload ends with
//!   OPERATION_CANCELLED. Older items (answers to resent requests) are dropped. One
//!   MISSION_ACK ends each upload, after a STATUSTEXT naming the item when refused:
//!   UNSUPPORTED (command), UNSUPPORTED_FRAME (not GLOBAL or GLOBAL_RELATIVE_ALT, or
//!   their `_INT` variants, for a positional item), INVALID_SEQUENCE (an item
//!   skipped), INVALID_PARAMn (a value outside the envelope: an altitude below the home
//!   field or above the aircraft's absolute ceiling, an airspeed outside `AIRSPEED_MIN`/
//!   `AIRSPEED_MAX`, or NaN where a number is needed; NaN where MAVLink
//!   gives it a meaning, such as a waypoint's yaw, is accepted), DENIED (the vehicle
//!   refused). A refused upload leaves the previous mission loaded and flyable. A
//!   resent last item within 3 s gets the same MISSION_ACK again.
//! - Items: NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_LOITER_TURNS,
//!   NAV_RETURN_TO_LAUNCH, DO_CHANGE_SPEED (-2: `AIRSPEED_CRUISE`), DO_CHANGE_ALTITUDE,
//!   DO_SET_ACTUATOR (p1 [-1, 1] to xi) and DO_SET_SERVO (channel `MORPH_SERVO_CH`,
//!   1000-2000 us to xi) for the morph, CONDITION_DELAY, DO_JUMP (-1 repeats: 65535);
//!   parameters as in [`missions::item`].
//! - Download: MISSION_REQUEST_LIST, then MISSION_REQUEST_INT (answered with
//!   MISSION_ITEM_INT) or MISSION_REQUEST (MISSION_ITEM): altitudes AMSL in frame
//!   GLOBAL, the morph as DO_SET_ACTUATOR; a sequence beyond the end: INVALID_SEQUENCE.
//! - MISSION_CLEAR_ALL (MISSION, FENCE, RALLY or ALL): MISSION_ACK with the vehicle's answer.
//!   MISSION_SET_CURRENT and MAV_CMD_DO_SET_MISSION_CURRENT (COMMAND_ACK; p1 -1 keeps
//!   the item): success shows in MISSION_CURRENT, a refusal in a STATUSTEXT.

pub mod identity;
pub mod link;
pub mod logs;
pub mod mission;
pub mod rc;
pub mod server;
pub mod signing;
pub mod startup;
pub mod telemetry;
pub mod tlog;
pub mod translate;
pub mod wire;

pub use identity::Identity;
pub use link::{vehicle_link, BridgeLink, VehicleEnd};
pub use server::{Bridge, BridgeConfig, BridgeError, BridgeStats, FleetError};
