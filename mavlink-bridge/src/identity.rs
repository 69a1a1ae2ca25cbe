//! Who the vehicle says it is: HEARTBEAT type and autopilot, and the `custom_mode`
//! numbers of its flight modes.
//!
//! The mode numbers are ArduPlane's (`Mode::Number` in ArduPlane/mode.h, mirrored by
//! the `PlaneMode` enum of the ardupilotmega dialect): MANUAL 0, CIRCLE 1, STABILIZE 2,
//! TRAINING 3, ACRO 4, FBWA 5, FBWB 6, CRUISE 7, AUTOTUNE 8, AUTO 10, RTL 11, LOITER 12,
//! TAKEOFF 13, GUIDED 15, AUTOLAND 26. The vehicle flies MANUAL (on the ground), FBWB, CRUISE,
//! AUTO, RTL, LOITER, TAKEOFF, GUIDED and AUTOLAND. They are used under both identities, so a client that
//! switches modes by number sees one scheme.

use interface::FlightMode;
use mavlink::dialects::ardupilotmega::{MavAutopilot, MavModeFlag, PlaneMode};

/// The identity presented in HEARTBEAT and AUTOPILOT_VERSION.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Identity {
    /// ArduPilot Plane: clients (MAVProxy, MAVSDK, QGroundControl) use their ArduPilot
    /// code paths and mode names.
    #[default]
    ArdupilotPlane,
    /// A generic MAVLink autopilot (MAV_AUTOPILOT_GENERIC), same mode numbers.
    Generic,
}

impl Identity {
    /// HEARTBEAT.autopilot.
    pub fn autopilot(self) -> MavAutopilot {
        match self {
            Identity::ArdupilotPlane => MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            Identity::Generic => MavAutopilot::MAV_AUTOPILOT_GENERIC,
        }
    }
}

impl Identity {
    /// The name `--identity` takes.
    pub fn as_str(self) -> &'static str {
        match self {
            Identity::ArdupilotPlane => "ardupilot-plane",
            Identity::Generic => "generic",
        }
    }
}

impl std::fmt::Display for Identity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for Identity {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Identity::ArdupilotPlane, Identity::Generic]
            .into_iter()
            .find(|i| i.as_str() == s)
            .ok_or_else(|| format!("unknown identity {s:?} (ardupilot-plane or generic)"))
    }
}

/// The `custom_mode` number of `mode`.
pub fn custom_mode(mode: FlightMode) -> u32 {
    let m = match mode {
        FlightMode::Fbwb => PlaneMode::PLANE_MODE_FLY_BY_WIRE_B,
        FlightMode::Cruise => PlaneMode::PLANE_MODE_CRUISE,
        FlightMode::Guided => PlaneMode::PLANE_MODE_GUIDED,
        FlightMode::Loiter => PlaneMode::PLANE_MODE_LOITER,
        FlightMode::Rtl => PlaneMode::PLANE_MODE_RTL,
        FlightMode::Auto => PlaneMode::PLANE_MODE_AUTO,
        FlightMode::Manual => PlaneMode::PLANE_MODE_MANUAL,
        FlightMode::Stabilize => PlaneMode::PLANE_MODE_STABILIZE,
        FlightMode::Fbwa => PlaneMode::PLANE_MODE_FLY_BY_WIRE_A,
        FlightMode::Takeoff => PlaneMode::PLANE_MODE_TAKEOFF,
        FlightMode::Land => PlaneMode::PLANE_MODE_AUTOLAND,
    };
    m as u32
}

/// What a `custom_mode` number asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeRequest {
    /// A mode the vehicle has.
    Known(FlightMode),
    /// An ArduPlane mode the simulator does not fly (ACRO, CIRCLE, ...), by name.
    NotAvailable(&'static str),
    /// Not an ArduPlane mode number at all.
    Invalid,
}

/// Maps a `custom_mode` number to a flight mode.
pub fn mode_from_custom(custom: u32) -> ModeRequest {
    use PlaneMode as P;
    let Some(plane) = num_traits_from_u32(custom) else {
        return ModeRequest::Invalid;
    };
    let known = match plane {
        P::PLANE_MODE_FLY_BY_WIRE_B => FlightMode::Fbwb,
        P::PLANE_MODE_CRUISE => FlightMode::Cruise,
        P::PLANE_MODE_GUIDED => FlightMode::Guided,
        P::PLANE_MODE_LOITER => FlightMode::Loiter,
        P::PLANE_MODE_RTL => FlightMode::Rtl,
        P::PLANE_MODE_AUTO => FlightMode::Auto,
        P::PLANE_MODE_MANUAL => FlightMode::Manual,
        P::PLANE_MODE_STABILIZE => FlightMode::Stabilize,
        P::PLANE_MODE_FLY_BY_WIRE_A => FlightMode::Fbwa,
        P::PLANE_MODE_TAKEOFF => FlightMode::Takeoff,
        P::PLANE_MODE_AUTOLAND => FlightMode::Land,
        other => return ModeRequest::NotAvailable(plane_mode_name(other)),
    };
    ModeRequest::Known(known)
}

/// The dialect enum from a number, without pulling in `num-traits` as a dependency.
fn num_traits_from_u32(n: u32) -> Option<PlaneMode> {
    use PlaneMode as P;
    const ALL: [PlaneMode; 26] = [
        P::PLANE_MODE_MANUAL,
        P::PLANE_MODE_CIRCLE,
        P::PLANE_MODE_STABILIZE,
        P::PLANE_MODE_TRAINING,
        P::PLANE_MODE_ACRO,
        P::PLANE_MODE_FLY_BY_WIRE_A,
        P::PLANE_MODE_FLY_BY_WIRE_B,
        P::PLANE_MODE_CRUISE,
        P::PLANE_MODE_AUTOTUNE,
        P::PLANE_MODE_AUTO,
        P::PLANE_MODE_RTL,
        P::PLANE_MODE_LOITER,
        P::PLANE_MODE_TAKEOFF,
        P::PLANE_MODE_AVOID_ADSB,
        P::PLANE_MODE_GUIDED,
        P::PLANE_MODE_INITIALIZING,
        P::PLANE_MODE_QSTABILIZE,
        P::PLANE_MODE_QHOVER,
        P::PLANE_MODE_QLOITER,
        P::PLANE_MODE_QLAND,
        P::PLANE_MODE_QRTL,
        P::PLANE_MODE_QAUTOTUNE,
        P::PLANE_MODE_QACRO,
        P::PLANE_MODE_THERMAL,
        P::PLANE_MODE_LOITER_ALT_QLAND,
        P::PLANE_MODE_AUTOLAND,
    ];
    ALL.into_iter().find(|m| *m as u32 == n)
}

fn plane_mode_name(mode: PlaneMode) -> &'static str {
    use PlaneMode as P;
    match mode {
        P::PLANE_MODE_MANUAL => "MANUAL",
        P::PLANE_MODE_CIRCLE => "CIRCLE",
        P::PLANE_MODE_STABILIZE => "STABILIZE",
        P::PLANE_MODE_TRAINING => "TRAINING",
        P::PLANE_MODE_ACRO => "ACRO",
        P::PLANE_MODE_FLY_BY_WIRE_A => "FBWA",
        P::PLANE_MODE_AUTOTUNE => "AUTOTUNE",
        P::PLANE_MODE_TAKEOFF => "TAKEOFF",
        P::PLANE_MODE_THERMAL => "THERMAL",
        P::PLANE_MODE_AVOID_ADSB => "AVOID_ADSB",
        P::PLANE_MODE_INITIALIZING => "INITIALISING",
        P::PLANE_MODE_QSTABILIZE => "QSTABILIZE",
        P::PLANE_MODE_QHOVER => "QHOVER",
        P::PLANE_MODE_QLOITER => "QLOITER",
        P::PLANE_MODE_QLAND => "QLAND",
        P::PLANE_MODE_QRTL => "QRTL",
        P::PLANE_MODE_QAUTOTUNE => "QAUTOTUNE",
        P::PLANE_MODE_QACRO => "QACRO",
        P::PLANE_MODE_LOITER_ALT_QLAND => "LOITER_ALT_QLAND",
        P::PLANE_MODE_AUTOLAND => "AUTOLAND",
        // The modes flown have their own names (FlightMode::name).
        _ => "a flown mode",
    }
}

/// HEARTBEAT.base_mode: custom mode in use, plus the armed, stabilised, guided and auto
/// flags the mode implies (ArduPilot sets them the same way).
pub fn base_mode(mode: FlightMode, armed: bool) -> MavModeFlag {
    let mut flags = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
    if armed {
        flags |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    match mode {
        FlightMode::Guided => flags |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED,
        FlightMode::Auto | FlightMode::Rtl | FlightMode::Loiter | FlightMode::Takeoff | FlightMode::Land => {
            flags |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED | MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED;
        }
        // ArduPlane's MANUAL: base_mode 81 = custom, stabilise and manual input; the
        // sticks fly STABILIZE and FBWA too.
        FlightMode::Manual | FlightMode::Stabilize | FlightMode::Fbwa => flags |= MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
        FlightMode::Fbwb | FlightMode::Cruise => {}
    }
    flags
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ardupilot_numbers() {
        let expect = [
            (FlightMode::Fbwb, 6),
            (FlightMode::Cruise, 7),
            (FlightMode::Auto, 10),
            (FlightMode::Rtl, 11),
            (FlightMode::Loiter, 12),
            (FlightMode::Guided, 15),
        ];
        for (mode, n) in expect {
            assert_eq!(custom_mode(mode), n);
            assert_eq!(mode_from_custom(n), ModeRequest::Known(mode));
        }
        assert_eq!(mode_from_custom(0), ModeRequest::Known(FlightMode::Manual));
        assert_eq!(mode_from_custom(13), ModeRequest::Known(FlightMode::Takeoff));
        assert_eq!(mode_from_custom(26), ModeRequest::Known(FlightMode::Land));
        assert_eq!(base_mode(FlightMode::Manual, false).bits(), 81, "ArduPlane's MANUAL after boot");
        assert_eq!(mode_from_custom(2), ModeRequest::Known(FlightMode::Stabilize));
        assert_eq!(mode_from_custom(5), ModeRequest::Known(FlightMode::Fbwa));
        assert_eq!(custom_mode(FlightMode::Fbwa), 5);
        assert_eq!(custom_mode(FlightMode::Stabilize), 2);
        assert_eq!(base_mode(FlightMode::Fbwa, false).bits(), 81);
        assert_eq!(mode_from_custom(4), ModeRequest::NotAvailable("ACRO"));
        assert_eq!(mode_from_custom(9), ModeRequest::Invalid);
        assert_eq!(mode_from_custom(u32::MAX), ModeRequest::Invalid);
    }
}
