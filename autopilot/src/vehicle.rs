//! The vehicle's boundary as plain data: what a ground link may ask of the vehicle
//! ([`VehicleCommand`]), what it answers ([`CommandOutcome`]), what it reports each step
//! ([`VehicleTelemetry`]) and its tunable parameters ([`ParamTable`]).
//!
//! No MAVLink, no sockets, no clocks here. The MAVLink bridge translates messages into
//! these types; the fixed-step vehicle loop consumes [`VehicleCommand`]s between steps,
//! answers each with one [`CommandOutcome`], and publishes a [`VehicleTelemetry`]
//! snapshot after every step. SI units and radians throughout; degrees appear only in
//! names ending `_deg` (geographic coordinates).
//!
//! Parameter writes are checked here ([`ParamTable::set`] against their descriptors),
//! and the parameters define the [`SetpointLimits`]; setpoints are checked by the
//! autopilot against those limits and the xi-dependent flight envelope
//! ([`crate::setpoint`]). Both give reasons that name the violated limit, so a ground
//! station can be told why without the bridge knowing any ranges.

use std::fmt;

use missions::mission::RADIUS_MAX_M;
use missions::{Fence, Mission, MissionLimits, RallyPoint};
use sim::lateral::LocalTangentPlane;
use thiserror::Error;

pub use crate::control::ControllerKind;

/// Flight modes of the simulated autopilot. A closed set; the bridge maps each to the
/// ArduPlane `custom_mode` number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlightMode {
    /// Hold the current altitude and airspeed (ArduPlane FBWB); the air-start mode.
    Fbwb,
    /// Hold altitude and airspeed like FBWB (ArduPlane CRUISE).
    Cruise,
    /// Fly to the commanded point ([`VehicleCommand::FlyTo`]) and circle it; entered
    /// without one, circle the point of entry at the altitude of entry (as ArduPlane).
    /// Altitude, airspeed and xi commands are taken.
    Guided,
    /// Circle the point where the mode was entered (`WP_LOITER_RAD`, clockwise) at the altitude of entry.
    Loiter,
    /// Fly home at the current altitude and `AIRSPEED_CRUISE`, then circle home.
    Rtl,
    /// Fly the loaded mission; at its end circle where it ended, or RTL
    /// ([`MissionEnd`]).
    Auto,
    /// No autopilot: the surfaces follow the sticks (RC input, [`crate::rc`]): the
    /// roll stick commands a roll rate, the pitch stick the elevator, the throttle
    /// stick the throttle. The ground-start mode, as ArduPlane boots; in the air only
    /// with live RC input.
    Manual,
    /// ArduPlane STABILIZE: wings and pitch levelled with the sticks centred, the
    /// sticks added to the surfaces; throttle from the stick. In the air only with
    /// live RC input.
    Stabilize,
    /// ArduPlane FBWA: the roll and pitch sticks command bank and pitch angles
    /// within `ROLL_LIMIT_DEG` and `PTCH_LIM_MIN_DEG`..`PTCH_LIM_MAX_DEG`; throttle
    /// from the stick. In the air only with live RC input.
    Fbwa,
    /// Take off (ArduPlane TAKEOFF): ground roll at `TKOFF_THR_MAX`, rotation at
    /// `TKOFF_ROTATE_SPD`, climb-out at `TKOFF_LVL_PITCH` to `TKOFF_ALT`, then circle there.
    Takeoff,
    /// Land at home (ArduPlane AUTOLAND; MAV_CMD_NAV_LAND under the generic
    /// identity): the glide path from where the mode is entered to home, flare,
    /// rollout, disarm after `LAND_DISARMDELAY`.
    Land,
}

impl FlightMode {
    /// Every mode, in a stable order (for listings and tests).
    pub const ALL: [FlightMode; 11] = [
        FlightMode::Fbwb,
        FlightMode::Cruise,
        FlightMode::Guided,
        FlightMode::Loiter,
        FlightMode::Rtl,
        FlightMode::Auto,
        FlightMode::Manual,
        FlightMode::Stabilize,
        FlightMode::Fbwa,
        FlightMode::Takeoff,
        FlightMode::Land,
    ];

    /// Upper-case name as ArduPilot ground stations print it.
    pub fn name(self) -> &'static str {
        match self {
            FlightMode::Fbwb => "FBWB",
            FlightMode::Cruise => "CRUISE",
            FlightMode::Guided => "GUIDED",
            FlightMode::Loiter => "LOITER",
            FlightMode::Rtl => "RTL",
            FlightMode::Auto => "AUTO",
            FlightMode::Manual => "MANUAL",
            FlightMode::Stabilize => "STABILIZE",
            FlightMode::Fbwa => "FBWA",
            FlightMode::Takeoff => "TAKEOFF",
            FlightMode::Land => "AUTOLAND",
        }
    }

    /// Modes that hold the state the vehicle had when it entered them.
    pub fn is_hold(self) -> bool {
        matches!(self, FlightMode::Fbwb | FlightMode::Cruise | FlightMode::Loiter)
    }

    /// Whether setpoints commanded over the link (altitude, airspeed) are taken.
    /// ArduPlane takes DO_CHANGE_ALTITUDE/SPEED in its automatic modes; we accept them
    /// in GUIDED and in the hold modes (where they replace the held value).
    pub fn accepts_setpoints(self) -> bool {
        !matches!(self, FlightMode::Rtl | FlightMode::Auto | FlightMode::Takeoff | FlightMode::Land) && !self.is_manual()
    }

    /// Modes flown by the pilot's sticks (RC input): MANUAL, STABILIZE, FBWA.
    pub fn is_manual(self) -> bool {
        matches!(self, FlightMode::Manual | FlightMode::Stabilize | FlightMode::Fbwa)
    }

    /// Modes that may be entered with the wheels on the runway (the others fly a
    /// controller that needs the aircraft in the air). GUIDED waits there, idle with
    /// the brakes on, as ArduPlane's GUIDED with its throttle suppressed on the ground.
    pub fn allowed_on_ground(self) -> bool {
        self.is_manual() || matches!(self, FlightMode::Takeoff | FlightMode::Guided)
    }
}

impl fmt::Display for FlightMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Where the flight is between the runway and the air (MAVLink's MAV_LANDED_STATE).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LandedState {
    /// On the wheels, not taking off (standing, or rolling out after a landing).
    OnGround,
    /// A takeoff under way: the roll and the climb-out to the takeoff altitude.
    Takeoff,
    /// Flying.
    InAir,
    /// A landing under way in the air: the approach and the flare.
    Landing,
}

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
    /// RC input from a ground station (RC_CHANNELS_OVERRIDE, MANUAL_CONTROL).
    RcOverride(crate::rc::RcOverride),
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

/// The geofence as telemetry reports it (SYS_STATUS geofence bits, FENCE_STATUS).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FenceStatus {
    /// Some configured fence type can be checked (SYS_STATUS present).
    pub present: bool,
    /// Some fence type is enabled (FENCE_STATUS is sent).
    pub enabled: bool,
    /// Present, enabled and with an action other than report-only (SYS_STATUS enabled).
    pub acting: bool,
    /// `FENCE_TYPE` bits breached now.
    pub breaches: u8,
    /// Breaches since start.
    pub breach_count: u16,
    /// Simulation time of the last breach, s.
    pub breach_time_s: f64,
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

/// Where the flight starts, and the reference for position and relative altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Home {
    /// Geodetic latitude, degrees (WGS84).
    pub lat_deg: f64,
    /// Geodetic longitude, degrees.
    pub lon_deg: f64,
    /// Home altitude above mean sea level, m (the zero of "relative altitude").
    pub altitude_amsl_m: f64,
    /// Heading at the air start, radians from true north, clockwise.
    pub heading_rad: f64,
}

impl Default for Home {
    fn default() -> Self {
        // An arbitrary spot with nothing nearby; the paper gives none.
        Home { lat_deg: 47.397742, lon_deg: 8.545594, altitude_amsl_m: 488.0, heading_rad: 0.0 }
    }
}

impl Home {
    /// The local tangent plane (north, east) around home that positions live on.
    pub fn tangent_plane(&self) -> LocalTangentPlane {
        LocalTangentPlane::new(self.lat_deg, self.lon_deg)
    }

    /// Latitude and longitude (degrees, WGS-84) of the point `north_m`, `east_m` from home.
    pub fn position_ne(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        self.tangent_plane().to_geodetic(north_m, east_m)
    }

    /// Latitude and longitude (degrees) of the point `downrange_m` metres from home
    /// along the start heading.
    pub fn position_at(&self, downrange_m: f64) -> (f64, f64) {
        self.position_ne(downrange_m * self.heading_rad.cos(), downrange_m * self.heading_rad.sin())
    }
}

/// The setpoints the vehicle is currently tracking (after mode logic, before slewing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedSetpoints {
    /// m AMSL.
    pub altitude_amsl_m: f64,
    /// m/s.
    pub airspeed_mps: f64,
    /// Morphing-ratio command in [0, 1].
    pub xi: f64,
}

/// One snapshot of the vehicle, published after every fixed step. `Copy` and
/// allocation-free so publishing it each tick costs a memcpy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleTelemetry {
    /// Simulation step counter (the owner of time).
    pub tick: u64,
    /// Simulation time, s (tick times the step).
    pub time_s: f64,
    /// True airspeed V, m/s.
    pub airspeed_mps: f64,
    /// Ground speed, m/s (airspeed projected on the ground and corrected for wind).
    pub groundspeed_mps: f64,
    /// Angle of attack alpha, rad.
    pub alpha_rad: f64,
    /// Pitch angle theta, rad.
    pub theta_rad: f64,
    /// Pitch rate q, rad/s.
    pub pitch_rate_radps: f64,
    /// Altitude above mean sea level h, m.
    pub altitude_amsl_m: f64,
    /// Rate of climb h', m/s.
    pub climb_rate_mps: f64,
    /// Distance flown over the ground since the start, m.
    pub downrange_m: f64,
    /// Bank (roll) angle, rad, positive right wing down.
    pub roll_rad: f64,
    /// Heading, rad clockwise from true north, in [0, 2 pi).
    pub heading_rad: f64,
    /// Ground velocity north, m/s.
    pub velocity_north_mps: f64,
    /// Ground velocity east, m/s.
    pub velocity_east_mps: f64,
    /// Latitude, degrees (WGS-84).
    pub lat_deg: f64,
    /// Longitude, degrees (WGS-84).
    pub lon_deg: f64,
    /// Bank the lateral guidance commands, rad (0 wings level in the hold modes).
    pub nav_roll_rad: f64,
    /// Bearing to the current navigation target (waypoint or loiter centre), rad.
    pub target_bearing_rad: f64,
    /// Distance to the current navigation target, m (0 without one).
    pub wp_distance_m: f64,
    /// Cross-track error, m (right of the leg / outside the circle positive).
    pub xtrack_error_m: f64,
    /// Morphing ratio xi in [0, 1] (actual, after the morph actuator).
    pub xi: f64,
    /// Morphing-ratio command in [0, 1].
    pub xi_cmd: f64,
    /// Elevator deflection, rad.
    pub elevator_rad: f64,
    /// Throttle in [0, 1].
    pub throttle: f64,
    /// Bank command the roll loop follows, rad (the aileron channel's output).
    pub bank_command_rad: f64,
    /// Live RC override per channel 1..8, us (0: none).
    pub rc_pulse_us: [u16; crate::rc::RC_CHANNELS],
    /// Current flight mode.
    pub mode: FlightMode,
    /// Motor armed.
    pub armed: bool,
    /// Airborne: the wheels are off the runway.
    pub in_air: bool,
    /// Where the flight is between the runway and the air (EXTENDED_SYS_STATE).
    pub landed_state: LandedState,
    /// Setpoints being tracked.
    pub setpoints: TrackedSetpoints,
    /// Controller in the loop.
    pub controller: ControllerKind,
    /// Wall-clock time the last controller step took, s (a measurement, not sim time).
    pub ctrl_solve_time_s: f64,
    /// Controller steps whose computation took longer than their wall-time budget
    /// (the sample time over the speed-up), counted by the vehicle's deadline monitor.
    pub ctrl_deadline_misses: u64,
    /// Peak over the last complete second of simulation time of controller step
    /// time over its budget (1: the whole budget; SYS_STATUS `load` in per-mille).
    pub ctrl_load: f64,
    /// Overall health (HEARTBEAT system_status).
    pub health: SystemHealth,
    /// Controller steps that failed (infeasible, not converged) or used the fallback.
    pub ctrl_fail_count: u64,
    /// Share of the QP controllers' steps since start that took the exact fast
    /// path (the unconstrained optimum held every row: no interior-point solve).
    pub ctrl_fast_path_share: f64,
    /// Home and track.
    pub home: Home,
    /// The altitudes targets may have, m AMSL: from the home field to the aircraft's
    /// absolute ceiling (what a mission's items are checked against).
    pub altitude_range_m: [f64; 2],
    /// Current mission item, mission numbering (0 without a mission).
    pub mission_seq: u16,
    /// Items in the loaded mission (0: none loaded).
    pub mission_count: u16,
    /// The point GUIDED flies to and circles (None outside GUIDED).
    pub guided_target: Option<GuidedPoint>,
    /// The mission has been flown to its end (until AUTO or a new mission restarts it).
    pub mission_complete: bool,
    /// The propulsion battery's monitor readings.
    pub battery: sim::propulsion::BatteryReading,
    /// The steady wind: the air's velocity over the ground, north and east, m/s.
    pub wind_ne_mps: (f64, f64),
    /// The geofence.
    pub fence: FenceStatus,
}

impl VehicleTelemetry {
    /// Altitude above home, m.
    pub fn relative_altitude_m(&self) -> f64 {
        self.altitude_amsl_m - self.home.altitude_amsl_m
    }

    /// Flight-path angle gamma = theta - alpha, rad.
    pub fn flight_path_rad(&self) -> f64 {
        self.theta_rad - self.alpha_rad
    }

    /// Level flight at the paper's trim point (5000 m, 40 m/s, xi = 0), for tests and
    /// as an initial value before the first step.
    pub fn level_at(altitude_amsl_m: f64, airspeed_mps: f64, home: Home) -> Self {
        // The paper's trim at xi = 0: alpha = theta = 0.1655 rad (eq. 9), elevator
        // -0.2687 rad and throttle 55 % (eq. 10).
        VehicleTelemetry {
            tick: 0,
            time_s: 0.0,
            airspeed_mps,
            groundspeed_mps: airspeed_mps,
            alpha_rad: 0.1655,
            theta_rad: 0.1655,
            pitch_rate_radps: 0.0,
            altitude_amsl_m,
            climb_rate_mps: 0.0,
            downrange_m: 0.0,
            roll_rad: 0.0,
            heading_rad: home.heading_rad,
            velocity_north_mps: airspeed_mps * home.heading_rad.cos(),
            velocity_east_mps: airspeed_mps * home.heading_rad.sin(),
            lat_deg: home.lat_deg,
            lon_deg: home.lon_deg,
            nav_roll_rad: 0.0,
            target_bearing_rad: home.heading_rad,
            wp_distance_m: 0.0,
            xtrack_error_m: 0.0,
            xi: 0.0,
            xi_cmd: 0.0,
            elevator_rad: -0.2687,
            throttle: 0.55,
            bank_command_rad: 0.0,
            rc_pulse_us: [0; crate::rc::RC_CHANNELS],
            mode: FlightMode::Cruise,
            armed: true,
            in_air: true,
            landed_state: LandedState::InAir,
            setpoints: TrackedSetpoints { altitude_amsl_m, airspeed_mps, xi: 0.0 },
            controller: ControllerKind::Mpc,
            ctrl_solve_time_s: 0.0,
            ctrl_deadline_misses: 0,
            ctrl_load: 0.0,
            health: SystemHealth::Nominal,
            ctrl_fail_count: 0,
            ctrl_fast_path_share: 0.0,
            home,
            altitude_range_m: [home.altitude_amsl_m.max(sim::atmosphere::FLOOR_M), sim::atmosphere::CEILING_M],
            mission_seq: 0,
            mission_count: 0,
            guided_target: None,
            mission_complete: false,
            battery: sim::propulsion::Battery::full(&sim::propulsion::ElectricPropulsion::default()).reading(),
            wind_ne_mps: (0.0, 0.0),
            fence: FenceStatus::default(),
        }
    }
}

/// The vehicle's health as HEARTBEAT reports it (MAV_STATE).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SystemHealth {
    /// Flying normally (MAV_STATE_ACTIVE).
    #[default]
    Nominal,
    /// A failure is detected and handled; the aircraft still navigates
    /// (MAV_STATE_CRITICAL: the controller emergency, a jammed morph actuator).
    Critical,
    /// Control is lost over part of the airframe (MAV_STATE_EMERGENCY); not
    /// raised by the simulated autopilot today, kept for the mapping's completeness.
    Emergency,
}

/// How urgent an operator notice is (maps onto MAVLink's MAV_SEVERITY).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// The vehicle is in danger (failsafe engaged).
    Critical,
    /// Something failed.
    Error,
    /// Something may fail.
    Warning,
    /// Normal but significant (mode changes).
    Notice,
    /// Informational.
    Info,
}

/// A message for the operator raised by the vehicle itself (failsafes, automatic mode
/// changes, controller fallbacks).
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    /// Urgency.
    pub severity: Severity,
    /// Text; the bridge truncates it to MAVLink's 50 characters.
    pub text: String,
}

/// A vehicle that a fixed-step loop can drive: commands are applied between steps, one
/// step advances simulation time by [`Vehicle::step_s`], and the loop publishes
/// [`Vehicle::telemetry`] after each step. Synchronous and clock-free: pacing against
/// the wall clock (speed-up) belongs to the driver, not to the vehicle.
pub trait Vehicle {
    /// Applies one command and answers it. Must leave the state unchanged unless the
    /// outcome is [`CommandOutcome::Accepted`].
    fn command(&mut self, command: VehicleCommand) -> CommandOutcome;
    /// Advances the simulation by one fixed step.
    fn step(&mut self);
    /// Length of one step, s of simulation time.
    fn step_s(&self) -> f64;
    /// The state after the last step.
    fn telemetry(&self) -> VehicleTelemetry;
    /// Current parameters (descriptors fixed, values may change on [`VehicleCommand::SetParam`]).
    fn params(&self) -> &ParamTable;
    /// Told once by the driver before the first step: how many times faster than the
    /// wall clock it paces the steps (1 in real time). A deadline monitor divides the
    /// sample time by it to get the wall-time budget of a control step.
    fn set_pace(&mut self, speedup: f64) {
        let _ = speedup;
    }
    /// Takes the next pending operator notice, if any.
    fn poll_notice(&mut self) -> Option<Notice> {
        None
    }
    /// The loaded mission (empty without one); changes only on commands.
    fn mission(&self) -> &Mission {
        &NO_MISSION
    }
    /// Takes the next mission item completed since the last call (mission numbering).
    fn poll_reached(&mut self) -> Option<u16> {
        None
    }
    /// Takes the next final outcome of a command answered [`CommandOutcome::InProgress`].
    /// Every ticket handed out gets exactly one.
    fn poll_outcome(&mut self) -> Option<(Ticket, CommandOutcome)> {
        None
    }
}

/// The mission of a vehicle that has none.
static NO_MISSION: Mission = Mission { items: Vec::new() };

/// Longest parameter name MAVLink carries (PARAM_VALUE.param_id is 16 bytes).
pub const PARAM_NAME_MAX: usize = missions::params::NAME_MAX_CHARS;

/// Whether a parameter holds a real number or an integer (an enum index, a count, a
/// channel), and of which width: ArduPilot's type, which PARAM_VALUE carries.
/// Integers travel as floats (ArduPilot's C-cast encoding) but must be whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// Any finite value in range (REAL32).
    Float,
    /// A whole number in range (INT32).
    Int,
    /// A whole number in range (INT8).
    Int8,
    /// A whole number in range (INT16).
    Int16,
}

impl ParamKind {
    /// Whether values must be whole.
    pub fn is_integer(self) -> bool {
        self != ParamKind::Float
    }

    /// The parameter table's "type" column.
    pub fn label(self) -> &'static str {
        match self {
            ParamKind::Float => "float",
            ParamKind::Int => "int32",
            ParamKind::Int8 => "int8",
            ParamKind::Int16 => "int16",
        }
    }

    /// The range the type itself holds (what ArduPilot accepts for a parameter
    /// it only stores).
    pub fn type_range(self) -> (f64, f64) {
        match self {
            ParamKind::Float => (-f64::from(f32::MAX), f64::from(f32::MAX)),
            ParamKind::Int => (f64::from(i32::MIN), f64::from(i32::MAX)),
            ParamKind::Int8 => (f64::from(i8::MIN), f64::from(i8::MAX)),
            ParamKind::Int16 => (f64::from(i16::MIN), f64::from(i16::MAX)),
        }
    }
}

/// One parameter: its name, range, default and documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDescriptor {
    /// ASCII upper-case name, at most [`PARAM_NAME_MAX`] characters.
    pub name: &'static str,
    /// Float or integer.
    pub kind: ParamKind,
    /// Value at start-up.
    pub default: f64,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// Unit as shown to the user ("m", "m/s", "s", "" for none).
    pub unit: &'static str,
    /// One line of documentation; says how the meaning differs from ArduPlane's or
    /// SITL's where [`Counterpart`] says it does.
    pub description: &'static str,
    /// The ArduPilot parameter of the same name, if any.
    pub counterpart: Counterpart,
}

/// How a parameter relates to the ArduPilot parameter of the same name, so a saved
/// ArduPlane file and a script written for ArduPlane mean the same here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counterpart {
    /// No ArduPilot parameter: morphsim's own name and meaning.
    MorphsimOnly,
    /// ArduPlane 4.5's name, unit and meaning (the range and default may differ: they
    /// are this aircraft's).
    ArduPlane,
    /// ArduPlane 4.5's name and unit; the meaning differs as the description says.
    ArduPlaneDiffers,
    /// ArduPlane's name, type and SITL default for hardware morphsim does not have
    /// (serial ports, sensors' calibration, the board): stored and read back, with
    /// no effect, as ArduPlane stores whatever a PARAM_SET of its type holds.
    ArduPlaneStored,
    /// ArduPilot SITL's simulation parameter: name, unit and meaning.
    Sitl,
    /// ArduPilot SITL's name; the meaning differs as the description says.
    SitlDiffers,
}

impl Counterpart {
    /// The parameter table's "ArduPilot" column.
    pub fn label(self) -> &'static str {
        match self {
            Counterpart::MorphsimOnly => "morphsim only",
            Counterpart::ArduPlane => "ArduPlane 4.5",
            Counterpart::ArduPlaneDiffers => "ArduPlane 4.5, meaning differs",
            Counterpart::ArduPlaneStored => "ArduPlane 4.5, stored, no effect",
            Counterpart::Sitl => "ArduPilot SITL",
            Counterpart::SitlDiffers => "ArduPilot SITL, meaning differs",
        }
    }
}

impl ParamDescriptor {
    /// Checks `value` against this descriptor.
    pub fn check(&self, value: f64) -> Result<(), ParamError> {
        if !value.is_finite() {
            return Err(ParamError::NonFinite { name: self.name });
        }
        if value < self.min || value > self.max {
            return Err(ParamError::OutOfRange { name: self.name, value, min: self.min, max: self.max });
        }
        if self.kind.is_integer() && value.fract() != 0.0 {
            return Err(ParamError::NotInteger { name: self.name, value });
        }
        Ok(())
    }
}

/// Why a parameter table could not be built or written.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// No parameter of that name.
    #[error("no parameter {name}")]
    Unknown { name: String },
    /// A name morphsim used before it took ArduPlane 4.5's.
    #[error("{name} is now {now}, as on ArduPlane 4.5")]
    Renamed { name: String, now: &'static str },
    /// No parameter at that index.
    #[error("no parameter at index {index}")]
    BadIndex { index: usize },
    /// NaN or infinite.
    #[error("{name}: value is not finite")]
    NonFinite { name: &'static str },
    /// Outside the descriptor's range.
    #[error("{name} {value} outside [{min}, {max}]")]
    OutOfRange { name: &'static str, value: f64, min: f64, max: f64 },
    /// An integer parameter given a fraction.
    #[error("{name} must be a whole number, got {value}")]
    NotInteger { name: &'static str, value: f64 },
    /// A descriptor whose name MAVLink cannot carry.
    #[error("parameter name {name:?} is empty, longer than 16 or not upper-case ASCII")]
    BadName { name: &'static str },
    /// Two descriptors with one name.
    #[error("parameter {name} defined twice")]
    Duplicate { name: &'static str },
    /// A descriptor whose default is outside its own range.
    #[error("parameter {name}: default {default} outside [{min}, {max}]")]
    BadDefault { name: &'static str, default: f64, min: f64, max: f64 },
}

/// The vehicle's parameters: fixed descriptors (count and indices never change while
/// the vehicle runs, as the MAVLink parameter protocol requires) and current values.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamTable {
    descriptors: Vec<ParamDescriptor>,
    values: Vec<f64>,
}

impl ParamTable {
    /// Builds a table at its defaults, checking every descriptor.
    pub fn new(descriptors: Vec<ParamDescriptor>) -> Result<Self, ParamError> {
        for (i, d) in descriptors.iter().enumerate() {
            let name_ok = !d.name.is_empty()
                && d.name.len() <= PARAM_NAME_MAX
                && d.name.bytes().all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_');
            if !name_ok {
                return Err(ParamError::BadName { name: d.name });
            }
            if descriptors[..i].iter().any(|e| e.name == d.name) {
                return Err(ParamError::Duplicate { name: d.name });
            }
            if d.check(d.default).is_err() {
                return Err(ParamError::BadDefault { name: d.name, default: d.default, min: d.min, max: d.max });
            }
        }
        let values = descriptors.iter().map(|d| d.default).collect();
        Ok(ParamTable { descriptors, values })
    }

    /// The autopilot's parameters ([`default_params`]) at their defaults.
    pub fn with_defaults() -> Self {
        // The built-in list is checked by a unit test, so this cannot fail at run time.
        match Self::new(default_params()) {
            Ok(table) => table,
            Err(e) => unreachable!("built-in parameter list is invalid: {e}"),
        }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.descriptors.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.descriptors.is_empty()
    }

    /// Index of the parameter called `name` (exact, case-sensitive as MAVLink is).
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.descriptors.iter().position(|d| d.name == name)
    }

    /// Descriptor at `index`.
    pub fn descriptor(&self, index: usize) -> Option<&ParamDescriptor> {
        self.descriptors.get(index)
    }

    /// Current value at `index`.
    pub fn value(&self, index: usize) -> Option<f64> {
        self.values.get(index).copied()
    }

    /// Current value of `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.index_of(name).and_then(|i| self.value(i))
    }

    /// Descriptors and values in index order.
    pub fn iter(&self) -> impl Iterator<Item = (&ParamDescriptor, f64)> {
        self.descriptors.iter().zip(self.values.iter().copied())
    }

    /// Writes `value` at `index` if the descriptor accepts it; on error the old value
    /// stays. Returns the value now held.
    pub fn set(&mut self, index: usize, value: f64) -> Result<f64, ParamError> {
        let descriptor = self.descriptors.get(index).ok_or(ParamError::BadIndex { index })?;
        descriptor.check(value)?;
        self.values[index] = value;
        Ok(value)
    }

    /// The index of `name`, or why there is none (an old name says its new one).
    pub fn lookup(&self, name: &str) -> Result<usize, ParamError> {
        self.index_of(name).ok_or_else(|| match names::renamed(name) {
            Some(now) => ParamError::Renamed { name: name.to_owned(), now },
            None => ParamError::Unknown { name: name.to_owned() },
        })
    }

    /// Writes `value` to the parameter called `name`.
    pub fn set_by_name(&mut self, name: &str, value: f64) -> Result<f64, ParamError> {
        let index = self.lookup(name)?;
        self.set(index, value)
    }

    /// The setpoint limits: the airspeeds the parameters define, altitudes in
    /// `altitude_range_m` (m AMSL: [`VehicleTelemetry::altitude_range_m`]).
    pub fn setpoint_limits(&self, altitude_range_m: [f64; 2]) -> SetpointLimits {
        let [altitude_min_m, altitude_max_m] = altitude_range_m;
        SetpointLimits {
            altitude_min_m,
            altitude_max_m,
            airspeed_min_mps: self.get(names::AIRSPEED_MIN).unwrap_or(f64::NAN),
            airspeed_max_mps: self.get(names::AIRSPEED_MAX).unwrap_or(f64::NAN),
        }
    }
}

/// Names of the parameters other code refers to, so a typo is a compile error: the
/// autopilot's and the simulation's (SIM_), the vocabulary of the vehicle's boundary.
pub mod names {
    /// Morphing-ratio command (writing it commands xi).
    pub const MORPH_XI: &str = "MORPH_XI";
    /// Morph actuator rate limit, 1/s.
    pub const MORPH_RATE: &str = "MORPH_RATE";
    /// Servo channel whose DO_SET_SERVO PWM commands xi.
    pub const MORPH_SERVO_CH: &str = "MORPH_SERVO_CH";
    /// Controller choice (0 MPC, 1 RMPC, 2 tube, 3 LQR).
    pub const CTRL_TYPE: &str = "CTRL_TYPE";
    /// Where the controllers' state limits come from: 0 the aircraft, 1 the paper's box.
    pub const CTRL_LIMITS: &str = "CTRL_LIMITS";
    /// Alpha limit below the stall angle, deg.
    pub const CTRL_STALL_MRG: &str = "CTRL_STALL_MRG";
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
    /// Fence types, bits ([`crate::geofence::fence_type`]).
    pub const FENCE_TYPE: &str = "FENCE_TYPE";
    /// What a breach does ([`crate::geofence::fence_action`]).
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
    /// Accept MAV_CMD_INJECT_FAILURE (PX4's SYS_FAILURE_EN).
    pub const SIM_DIST_ENABLE: &str = "SIM_DIST_ENABLE";
    pub const SIM_DIST_FORCE: &str = "SIM_DIST_FORCE";
    pub const SIM_DIST_MOMENT: &str = "SIM_DIST_MOMENT";
    pub const SIM_DIST_PERIOD: &str = "SIM_DIST_PERIOD";
    pub const SIM_WIND_SPD: &str = "SIM_WIND_SPD";
    pub const SIM_WIND_DIR: &str = "SIM_WIND_DIR";
    pub const SIM_WIND_TURB: &str = "SIM_WIND_TURB";
    pub const SIM_SEED: &str = "SIM_SEED";
    pub const SIM_FAIL_EN: &str = "SIM_FAIL_EN";
    /// Elevator fault: 0 healthy, 1 stuck, 2 limited.
    pub const SIM_FLT_ELEV: &str = "SIM_FLT_ELEV";
    /// Travel fraction of a limited elevator.
    pub const SIM_FLT_ELEV_FR: &str = "SIM_FLT_ELEV_FR";
    /// Largest throttle the engine delivers (0: thrust lost, 1: healthy).
    pub const SIM_FLT_THR_MAX: &str = "SIM_FLT_THR_MAX";
    /// Morph actuator jammed (1).
    pub const SIM_FLT_MORPH: &str = "SIM_FLT_MORPH";
    /// QP solver forced to fail (1).
    pub const SIM_FLT_SOLVER: &str = "SIM_FLT_SOLVER";
    /// Airspeed sensor noise, m/s (1 sigma).
    pub const SIM_ARSPD_RND: &str = "SIM_ARSPD_RND";
    /// Angle-of-attack sensor noise, deg.
    pub const SIM_AOA_RND_DEG: &str = "SIM_AOA_RND_DEG";
    /// Pitch-attitude noise, deg.
    pub const SIM_ATT_RND_DEG: &str = "SIM_ATT_RND_DEG";
    /// Gyro (pitch-rate) noise, deg/s.
    pub const SIM_GYR_RND_DPS: &str = "SIM_GYR_RND_DPS";
    /// Barometric altitude noise, m.
    pub const SIM_BARO_RND: &str = "SIM_BARO_RND";
    /// Capacity of the propulsion battery, mAh (ArduPilot's battery-monitor name).
    pub const BATT_CAPACITY: &str = "BATT_CAPACITY";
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
    /// Every injected-fault parameter (SIM_FAIL_EN, the gate, is not a fault).
    pub const FAULTS: [&str; 10] = [
        SIM_FLT_ELEV,
        SIM_FLT_ELEV_FR,
        SIM_FLT_THR_MAX,
        SIM_FLT_MORPH,
        SIM_FLT_SOLVER,
        SIM_ARSPD_RND,
        SIM_AOA_RND_DEG,
        SIM_ATT_RND_DEG,
        SIM_GYR_RND_DPS,
        SIM_BARO_RND,
    ];
}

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
        p("CTRL_TS", Float, 0.1, 0.02, 2.0, "s", "Controller sample time", MorphsimOnly),
        p("CTRL_HORIZON", Int, 10.0, 1.0, 50.0, "", "Prediction horizon, steps", MorphsimOnly),
        p("CTRL_Q_V", Float, 10.0, 0.0, 1e6, "", "State weight on airspeed", MorphsimOnly),
        p("CTRL_Q_ALPHA", Float, 10.0, 0.0, 1e6, "", "State weight on angle of attack", MorphsimOnly),
        p("CTRL_Q_THETA", Float, 10.0, 0.0, 1e6, "", "State weight on pitch", MorphsimOnly),
        p("CTRL_Q_Q", Float, 10.0, 0.0, 1e6, "", "State weight on pitch rate", MorphsimOnly),
        p("CTRL_Q_H", Float, 10.0, 0.0, 1e6, "", "State weight on altitude", MorphsimOnly),
        p("CTRL_R_ELEV", Float, 1.0, 0.0, 1e6, "", "Input weight on elevator", MorphsimOnly),
        p("CTRL_R_THR", Float, 0.01, 0.0, 1e6, "", "Input weight on throttle", MorphsimOnly),
        p("RMPC_DELTA", Float, 3.0, 0.0, 1e3, "", "RMPC terminal-cost factor delta", MorphsimOnly),
        p(names::CTRL_LIMITS, Int, 0.0, 0.0, 1.0, "", "State limits: 0 from the aircraft (stall angle, envelope), 1 the paper's box", MorphsimOnly),
        p(names::CTRL_STALL_MRG, Float, crate::control::DEFAULT_STALL_MARGIN_DEG, 0.0, 10.0, "deg", "Alpha limit below the stall angle (CTRL_LIMITS = 0)", MorphsimOnly),
        p(names::CTRL_FB_MAX, Int, 20.0, 0.0, 10000.0, "", "Samples in a row without a QP solution before the switch to LQR (0: never)", MorphsimOnly),
        // Setpoint limits and rates.
        p(names::AIRSPEED_MIN, Int16, 25.0, 10.0, 80.0, "m/s", "Lowest airspeed demanded in the automatic modes", ArduPlane),
        p(names::AIRSPEED_MAX, Int16, 60.0, 10.0, 80.0, "m/s", "Highest airspeed demanded in the automatic modes", ArduPlane),
        p(names::AIRSPEED_CRUISE, Float, 40.0, 10.0, 80.0, "m/s", "Cruise airspeed: RTL's, the end of a takeoff's, a DO_CHANGE_SPEED of -2's; the other modes keep the target they have (ArduPlane's automatic modes all fly it)", ArduPlaneDiffers),
        p(names::STALL_MARGIN, Float, 1.02, 1.0, 2.0, "", "Airspeed targets at least this times stall", MorphsimOnly),
        p(names::STALL_PREVENTION, Int8, 1.0, 0.0, 1.0, "", "Stall protections: underspeed descent, engine-out glide, alpha limiter (0: off); ArduPlane's limits the bank at low airspeed", ArduPlaneDiffers),
        p(names::TECS_CLMB_MAX, Float, 2.5, 0.1, 20.0, "m/s", "Highest climb rate demanded (the altitude reference's rate limit)", ArduPlane),
        p(names::TECS_SINK_MAX, Float, 2.5, 0.1, 20.0, "m/s", "Highest descent rate demanded (the altitude reference's rate limit)", ArduPlane),
        p("ARSPD_RATE_MAX", Float, 0.3, 0.05, 5.0, "m/s/s", "Reference airspeed rate limit", MorphsimOnly),
        // Throttle: the controllers' input box, the takeoff's and FBWA's (MANUAL passes the stick through, as ArduPlane's).
        p(names::THR_MIN, Int8, 0.0, 0.0, 100.0, "%", "Lowest throttle in every mode but MANUAL (ArduPlane's negative values, reverse thrust, are not modelled)", ArduPlane),
        p(names::THR_MAX, Int8, 100.0, 0.0, 100.0, "%", "Highest throttle in every mode but MANUAL (also caps TKOFF_THR_MAX; its 0 is THR_MAX)", ArduPlane),
        // Lateral guidance and missions.
        p(names::ROLL_LIMIT_DEG, Float, 45.0, 5.0, 75.0, "deg", "Bank limit of the lateral guidance and FBWA (also capped by the stall margin)", ArduPlane),
        // Manual flying.
        p(names::PTCH_LIM_MAX_DEG, Float, 20.0, 0.0, 90.0, "deg", "FBWA's pitch at full back stick", ArduPlane),
        p(names::PTCH_LIM_MIN_DEG, Float, -25.0, -90.0, 0.0, "deg", "FBWA's pitch at full forward stick", ArduPlane),
        p(names::RC_OVERRIDE_TIME, Float, 3.0, -1.0, 120.0, "s", "RC override lifetime after the last one (0: overrides off, -1: no timeout)", ArduPlane),
        p(names::NAVL1_PERIOD, Float, 20.0, 1.0, 60.0, "s", "L1 guidance period", ArduPlane),
        p(names::NAVL1_DAMPING, Float, 0.75, 0.6, 1.0, "", "L1 guidance damping ratio", ArduPlane),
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
        // Failsafes (ArduPlane's GCS failsafe is a long failsafe: FS_LONG_TIMEOUT, FS_LONG_ACTN).
        p(names::FS_GCS_ENABL, Int8, 0.0, 0.0, 1.0, "", "GCS failsafe: 0 off, 1 on when the GCS heartbeat stops (ArduPlane's 2 RSSI and 3 AUTO-only are not modelled)", ArduPlane),
        p(names::FS_LONG_ACTN, Int8, 0.0, 0.0, 1.0, "", "Long failsafe action: 0 continue (every morphsim mode is an automatic one), 1 RTL (ArduPlane's 2 glide and 3 parachute are not modelled)", ArduPlane),
        p(names::FS_LONG_TIMEOUT, Float, 5.0, 1.0, 300.0, "s", "GCS heartbeat silence before the long failsafe", ArduPlane),
        p(names::SYSID_MYGCS, Int16, 255.0, 1.0, 255.0, "", "Ground station's system id: only its RC_CHANNELS_OVERRIDE and MANUAL_CONTROL are flown, only its heartbeats count for the failsafe", ArduPlane),
        p(names::SYSID_ENFORCE, Int16, 0.0, 0.0, 1.0, "", "1: messages from any other system id than SYSID_MYGCS are ignored (commands, parameters, missions, heartbeats)", ArduPlane),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_params_are_valid() {
        let table = ParamTable::new(default_params()).expect("valid");
        assert!(table.len() > 20);
        for name in [
            names::MORPH_XI,
            names::MORPH_RATE,
            names::MORPH_SERVO_CH,
            names::CTRL_TYPE,
            names::AIRSPEED_MIN,
            names::AIRSPEED_MAX,
            names::AIRSPEED_CRUISE,
            names::ROLL_LIMIT_DEG,
            names::NAVL1_PERIOD,
            names::NAVL1_DAMPING,
            names::WP_RADIUS,
            names::WP_LOITER_RAD,
        ] {
            assert!(table.index_of(name).is_some(), "{name}");
        }
        let limits = table.setpoint_limits([-400.0, 9000.0]);
        assert_eq!(
            limits,
            SetpointLimits { altitude_min_m: -400.0, altitude_max_m: 9000.0, airspeed_min_mps: 25.0, airspeed_max_mps: 60.0 }
        );
    }

    #[test]
    fn rejected_write_keeps_old_value() {
        let mut table = ParamTable::with_defaults();
        let i = table.index_of(names::MORPH_XI).expect("exists");
        assert_eq!(table.set(i, 0.5), Ok(0.5));
        assert!(matches!(table.set(i, 1.5), Err(ParamError::OutOfRange { .. })));
        assert!(matches!(table.set(i, f64::NAN), Err(ParamError::NonFinite { .. })));
        assert_eq!(table.value(i), Some(0.5));
        let c = table.index_of(names::CTRL_TYPE).expect("exists");
        assert!(matches!(table.set(c, 1.5), Err(ParamError::NotInteger { .. })));
        assert!(matches!(table.set_by_name("NOPE", 1.0), Err(ParamError::Unknown { .. })));
        let old = table.set_by_name("ARSPD_CRUISE", 40.0).unwrap_err().to_string();
        assert_eq!(old, "ARSPD_CRUISE is now AIRSPEED_CRUISE, as on ArduPlane 4.5");
        for (old, _) in names::RENAMED {
            assert!(matches!(table.lookup(old), Err(ParamError::Renamed { .. })), "{old}");
        }
        assert_eq!(table.set(999, 1.0), Err(ParamError::BadIndex { index: 999 }));
    }

    #[test]
    fn bad_descriptors_are_refused() {
        let mut d = default_params();
        d.push(d[0].clone());
        assert!(matches!(ParamTable::new(d), Err(ParamError::Duplicate { .. })));
        let mut d = default_params();
        d[0].name = "A_NAME_LONGER_THAN_16";
        assert!(matches!(ParamTable::new(d), Err(ParamError::BadName { .. })));
        let mut d = default_params();
        d[0].default = 99.0;
        assert!(matches!(ParamTable::new(d), Err(ParamError::BadDefault { .. })));
    }

    #[test]
    fn downrange_moves_along_heading() {
        let home = Home { heading_rad: 0.0, ..Home::default() };
        let (lat, lon) = home.position_at(1000.0);
        // 1 km north at 47.4 deg is 1000 m over the WGS-84 meridian radius 6 370 064 m.
        assert!((lat - home.lat_deg - 0.0089945).abs() < 1e-6);
        assert!((lon - home.lon_deg).abs() < 1e-12);
        let east = Home { heading_rad: std::f64::consts::FRAC_PI_2, ..home };
        let (lat, lon) = east.position_at(1000.0);
        // Due east is a great circle, which leaves the parallel toward the equator:
        // by d^2 tan(lat) / 2N = 8 cm (7.6e-7 deg) after 1 km at 47.4 deg.
        assert!(lat < home.lat_deg && (lat - home.lat_deg).abs() < 1e-6, "{lat}");
        assert!(lon > home.lon_deg);
    }
}
