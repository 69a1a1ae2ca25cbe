//! ArduPilot's fence type bits and actions, shared by the fence, the parameters and telemetry.

/// `FENCE_TYPE` bits (ArduPilot's `AC_FENCE_TYPE_*`).
pub mod fence_type {
    pub const ALT_MAX: u8 = 1;
    pub const CIRCLE: u8 = 2;
    pub const POLYGON: u8 = 4;
    pub const ALT_MIN: u8 = 8;
    pub const ALL: u8 = ALT_MAX | CIRCLE | POLYGON | ALT_MIN;
}

/// `FENCE_ACTION` values ArduPlane has and morphsim flies.
pub mod fence_action {
    /// Report the breach, do nothing.
    pub const REPORT_ONLY: u8 = 0;
    /// Switch to RTL (ArduPlane's default).
    pub const RTL: u8 = 1;
    /// Switch to GUIDED and fly to the fence's return point.
    pub const GUIDED: u8 = 6;
    /// Every value accepted.
    pub const VALUES: [u8; 3] = [REPORT_ONLY, RTL, GUIDED];
}

/// The fences of some `FENCE_TYPE` bits named as ArduPilot's `get_fence_names` words
/// them: "Polygon fence", "Max Alt and Polygon fences" (nothing for none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FenceNames(pub u8);

impl std::fmt::Display for FenceNames {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const NAMES: [&str; 4] = ["Max Alt", "Circle", "Polygon", "Min Alt"];
        let count = (0..4).filter(|i| self.0 & (1 << i) != 0).count();
        if count == 0 {
            return Ok(());
        }
        for (k, i) in (0..4).filter(|i| self.0 & (1 << i) != 0).enumerate() {
            let sep = match (k, count - k) {
                (0, _) => "",
                (_, 1) => " and ",
                _ => ", ",
            };
            write!(f, "{sep}{}", NAMES[i])?;
        }
        write!(f, " fence{}", if count > 1 { "s" } else { "" })
    }
}
