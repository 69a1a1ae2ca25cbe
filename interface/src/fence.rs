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
