//! The built-in parameter table: every parameter's descriptor and only default.

use missions::mission::RADIUS_MAX_M;

use crate::names;
use crate::params::{Counterpart, ParamDescriptor, ParamKind};

/// Alpha margin below the stall angle, deg. It must stay below the gap
/// the airspeed targets leave: `STALL_MARGIN` 1.02 x the stall speed trims about
/// 0.69 deg below the stall angle, and the paper's point (1.036 x) 1.3 deg below,
/// so every airspeed the setpoints accept has a trim inside the bound; the rest
/// is room for disturbances, which the controllers' constraint handling must use.
pub const DEFAULT_STALL_MARGIN_DEG: f64 = 0.5;

/// The autopilot's parameter list. A parameter with an ArduPlane counterpart has
/// ArduPlane 4.5's name, unit and meaning ([`Counterpart`]); morphsim's own (CTRL_,
/// RMPC_, MORPH_, ...) have names ArduPlane does not use. The simulation's own SIM_
/// parameters are the vehicle's, not the autopilot's: the vehicle appends them.
#[rustfmt::skip]
pub fn default_params() -> Vec<ParamDescriptor> {
    use Counterpart::{ArduPlane, ArduPlaneDiffers, MorphsimOnly};
    use ParamKind::{Float, Int, Int16, Int8};
    let p = |name, kind, default, min, max, unit, description, counterpart| ParamDescriptor {
        name,
        kind,
        default,
        min,
        max,
        unit,
        description,
        counterpart,
    };
    vec![
        // Controller choice and tuning.
        p(names::CTRL_TYPE, Int, 0.0, 0.0, 3.0, "", "Controller: 0 MPC, 1 RMPC, 2 tube, 3 LQR", MorphsimOnly),
        p(names::CTRL_TS, Float, 0.1, 0.02, 2.0, "s", "Controller sample time", MorphsimOnly),
        p(names::CTRL_HORIZON, Int, 10.0, 1.0, 50.0, "", "Prediction horizon, steps", MorphsimOnly),
        p(names::CTRL_Q_V, Float, 10.0, 0.0, 1e6, "", "State weight on airspeed", MorphsimOnly),
        p(names::CTRL_Q_ALPHA, Float, 10.0, 0.0, 1e6, "", "State weight on angle of attack", MorphsimOnly),
        p(names::CTRL_Q_THETA, Float, 10.0, 0.0, 1e6, "", "State weight on pitch", MorphsimOnly),
        p(names::CTRL_Q_Q, Float, 10.0, 0.0, 1e6, "", "State weight on pitch rate", MorphsimOnly),
        p(names::CTRL_Q_H, Float, 10.0, 0.0, 1e6, "", "State weight on altitude", MorphsimOnly),
        p(names::CTRL_R_ELEV, Float, 1.0, 0.0, 1e6, "", "Input weight on elevator", MorphsimOnly),
        p(names::CTRL_R_THR, Float, 0.01, 0.0, 1e6, "", "Input weight on throttle", MorphsimOnly),
        p(names::RMPC_DELTA, Float, 3.0, 0.0, 1e3, "", "RMPC terminal-cost factor delta", MorphsimOnly),
        p(names::CTRL_LIMITS, Int, 0.0, 0.0, 1.0, "", "State limits: 0 from the aircraft (stall angle, envelope), 1 the paper's box", MorphsimOnly),
        p(names::CTRL_STALL_MRG, Float, DEFAULT_STALL_MARGIN_DEG, 0.0, 10.0, "deg", "Alpha limit below the stall angle (CTRL_LIMITS = 0)", MorphsimOnly),
        p(names::CTRL_OFFSET_FREE, Int8, 0.0, 0.0, 1.0, "", "MPC and tube MPC offset-free: 1 estimates the disturbance and regulates to the steady state that cancels it, 0 the paper's controllers", MorphsimOnly),
        p(names::CTRL_FB_MAX, Int, 20.0, 0.0, 10000.0, "", "Samples in a row without a QP solution before the switch to LQR (0: never)", MorphsimOnly),
        // Setpoint limits and rates.
        p(names::AIRSPEED_MIN, Int16, 25.0, 10.0, 80.0, "m/s", "Lowest airspeed demanded in the automatic modes", ArduPlane),
        p(names::AIRSPEED_MAX, Int16, 60.0, 10.0, 80.0, "m/s", "Highest airspeed demanded in the automatic modes", ArduPlane),
        p(names::AIRSPEED_CRUISE, Float, 40.0, 10.0, 80.0, "m/s", "Cruise airspeed: RTL's, the end of a takeoff's, a DO_CHANGE_SPEED of -2's; the other modes keep the target they have (ArduPlane's automatic modes all fly it)", ArduPlaneDiffers),
        p(names::STALL_MARGIN, Float, 1.02, 1.0, 2.0, "", "Airspeed targets at least this times stall", MorphsimOnly),
        p(names::STALL_PREVENTION, Int8, 1.0, 0.0, 1.0, "", "Stall protections: underspeed descent, engine-out glide, alpha limiter (0: off); ArduPlane's limits the bank at low airspeed", ArduPlaneDiffers),
        p(names::TECS_CLMB_MAX, Float, 2.5, 0.1, 20.0, "m/s", "Highest climb rate demanded (the altitude reference's rate limit)", ArduPlane),
        p(names::TECS_SINK_MAX, Float, 2.5, 0.1, 20.0, "m/s", "Highest descent rate demanded (the altitude reference's rate limit)", ArduPlane),
        p(names::ARSPD_RATE_MAX, Float, 0.3, 0.05, 5.0, "m/s/s", "Reference airspeed rate limit", MorphsimOnly),
        // Throttle: the controllers' input box, the takeoff's and FBWA's (MANUAL passes the stick through, as ArduPlane's).
        p(names::THR_MIN, Int8, 0.0, -100.0, 100.0, "%", "Lowest throttle in every mode but MANUAL; stored as sent in ArduPlane's range, a negative value (ArduPlane's reverse thrust, which the propeller lacks) flies as 0", ArduPlane),
        p(names::THR_MAX, Int8, 100.0, 0.0, 100.0, "%", "Highest throttle in every mode but MANUAL (also caps TKOFF_THR_MAX; its 0 is THR_MAX)", ArduPlane),
        // Lateral guidance and missions.
        p(names::ROLL_LIMIT_DEG, Float, 45.0, 5.0, 75.0, "deg", "Bank limit of the lateral guidance and FBWA (also capped by the stall margin)", ArduPlane),
        // Manual flying.
        p(names::PTCH_LIM_MAX_DEG, Float, 20.0, 0.0, 90.0, "deg", "FBWA's pitch at full back stick", ArduPlane),
        p(names::PTCH_LIM_MIN_DEG, Float, -25.0, -90.0, 0.0, "deg", "FBWA's pitch at full forward stick", ArduPlane),
        p(names::PTCH_TRIM_DEG, Float, 0.0, -45.0, 45.0, "deg", "Pitch of level flight: added to FBWA's and STABILIZE's pitch target, so centred sticks fly level (the airframe's level pitch at cruise is its trim angle of attack)", ArduPlane),
        // Inner loops (autopilot/src/pilot/attitude.rs): ArduPlane's names, units and
        // meaning. The values are this airframe's (the short wing's, scheduled with the
        // span), not ArduPlane SITL's small plane: its roll needs ~4x the feed-forward,
        // its dutch roll a yaw damper (ArduPlane's default YAW2SRV_DAMP is 0).
        p(names::RLL2SRV_TCONST, Float, 0.5, 0.05, 1.0, "s", "Roll: time constant from bank error to roll-rate demand", ArduPlane),
        p(names::RLL2SRV_RMAX, Int16, 60.0, 0.0, 180.0, "deg/s", "Roll: largest roll-rate demand at the short wing (0: none); the long wing rolls as much slower as it needs more aileron", ArduPlaneDiffers),
        p(names::RLL_RATE_P, Float, 1.0, 0.0, 5.0, "", "Roll rate: P", ArduPlane),
        p(names::RLL_RATE_I, Float, 1.0, 0.0, 5.0, "", "Roll rate: I", ArduPlane),
        p(names::RLL_RATE_D, Float, 0.01743, 0.0, 0.2, "", "Roll rate: D", ArduPlane),
        p(names::RLL_RATE_FF, Float, 1.0, 0.0, 5.0, "", "Roll rate: feed-forward", ArduPlane),
        p(names::RLL_RATE_IMAX, Float, 0.666, 0.0, 1.0, "", "Roll rate: integrator limit", ArduPlane),
        p(names::RLL_RATE_FLTT, Float, 3.0, 0.0, 100.0, "Hz", "Roll rate: target filter", ArduPlane),
        p(names::RLL_RATE_FLTD, Float, 12.0, 0.0, 100.0, "Hz", "Roll rate: derivative filter", ArduPlane),
        p(names::PTCH2SRV_TCONST, Float, 0.4, 0.05, 1.0, "s", "Pitch (FBWA, STABILIZE): time constant from pitch error to pitch-rate demand", ArduPlane),
        p(names::PTCH2SRV_RMAX_UP, Int16, 90.0, 0.0, 100.0, "deg/s", "Pitch: largest nose-up rate demand (0: none)", ArduPlane),
        p(names::PTCH2SRV_RMAX_DN, Int16, 90.0, 0.0, 100.0, "deg/s", "Pitch: largest nose-down rate demand (0: none)", ArduPlane),
        p(names::PTCH2SRV_RLL, Float, 1.0, 0.7, 1.5, "", "Pitch: the level turn's pitch rate fed forward per bank", ArduPlane),
        p(names::PTCH_RATE_P, Float, 2.9, 0.0, 10.0, "", "Pitch rate: P", ArduPlane),
        p(names::PTCH_RATE_I, Float, 0.3, 0.0, 5.0, "", "Pitch rate: I", ArduPlane),
        p(names::PTCH_RATE_D, Float, 0.0, 0.0, 0.2, "", "Pitch rate: D", ArduPlane),
        p(names::PTCH_RATE_FF, Float, 0.0, 0.0, 5.0, "", "Pitch rate: feed-forward (the elevator's trim at the measured alpha comes from the aircraft model)", ArduPlane),
        p(names::PTCH_RATE_IMAX, Float, 0.666, 0.0, 1.0, "", "Pitch rate: integrator limit", ArduPlane),
        p(names::PTCH_RATE_FLTT, Float, 3.0, 0.0, 100.0, "Hz", "Pitch rate: target filter", ArduPlane),
        p(names::PTCH_RATE_FLTD, Float, 12.0, 0.0, 100.0, "Hz", "Pitch rate: derivative filter", ArduPlane),
        p(names::YAW2SRV_SLIP, Float, 2.0, 0.0, 4.0, "", "Yaw: sideslip (lateral acceleration) gain", ArduPlane),
        p(names::YAW2SRV_INT, Float, 1.0, 0.0, 2.0, "", "Yaw: integrator gain", ArduPlane),
        p(names::YAW2SRV_DAMP, Float, 8.0, 0.0, 10.0, "", "Yaw: damping gain", ArduPlane),
        p(names::YAW2SRV_RLL, Float, 1.0, 0.8, 1.2, "", "Yaw: coordinated-turn yaw rate per bank", ArduPlane),
        p(names::YAW2SRV_IMAX, Int16, 1500.0, 0.0, 4500.0, "cdeg", "Yaw: integrator limit", ArduPlane),
        p(names::KFF_RDDRMIX, Float, 0.8, 0.0, 1.0, "", "Rudder per aileron (adverse-yaw mix)", ArduPlane),
        p(names::SCALING_SPEED, Float, 15.0, 0.0, 50.0, "m/s", "Airspeed the inner loops' gains are written for", ArduPlane),
        p(names::RC_OVERRIDE_TIME, Float, 3.0, -1.0, 120.0, "s", "RC override lifetime after the last one (0: overrides off, -1: no timeout)", ArduPlane),
        p(names::NAVL1_PERIOD, Float, 20.0, 1.0, 60.0, "s", "L1 guidance period", ArduPlane),
        p(names::NAVL1_DAMPING, Float, 0.75, 0.6, 1.0, "", "L1 guidance damping ratio", ArduPlane),
        p(names::NAVL1_LIM_BANK, Float, 0.0, 0.0, 89.0, "deg", "Bank limit of a loiter circle at the target airspeed (0: none of its own; the stall margin's bank limits it always); circles also widen by EAS2TAS^2 at altitude", ArduPlane),
        p(names::WP_RADIUS, Int16, 90.0, 1.0, 10000.0, "m", "Waypoint acceptance radius when an item gives 0", ArduPlane),
        p(names::WP_LOITER_RAD, Int16, 400.0, -RADIUS_MAX_M, RADIUS_MAX_M, "m", "Loiter radius when an item gives 0, and in LOITER, GUIDED and RTL; negative counter-clockwise", ArduPlane),
        p(names::RTL_ALTITUDE, Float, 100.0, -1.0, 10000.0, "m", "RTL's altitude above home, climbed or descended to (-1: the altitude flown)", ArduPlane),
        p(names::RTL_RADIUS, Int16, 0.0, -RADIUS_MAX_M, RADIUS_MAX_M, "m", "RTL's loiter radius around home (0: WP_LOITER_RAD); negative counter-clockwise", ArduPlane),
        // Takeoff.
        p(names::TKOFF_ALT, Int16, 50.0, 5.0, 3000.0, "m", "TAKEOFF mode's altitude above home", ArduPlane),
        p(names::TKOFF_DIST, Int16, 200.0, 0.0, 30000.0, "m", "TAKEOFF mode circles this far ahead of the takeoff point on its heading", ArduPlane),
        p(names::TKOFF_THR_MAX, Int8, 100.0, 0.0, 100.0, "%", "Throttle of the takeoff roll and climb-out (0: THR_MAX)", ArduPlane),
        p(names::TKOFF_ROTATE_SPD, Float, 0.0, 0.0, 80.0, "m/s", "Rotation airspeed (0: 1.1 x the 1 g stall speed at the current xi; ArduPlane's 0 rotates at once)", ArduPlaneDiffers),
        p(names::TKOFF_LVL_PITCH, Int8, 12.0, 3.0, 20.0, "deg", "Climb-out pitch up to TKOFF_ALT (ArduPlane's is up to TKOFF_LVL_ALT)", ArduPlaneDiffers),
        // Landing.
        p(names::LAND_FLARE_ALT, Float, 3.0, 0.0, 30.0, "m", "Flare at this height above the touchdown point", ArduPlane),
        p(names::LAND_FLARE_SEC, Float, 2.0, 0.0, 10.0, "s", "Flare this long before touchdown at the sink rate (0: on LAND_FLARE_ALT only)", ArduPlane),
        p(names::LAND_PITCH_DEG, Float, 0.0, -20.0, 20.0, "deg", "Lowest pitch in the flare", ArduPlane),
        p(names::LAND_DISARMDELAY, Int8, 20.0, 0.0, 127.0, "s", "Disarm this long after touchdown (0: stay armed)", ArduPlane),
        p(names::TECS_LAND_SINK, Float, 0.25, 0.0, 2.0, "m/s", "Sink rate the flare ends on", ArduPlane),
        // Morphing.
        p(names::MORPH_XI, Float, 0.0, 0.0, 1.0, "", "Morphing-ratio command xi", MorphsimOnly),
        p(names::MORPH_RATE, Float, 1.0 / 30.0, 0.001, 1.0, "1/s", "Morph actuator rate limit", MorphsimOnly),
        p(names::MORPH_SERVO_CH, Int, 9.0, 1.0, 16.0, "", "DO_SET_SERVO channel of the morph actuator", MorphsimOnly),
        p(names::MORPH_MODE, Int8, 0.0, 0.0, 1.0, "", "Changes the flight: 0 commanded (MORPH_XI, DO_SET_ACTUATOR, DO_SET_SERVO), 1 automatic (the autopilot's span schedule; morph commands are refused)", MorphsimOnly),
        // Failsafes (ArduPlane's GCS failsafe is a long failsafe: FS_LONG_TIMEOUT, FS_LONG_ACTN).
        p(names::FS_GCS_ENABL, Int8, 0.0, 0.0, 1.0, "", "GCS failsafe: 0 off, 1 on when the GCS heartbeat stops (ArduPlane's 2 RSSI and 3 AUTO-only are not modelled)", ArduPlane),
        p(names::FS_LONG_ACTN, Int8, 0.0, 0.0, 1.0, "", "Long failsafe action: 0 continue (every morphsim mode is an automatic one), 1 RTL (ArduPlane's 2 glide and 3 parachute are not modelled)", ArduPlane),
        p(names::FS_LONG_TIMEOUT, Float, 5.0, 1.0, 300.0, "s", "GCS heartbeat silence before the long failsafe", ArduPlane),
        p(names::SYSID_MYGCS, Int16, 255.0, 1.0, 255.0, "", "Ground station's system id: only its RC_CHANNELS_OVERRIDE and MANUAL_CONTROL are flown, only its heartbeats count for the failsafe", ArduPlane),
        p(names::SYSID_ENFORCE, Int16, 0.0, 0.0, 1.0, "", "1: messages from any other system id than SYSID_MYGCS are ignored (commands, parameters, missions, heartbeats)", ArduPlane),
        p(names::ARMING_CHECK, Int, 1.0, 0.0, 2_147_483_647.0, "", "Arming checks, bits: 1 all, 256 battery (fence and mission are checked unless 0); 0 none", ArduPlane),
        p(names::RTL_AUTOLAND, Int8, 0.0, 0.0, 2.0, "", "RTL with a DO_LAND_START in the mission: 0 home and circle (arming refused), 1 fly the landing sequence from home, 2 at once", ArduPlane),
        // Battery monitor and failsafe (ArduPilot's AP_BattMonitor; the actions are ArduPlane's Failsafe_Action).
        p(names::BATT_MONITOR, Int8, 4.0, 0.0, 4.0, "", "Battery monitor: 0 none (no failsafe or arming check, no BATTERY_STATUS, SYS_STATUS's battery not enabled, 0 V, current and charge -1, as ArduPlane), 3 voltage only (no capacity checks; current and charge -1), 4 voltage and current; 1 and 2 read as 0", ArduPlane),
        p(names::BATT_LOW_VOLT, Float, 0.0, 0.0, 1000.0, "V", "Low-battery failsafe below this voltage for BATT_LOW_TIMER (0: off)", ArduPlane),
        p(names::BATT_LOW_MAH, Float, 0.0, 0.0, 10_000_000.0, "mAh", "Low-battery failsafe below this charge left (0: off)", ArduPlane),
        p(names::BATT_CRT_VOLT, Float, 0.0, 0.0, 1000.0, "V", "Critical-battery failsafe below this voltage for BATT_LOW_TIMER (0: off)", ArduPlane),
        p(names::BATT_CRT_MAH, Float, 0.0, 0.0, 10_000_000.0, "mAh", "Critical-battery failsafe below this charge left (0: off)", ArduPlane),
        p(names::BATT_FS_LOW_ACT, Int8, 0.0, 0.0, 6.0, "", "Low-battery action: 0 none, 1 RTL, 2 land (DO_LAND_START, else RTL), 3 terminate (disarm), 4 and 6 as 2 (no VTOL), 5 none (no parachute)", ArduPlane),
        p(names::BATT_FS_CRT_ACT, Int8, 0.0, 0.0, 6.0, "", "Critical-battery action, as BATT_FS_LOW_ACT", ArduPlane),
        p(names::BATT_LOW_TIMER, Int8, 10.0, 0.0, 120.0, "s", "Seconds below a failsafe voltage before it triggers (0: the voltage failsafes are off)", ArduPlane),
        p(names::BATT_FS_VOLTSRC, Int8, 0.0, 0.0, 1.0, "", "Voltage the failsafes read: 0 raw, 1 sag-compensated (voltage + current x pack resistance)", ArduPlane),
        p(names::BATT_ARM_VOLT, Float, 0.0, 0.0, 1000.0, "V", "Arming refused below this voltage (0: no check)", ArduPlane),
        p(names::BATT_ARM_MAH, Int, 0.0, 0.0, 10_000_000.0, "mAh", "Arming refused below this charge left (0: no check)", ArduPlane),
        // Geofence and rally points.
        p(names::FENCE_ENABLE, Int8, 0.0, 0.0, 1.0, "", "Geofence on (1) or off (0); DO_FENCE_ENABLE switches it without writing this", ArduPlane),
        p(names::FENCE_TYPE, Int8, 4.0, 0.0, 15.0, "", "Fence types, bits: 1 max altitude, 2 circle round home, 4 uploaded polygons and circles, 8 min altitude", ArduPlane),
        p(names::FENCE_ACTION, Int8, 1.0, 0.0, 6.0, "", "On a breach: 0 report only, 1 RTL, 6 GUIDED to the fence return point (ArduPlane's other actions are refused)", ArduPlane),
        p(names::FENCE_ALT_MAX, Float, 100.0, 10.0, 10000.0, "m", "Maximum-altitude fence, above home", ArduPlane),
        p(names::FENCE_ALT_MIN, Float, -10.0, -100.0, 10000.0, "m", "Minimum-altitude fence, above home (arms itself FENCE_MARGIN above it)", ArduPlane),
        p(names::FENCE_RADIUS, Float, 300.0, 30.0, 10000.0, "m", "Radius of the circle fence around home", ArduPlane),
        p(names::FENCE_MARGIN, Float, 2.0, 1.0, 10.0, "m", "Height above FENCE_ALT_MIN at which the floor arms itself", ArduPlane),
        p(names::RALLY_LIMIT_KM, Float, 5.0, 0.0, 1000.0, "km", "RTL goes home when every rally point is farther than this (0: no limit)", ArduPlane),
        p(names::RALLY_INCL_HOME, Int8, 0.0, 0.0, 1.0, "", "Home counts as a rally point for RTL (1)", ArduPlane),
    ]
}
