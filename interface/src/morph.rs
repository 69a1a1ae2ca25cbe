//! Who chooses the span, and why the automatic schedule chose the one it flies to.

/// `MORPH_MODE`: the operator's command or the autopilot's schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MorphMode {
    /// xi is what MORPH_XI, DO_SET_ACTUATOR, DO_SET_SERVO or a mission item last commanded.
    #[default]
    Commanded,
    /// The autopilot chooses xi for the phase flown; morph commands are refused.
    Automatic,
}

impl MorphMode {
    /// The mode a `MORPH_MODE` value selects (0 or 1; the descriptor checks the range).
    pub fn from_param(value: f64) -> Self {
        if value == 1.0 {
            Self::Automatic
        } else {
            Self::Commanded
        }
    }
}

/// Why the schedule chose its target. The codes are the telemetry's (timeseries.csv
/// `morph_reason`), in this order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MorphReason {
    /// MORPH_MODE 0: the operator's command.
    #[default]
    Commanded,
    /// Least power at the airspeed and altitude flown (level flight, loiter).
    MinPower,
    /// Best rate of climb at the airspeed flown.
    Climb,
    /// The takeoff's climb-out: best angle of climb at the airspeed flown.
    ClimbOut,
    /// The bank the turn needs keeps the stall margin only on this span or longer.
    Turn,
    /// On the runway, or on the approach and landing: the lowest stall speed.
    SlowFlight,
    /// The engine has failed: the glide planner's shape.
    Glide,
    /// The span protects the aircraft: a stuck elevator's trim, a jammed actuator.
    Protection,
    /// The schedule's choice would cross a limit; xi holds.
    Held,
}

impl MorphReason {
    /// Every reason, in code order.
    pub const ALL: [MorphReason; 9] = [
        Self::Commanded,
        Self::MinPower,
        Self::Climb,
        Self::ClimbOut,
        Self::Turn,
        Self::SlowFlight,
        Self::Glide,
        Self::Protection,
        Self::Held,
    ];

    /// The reason's code in the telemetry.
    pub fn code(self) -> u8 {
        Self::ALL.iter().position(|r| *r == self).unwrap_or(0) as u8
    }

    /// A few words for a STATUSTEXT and the CSV.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Commanded => "commanded",
            Self::MinPower => "least power",
            Self::Climb => "best climb rate",
            Self::ClimbOut => "best climb angle",
            Self::Turn => "turn stall margin",
            Self::SlowFlight => "lowest stall speed",
            Self::Glide => "engine-out glide",
            Self::Protection => "protection",
            Self::Held => "held at a limit",
        }
    }
}

/// The morph as the telemetry reports it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MorphStatus {
    pub mode: MorphMode,
    /// The xi the schedule flies to (the command in MORPH_MODE 0).
    pub target_xi: f64,
    pub reason: MorphReason,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_follow_the_order() {
        for (i, r) in MorphReason::ALL.iter().enumerate() {
            assert_eq!(r.code() as usize, i);
        }
        assert_eq!(MorphMode::from_param(1.0), MorphMode::Automatic);
        assert_eq!(MorphMode::from_param(0.0), MorphMode::Commanded);
    }
}
