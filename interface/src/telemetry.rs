//! What the vehicle reports after every step.

use sim::lateral::LocalTangentPlane;

use crate::rc::Sticks;
use crate::{ControllerKind, FlightMode, GuidedPoint, LandedState, MorphStatus};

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
    /// Who chooses xi, the schedule's target and why (NAMED_VALUE_FLOAT `MORPH_TGT`).
    pub morph: MorphStatus,
    /// Elevator deflection, rad.
    pub elevator_rad: f64,
    /// Throttle in [0, 1].
    pub throttle: f64,
    /// Aileron and rudder as fractions of their travel, -1..1 (positive: roll
    /// right; the rudder positive nose right, as ArduPlane's servo outputs).
    pub aileron: f64,
    pub rudder: f64,
    /// The sticks flown from (centred and idle without live input).
    pub sticks: Sticks,
    /// Some flight axis (roll, pitch, throttle) has live stick input.
    pub sticks_live: bool,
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
    /// The battery failsafe the monitor has reached (BATTERY_STATUS charge_state).
    pub battery_failsafe: BatteryFailsafe,
    /// The steady wind: the air's velocity over the ground, north and east, m/s.
    pub wind_ne_mps: (f64, f64),
    /// The geofence.
    pub fence: FenceStatus,
    /// The vehicle's arming check that failed at its last run (None: armable, or armed).
    pub arming_check: Option<crate::ArmingCheck>,
    /// The inertial sensors: body rates p, q, r and specific force (RAW_IMU, SCALED_IMU).
    pub imu: sim::imu::ImuReading,
    /// Sideslip, rad (positive: the air from the right).
    pub sideslip_rad: f64,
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
        let level = VehicleTelemetry {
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
            morph: MorphStatus::default(),
            elevator_rad: -0.2687,
            throttle: 0.55,
            aileron: 0.0,
            rudder: 0.0,
            sticks: Sticks::default(),
            sticks_live: false,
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
            battery_failsafe: BatteryFailsafe::None,
            wind_ne_mps: (0.0, 0.0),
            fence: FenceStatus::default(),
            arming_check: None,
            imu: sim::imu::ImuReading::default(),
            sideslip_rad: 0.0,
        };
        // Steady straight flight: the accelerometer reads gravity's reaction.
        VehicleTelemetry { imu: sim::imu::ImuReading::unaccelerated(level.roll_rad, level.theta_rad), ..level }
    }
}

/// The battery monitor's failsafe level, which only rises (ArduPilot's order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum BatteryFailsafe {
    #[default]
    None,
    /// Below a low threshold (BATT_LOW_VOLT, BATT_LOW_MAH).
    Low,
    /// Below a critical threshold (BATT_CRT_VOLT, BATT_CRT_MAH).
    Critical,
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
