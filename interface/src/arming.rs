//! The vehicle's own arming checks (ArduPlane's `AP_Arming_Plane` ones it flies), as
//! plain data: the autopilot runs them, telemetry carries the first that fails, and
//! the bridge words it as ArduPlane does after "Arm: " or "PreArm: ".

use crate::fence::FenceNames;

/// A failed arming check. `Display` gives ArduPlane's reason, without its prefix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArmingCheck {
    /// The battery monitor's check (`AP_BattMonitor::arming_checks`), its reason.
    Battery(&'static str),
    /// An enabled fence whose `FENCE_ALT_MAX` is below its `FENCE_ALT_MIN`.
    FenceAltitudes,
    /// Outside the enabled fences of these `FENCE_TYPE` bits.
    FenceBreach { fences: u8 },
    /// A DO_LAND_START in the mission while `RTL_AUTOLAND` is 0: an RTL would not fly it.
    LandStartWithoutAutoland,
    /// The mission is in its landing sequence (a NAV_LAND or DO_LAND_START started
    /// and no takeoff since) and its current item is not a takeoff: arming would
    /// go on landing.
    InLandingSequence,
}

impl std::fmt::Display for ArmingCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ArmingCheck::Battery(why) => f.write_str(why),
            ArmingCheck::FenceAltitudes => f.write_str("FENCE_ALT_MAX < FENCE_ALT_MIN"),
            ArmingCheck::FenceBreach { fences } => write!(f, "Vehicle breaching {}", FenceNames(*fences)),
            ArmingCheck::LandStartWithoutAutoland => f.write_str("DO_LAND_START set and RTL_AUTOLAND disabled"),
            ArmingCheck::InLandingSequence => f.write_str("In landing sequence"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fence::fence_type;

    #[test]
    fn reasons_are_arduplanes() {
        assert_eq!(ArmingCheck::LandStartWithoutAutoland.to_string(), "DO_LAND_START set and RTL_AUTOLAND disabled");
        assert_eq!(ArmingCheck::InLandingSequence.to_string(), "In landing sequence");
        assert_eq!(ArmingCheck::FenceBreach { fences: fence_type::POLYGON }.to_string(), "Vehicle breaching Polygon fence");
        assert_eq!(
            ArmingCheck::Battery("Battery 1 below minimum arming voltage").to_string(),
            "Battery 1 below minimum arming voltage"
        );
    }
}
