//! Names of the parameters other code refers to, so a typo is a compile error: the
//! autopilot's and the simulation's (SIM_), the vocabulary of the vehicle's boundary.

/// The simulation's own (SIM_) names are `sim`'s, which owns those parameters.
pub use sim::sitl::names::*;

/// Morphing-ratio command (writing it commands xi).
pub const MORPH_XI: &str = "MORPH_XI";
/// Morph actuator rate limit, 1/s.
pub const MORPH_RATE: &str = "MORPH_RATE";
/// Servo channel whose DO_SET_SERVO PWM commands xi.
pub const MORPH_SERVO_CH: &str = "MORPH_SERVO_CH";
/// Who chooses xi: 0 the operator (commanded), 1 the autopilot's schedule (automatic).
pub const MORPH_MODE: &str = "MORPH_MODE";
/// Controller choice (0 MPC, 1 RMPC, 2 tube, 3 LQR).
pub const CTRL_TYPE: &str = "CTRL_TYPE";
/// Where the controllers' state limits come from: 0 the aircraft, 1 the paper's box.
pub const CTRL_LIMITS: &str = "CTRL_LIMITS";
/// Alpha limit below the stall angle, deg.
pub const CTRL_STALL_MRG: &str = "CTRL_STALL_MRG";
/// Offset-free MPC and tube MPC (1: disturbance estimate and target; 0: the paper's).
pub const CTRL_OFFSET_FREE: &str = "CTRL_OFFSETFREE";
/// Lowest airspeed setpoint.
pub const AIRSPEED_MIN: &str = "AIRSPEED_MIN";
/// Highest airspeed setpoint.
pub const AIRSPEED_MAX: &str = "AIRSPEED_MAX";
/// Airspeed the vehicle flies in RTL and at start.
pub const AIRSPEED_CRUISE: &str = "AIRSPEED_CRUISE";
/// GCS failsafe on (1) or off (0).
pub const FS_GCS_ENABL: &str = "FS_GCS_ENABL";
/// Long failsafe action: 0 continue, 1 RTL.
pub const FS_LONG_ACTN: &str = "FS_LONG_ACTN";
/// Ground-station silence before the failsafe, s of wall time.
pub const FS_LONG_TIMEOUT: &str = "FS_LONG_TIMEOUT";
/// System id of the ground station: only its RC input flies the aircraft and only
/// its heartbeats keep the ground-link failsafe quiet (ArduPlane 4.5's, default 255).
pub const SYSID_MYGCS: &str = "SYSID_MYGCS";
/// 1: only messages from `SYSID_MYGCS` are heard at all (ArduPilot's SYSID_ENFORCE).
pub const SYSID_ENFORCE: &str = "SYSID_ENFORCE";
/// Geofence on (1) or off (0) (ArduPlane's names, units and defaults from here on).
pub const FENCE_ENABLE: &str = "FENCE_ENABLE";
/// Fence types, bits ([`crate::fence::fence_type`]).
pub const FENCE_TYPE: &str = "FENCE_TYPE";
/// What a breach does ([`crate::fence::fence_action`]).
pub const FENCE_ACTION: &str = "FENCE_ACTION";
/// Maximum-altitude fence above home, m.
pub const FENCE_ALT_MAX: &str = "FENCE_ALT_MAX";
/// Minimum-altitude fence above home, m.
pub const FENCE_ALT_MIN: &str = "FENCE_ALT_MIN";
/// Radius of the circle fence around home, m.
pub const FENCE_RADIUS: &str = "FENCE_RADIUS";
/// Height above the floor at which it arms itself, m.
pub const FENCE_MARGIN: &str = "FENCE_MARGIN";
/// Farthest rally point RTL uses, km (0: any).
pub const RALLY_LIMIT_KM: &str = "RALLY_LIMIT_KM";
/// Home counts as a rally point (1).
pub const RALLY_INCL_HOME: &str = "RALLY_INCL_HOME";
/// Highest climb rate demanded, m/s.
pub const TECS_CLMB_MAX: &str = "TECS_CLMB_MAX";
/// Highest descent rate demanded, m/s.
pub const TECS_SINK_MAX: &str = "TECS_SINK_MAX";
/// Bank limit of the lateral guidance and of FBWA, deg.
pub const ROLL_LIMIT_DEG: &str = "ROLL_LIMIT_DEG";
/// FBWA's pitch limits, deg (ArduPlane's names).
pub const PTCH_LIM_MAX_DEG: &str = "PTCH_LIM_MAX_DEG";
pub const PTCH_LIM_MIN_DEG: &str = "PTCH_LIM_MIN_DEG";
/// Pitch of level flight, deg: added to the pitch target of FBWA and STABILIZE.
pub const PTCH_TRIM_DEG: &str = "PTCH_TRIM_DEG";
/// The roll attitude controller (ArduPlane's AP_RollController): time constant,
/// s, and rate limit, deg/s, of the bank-to-rate loop; the roll-rate PID.
pub const RLL2SRV_TCONST: &str = "RLL2SRV_TCONST";
pub const RLL2SRV_RMAX: &str = "RLL2SRV_RMAX";
pub const RLL_RATE_P: &str = "RLL_RATE_P";
pub const RLL_RATE_I: &str = "RLL_RATE_I";
pub const RLL_RATE_D: &str = "RLL_RATE_D";
pub const RLL_RATE_FF: &str = "RLL_RATE_FF";
pub const RLL_RATE_IMAX: &str = "RLL_RATE_IMAX";
pub const RLL_RATE_FLTT: &str = "RLL_RATE_FLTT";
pub const RLL_RATE_FLTD: &str = "RLL_RATE_FLTD";
/// The pitch attitude controller (ArduPlane's AP_PitchController) of FBWA and
/// STABILIZE: time constant, s, rate limits up and down, deg/s, the turn's pitch-rate
/// feed-forward; the pitch-rate PID.
pub const PTCH2SRV_TCONST: &str = "PTCH2SRV_TCONST";
pub const PTCH2SRV_RMAX_UP: &str = "PTCH2SRV_RMAX_UP";
pub const PTCH2SRV_RMAX_DN: &str = "PTCH2SRV_RMAX_DN";
pub const PTCH2SRV_RLL: &str = "PTCH2SRV_RLL";
pub const PTCH_RATE_P: &str = "PTCH_RATE_P";
pub const PTCH_RATE_I: &str = "PTCH_RATE_I";
pub const PTCH_RATE_D: &str = "PTCH_RATE_D";
pub const PTCH_RATE_FF: &str = "PTCH_RATE_FF";
pub const PTCH_RATE_IMAX: &str = "PTCH_RATE_IMAX";
pub const PTCH_RATE_FLTT: &str = "PTCH_RATE_FLTT";
pub const PTCH_RATE_FLTD: &str = "PTCH_RATE_FLTD";
/// The yaw damper and turn coordinator (ArduPlane's AP_YawController).
pub const YAW2SRV_SLIP: &str = "YAW2SRV_SLIP";
pub const YAW2SRV_INT: &str = "YAW2SRV_INT";
pub const YAW2SRV_DAMP: &str = "YAW2SRV_DAMP";
pub const YAW2SRV_RLL: &str = "YAW2SRV_RLL";
pub const YAW2SRV_IMAX: &str = "YAW2SRV_IMAX";
/// Rudder per aileron, the adverse-yaw mix.
pub const KFF_RDDRMIX: &str = "KFF_RDDRMIX";
/// Airspeed the inner loops' gains are written for, m/s (EAS).
pub const SCALING_SPEED: &str = "SCALING_SPEED";
/// Throttle limits of every mode but MANUAL, % (ArduPlane's).
pub const THR_MIN: &str = "THR_MIN";
pub const THR_MAX: &str = "THR_MAX";
/// The vehicle's MAVLink system id (ArduPlane 4.5's name; it applies at the next start).
pub const SYSID_THISMAV: &str = "SYSID_THISMAV";
/// How long an RC override stays in force after it was last sent, s of
/// simulated time (0: overrides off, -1: no timeout), as ArduPilot.
pub const RC_OVERRIDE_TIME: &str = "RC_OVERRIDE_TIME";
/// TAKEOFF mode's target altitude above home, m.
pub const TKOFF_ALT: &str = "TKOFF_ALT";
/// TAKEOFF mode's loiter point, this far ahead of the takeoff point, m.
pub const TKOFF_DIST: &str = "TKOFF_DIST";
/// Throttle of the takeoff roll and climb-out, %.
pub const TKOFF_THR_MAX: &str = "TKOFF_THR_MAX";
/// Airspeed at which the takeoff rotates, m/s (0: 1.1 times the 1 g stall speed at the current xi).
pub const TKOFF_ROTATE_SPD: &str = "TKOFF_ROTATE_SPD";
/// Pitch of the climb-out, deg.
pub const TKOFF_LVL_PITCH: &str = "TKOFF_LVL_PITCH";
/// Height above the touchdown point at which the flare starts, m.
pub const LAND_FLARE_ALT: &str = "LAND_FLARE_ALT";
/// Time to touchdown at the sink rate at which the flare starts, s.
pub const LAND_FLARE_SEC: &str = "LAND_FLARE_SEC";
/// Lowest pitch in the flare, deg.
pub const LAND_PITCH_DEG: &str = "LAND_PITCH_DEG";
/// Time from touchdown to the automatic disarm, s (0: no disarm).
pub const LAND_DISARMDELAY: &str = "LAND_DISARMDELAY";
/// Sink rate the flare ends on, m/s.
pub const TECS_LAND_SINK: &str = "TECS_LAND_SINK";
/// L1 period, s.
pub const NAVL1_PERIOD: &str = "NAVL1_PERIOD";
/// L1 damping ratio.
pub const NAVL1_DAMPING: &str = "NAVL1_DAMPING";
/// Bank limit of a loiter circle, deg (0: the stall margin's bank alone).
pub const NAVL1_LIM_BANK: &str = "NAVL1_LIM_BANK";
/// Default waypoint acceptance radius, m.
pub const WP_RADIUS: &str = "WP_RADIUS";
/// Default loiter radius, m.
pub const WP_LOITER_RAD: &str = "WP_LOITER_RAD";
/// RTL's altitude above home, m (-1: the altitude flown).
pub const RTL_ALTITUDE: &str = "RTL_ALTITUDE";
/// RTL's loiter radius around home, m (0: `WP_LOITER_RAD`).
pub const RTL_RADIUS: &str = "RTL_RADIUS";
/// Stall protections on (1) or off (0): underspeed descent, engine-out glide,
/// angle-of-attack limiter (ArduPlane's name).
pub const STALL_PREVENTION: &str = "STALL_PREVENTION";
/// Airspeed targets and the alpha limiter's margin, times the 1 g stall speed.
pub const STALL_MARGIN: &str = "STALL_MARGIN";
/// Consecutive samples without any QP solution before the controller emergency.
pub const CTRL_FB_MAX: &str = "CTRL_FB_MAX";
/// Capacity of the propulsion battery, mAh (ArduPilot's battery-monitor name).
pub const BATT_CAPACITY: &str = "BATT_CAPACITY";
/// Arming checks, bits (ArduPilot's: 1 all, 256 battery; 0 none).
pub const ARMING_CHECK: &str = "ARMING_CHECK";
/// What RTL does with the mission's landing sequence: 0 nothing, 1 lands after
/// reaching home, 2 lands at once.
pub const RTL_AUTOLAND: &str = "RTL_AUTOLAND";
/// Battery monitor: 0 none, 3 voltage only, 4 voltage and current (ArduPilot's).
pub const BATT_MONITOR: &str = "BATT_MONITOR";
/// Low-battery voltage, V (0: off).
pub const BATT_LOW_VOLT: &str = "BATT_LOW_VOLT";
/// Low-battery charge left, mAh (0: off).
pub const BATT_LOW_MAH: &str = "BATT_LOW_MAH";
/// Critical-battery voltage, V (0: off).
pub const BATT_CRT_VOLT: &str = "BATT_CRT_VOLT";
/// Critical-battery charge left, mAh (0: off).
pub const BATT_CRT_MAH: &str = "BATT_CRT_MAH";
/// The low-battery failsafe's action (ArduPlane's Failsafe_Action).
pub const BATT_FS_LOW_ACT: &str = "BATT_FS_LOW_ACT";
/// The critical-battery failsafe's action.
pub const BATT_FS_CRT_ACT: &str = "BATT_FS_CRT_ACT";
/// Seconds the voltage must stay below a threshold before its failsafe.
pub const BATT_LOW_TIMER: &str = "BATT_LOW_TIMER";
/// The voltage the failsafe reads: 0 raw, 1 sag-compensated (resting estimate).
pub const BATT_FS_VOLTSRC: &str = "BATT_FS_VOLTSRC";
/// Lowest voltage to arm at, V (0: no check).
pub const BATT_ARM_VOLT: &str = "BATT_ARM_VOLT";
/// Lowest charge left to arm with, mAh (0: no check).
pub const BATT_ARM_MAH: &str = "BATT_ARM_MAH";
/// Names morphsim used before it took ArduPlane 4.5's (or before its altitude
/// envelope became the aircraft's), with what replaced them.
/// There are no aliases: an old name is refused, naming the new one.
pub const RENAMED: [(&str, &str); 8] = [
    ("ARSPD_CRUISE", AIRSPEED_CRUISE),
    ("ARSPD_MIN", AIRSPEED_MIN),
    ("ARSPD_MAX", AIRSPEED_MAX),
    ("FS_GCS_ENABLE", "FS_GCS_ENABL (on or off) with FS_LONG_ACTN (the action)"),
    ("FS_GCS_TIMEOUT", FS_LONG_TIMEOUT),
    ("CLMB_RATE_MAX", "TECS_CLMB_MAX (climb) and TECS_SINK_MAX (descent)"),
    ("ALT_MIN", "FENCE_ALT_MIN (the operational floor; the altitude envelope is the aircraft's, from the field up)"),
    ("ALT_MAX", "FENCE_ALT_MAX (the operational ceiling; the aircraft's absolute ceiling bounds the targets)"),
];

/// What replaced the old name `name`, if it is one.
pub fn renamed(name: &str) -> Option<&'static str> {
    RENAMED.iter().find(|(old, _)| *old == name).map(|(_, now)| *now)
}
/// Controller sample time.
pub const CTRL_TS: &str = "CTRL_TS";
/// Prediction horizon, steps.
pub const CTRL_HORIZON: &str = "CTRL_HORIZON";
/// State weight on airspeed.
pub const CTRL_Q_V: &str = "CTRL_Q_V";
/// State weight on angle of attack.
pub const CTRL_Q_ALPHA: &str = "CTRL_Q_ALPHA";
/// State weight on pitch.
pub const CTRL_Q_THETA: &str = "CTRL_Q_THETA";
/// State weight on pitch rate.
pub const CTRL_Q_Q: &str = "CTRL_Q_Q";
/// State weight on altitude.
pub const CTRL_Q_H: &str = "CTRL_Q_H";
/// Input weight on elevator.
pub const CTRL_R_ELEV: &str = "CTRL_R_ELEV";
/// Input weight on throttle.
pub const CTRL_R_THR: &str = "CTRL_R_THR";
/// RMPC terminal-cost factor delta.
pub const RMPC_DELTA: &str = "RMPC_DELTA";
/// Reference airspeed rate limit.
pub const ARSPD_RATE_MAX: &str = "ARSPD_RATE_MAX";
