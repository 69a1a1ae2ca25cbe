//! Flight modes and the landed state.

use std::fmt;

/// Flight modes of the simulated autopilot. A closed set; the bridge maps each to the
/// ArduPlane `custom_mode` number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlightMode {
    /// Hold the current altitude and airspeed (ArduPlane FBWB); the air-start mode.
    Fbwb,
    /// Hold altitude and airspeed like FBWB (ArduPlane CRUISE).
    Cruise,
    /// Fly to the commanded point ([`crate::VehicleCommand::FlyTo`]) and circle it; entered
    /// without one, circle the point of entry at the altitude of entry (as ArduPlane).
    /// Altitude, airspeed and xi commands are taken.
    Guided,
    /// Circle the point where the mode was entered (`WP_LOITER_RAD`, clockwise) at the altitude of entry.
    Loiter,
    /// Fly home at the current altitude and `AIRSPEED_CRUISE`, then circle home.
    Rtl,
    /// Fly the loaded mission; at its end circle where it ended, or RTL
    /// ([`crate::MissionEnd`]).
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
