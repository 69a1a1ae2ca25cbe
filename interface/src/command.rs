//! What a ground link may ask of the vehicle and what it answers.

use missions::{Fence, Mission, MissionLimits, RallyPoint};

use crate::rc::StickInput;
use crate::FlightMode;

/// A request from a ground link, already translated from MAVLink into domain units.
///
/// Setpoints are absolute and idempotent (sending the same one twice is the same as
/// once), which is what makes MAVLink command retransmission harmless. Missions are
/// replaced whole, so the same holds for them.
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleCommand {
    /// Switch flight mode.
    SetMode(FlightMode),
    /// Arm (`true`) or disarm (`false`). `force` is MAVLink's magic 21196.
    Arm { arm: bool, force: bool },
    /// Take off to `altitude_amsl_m` (None: `TKOFF_ALT` above home), as TAKEOFF mode
    /// does (MAV_CMD_NAV_TAKEOFF under the generic identity).
    Takeoff { altitude_amsl_m: Option<f64> },
    /// Land at home in [`FlightMode::Land`] (MAV_CMD_NAV_LAND under the generic identity).
    Land,
    /// Continue the mission at its landing sequence, the first DO_LAND_START item,
    /// in AUTO (MAV_CMD_DO_LAND_START).
    LandStart,
    /// Altitude setpoint above mean sea level, metres.
    SetAltitudeAmsl { altitude_m: f64 },
    /// Airspeed setpoint, m/s.
    SetAirspeed { airspeed_mps: f64 },
    /// Morphing-ratio command xi in [0, 1].
    SetXi { xi: f64 },
    /// Write parameter `index` of the [`ParamTable`] (the bridge resolved the name).
    SetParam { index: usize, value: f64 },
    /// The ground-station link was lost (no GCS heartbeat for `FS_LONG_TIMEOUT`
    /// seconds of wall time) or has come back. The bridge measures; the vehicle acts.
    GroundLink { lost: bool },
    /// Replace the mission (after validating it; a refused mission leaves the old one
    /// loaded and flyable). Item numbers are the mission's own: no home item.
    SetMission(Mission),
    /// Remove the mission.
    ClearMission,
    /// Continue the mission at item `seq` (mission numbering, no home item).
    SetCurrentItem(u16),
    /// Fly to a point in GUIDED and circle it (DO_REPOSITION, SET_POSITION_TARGET_GLOBAL_INT,
    /// the guided MISSION_ITEM). Refused outside GUIDED unless `enter_guided`.
    FlyTo(GuidedTarget),
    /// Replace the geofence's zones (mission type FENCE); an empty fence removes them.
    SetFence(Fence),
    /// Replace the rally points (mission type RALLY); none removes them.
    SetRally(Vec<RallyPoint>),
    /// MAV_CMD_DO_FENCE_ENABLE (the parameter `FENCE_ENABLE` is not written, as on ArduPilot).
    FenceEnable(FenceEnable),
    /// Stick input from a ground station (the bridge's decoding of
    /// RC_CHANNELS_OVERRIDE and MANUAL_CONTROL); refused when an axis is out of range.
    Sticks(StickInput),
}

/// What MAV_CMD_DO_FENCE_ENABLE asks (its param1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FenceEnable {
    /// 0: every fence off.
    Disable,
    /// 1: every configured fence on (the floor arms itself once above it).
    Enable,
    /// 2: the minimum-altitude fence off.
    DisableFloor,
}

/// What AUTO does after the mission's last item.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MissionEnd {
    /// Circle where the mission ended, staying in AUTO.
    #[default]
    Loiter,
    /// Switch to RTL (ArduPlane: "Mission complete, changing mode to RTL").
    Rtl,
}

/// A point to fly to in GUIDED; the bridge has converted its altitude frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidedTarget {
    /// The point, WGS-84 degrees.
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// New altitude target, m AMSL (None: keep the one flown).
    pub altitude_amsl_m: Option<f64>,
    /// Radius to circle the point at, m, negative counter-clockwise (None: `WP_LOITER_RAD`).
    pub loiter_radius_m: Option<f64>,
    /// Switch to GUIDED first (DO_REPOSITION's change-mode flag).
    pub enter_guided: bool,
}

/// Farthest from home a GUIDED point may be, m: where the local tangent plane the
/// navigation flies on is still accurate to about a metre.
pub const GUIDED_DISTANCE_MAX_M: f64 = 100_000.0;

/// The point GUIDED circles, as telemetry reports it (POSITION_TARGET_GLOBAL_INT).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidedPoint {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// m AMSL: the altitude target.
    pub altitude_amsl_m: f64,
}

/// Ranges for commanded setpoints: airspeeds from the parameters, altitudes from the
/// home field to the aircraft's absolute ceiling (the autopilot narrows them with the
/// xi-dependent flight envelope).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointLimits {
    /// Lowest altitude setpoint, m AMSL.
    pub altitude_min_m: f64,
    /// Highest altitude setpoint, m AMSL.
    pub altitude_max_m: f64,
    /// Lowest airspeed setpoint, m/s.
    pub airspeed_min_mps: f64,
    /// Highest airspeed setpoint, m/s.
    pub airspeed_max_mps: f64,
}

impl SetpointLimits {
    /// The envelope for checking a mission's items: the altitudes, and any finite
    /// DO_CHANGE_SPEED, as ArduPlane stores any; the vehicle ignores one outside the
    /// airspeed limits when the item runs, and says so.
    pub fn mission_limits(&self) -> MissionLimits {
        MissionLimits {
            altitude_min_m: self.altitude_min_m,
            altitude_max_m: self.altitude_max_m,
            airspeed_min_mps: f64::MIN,
            airspeed_max_mps: f64::MAX,
        }
    }
}

/// The vehicle's answer to one command. Outcomes are not errors: a denied setpoint is a
/// normal answer that the bridge turns into a COMMAND_ACK and a STATUSTEXT.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandOutcome {
    /// Done (or started, for slewed setpoints).
    Accepted,
    /// Refused in this state or with these values; state unchanged. The reason is
    /// shown to the operator.
    Denied { reason: String },
    /// Valid, but could not be carried out (e.g. AUTO without a mission).
    Failed { reason: String },
    /// Busy; the same command may succeed later.
    TemporarilyRejected { reason: String },
    /// The vehicle does not implement this command.
    Unsupported,
    /// Valid so far, and its effect needs work that takes many steps (a controller
    /// build): the final outcome follows, under this ticket, from
    /// [`Vehicle::poll_outcome`]. Nothing has changed yet; it changes only if the
    /// final outcome is Accepted.
    InProgress { ticket: Ticket },
}

/// Names a command answered [`CommandOutcome::InProgress`] until its final outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Ticket(pub u64);

impl CommandOutcome {
    /// A denial with its reason.
    pub fn denied(reason: impl Into<String>) -> Self {
        CommandOutcome::Denied { reason: reason.into() }
    }

    /// A failure with its reason.
    pub fn failed(reason: impl Into<String>) -> Self {
        CommandOutcome::Failed { reason: reason.into() }
    }

    /// The operator-facing reason, if the outcome has one.
    pub fn reason(&self) -> Option<&str> {
        match self {
            CommandOutcome::Denied { reason }
            | CommandOutcome::Failed { reason }
            | CommandOutcome::TemporarilyRejected { reason } => Some(reason),
            CommandOutcome::Accepted | CommandOutcome::Unsupported | CommandOutcome::InProgress { .. } => None,
        }
    }
}
