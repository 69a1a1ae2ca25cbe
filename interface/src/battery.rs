//! What the battery monitor measures, from `BATT_MONITOR` (ArduPilot's
//! `AP_BattMonitor::Type`): read by the autopilot's monitor and by the bridge, which
//! sends battery fields only for what is measured.

/// What kind of sensing the battery monitor has (`BATT_MONITOR`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MonitorKind {
    /// No monitor (0; 1 and 2, which ArduPilot no longer has, read the same): nothing
    /// read, no failsafe, no BATTERY_STATUS.
    Off,
    /// Voltage only (3): the capacity checks need the current.
    Voltage,
    /// Voltage and current (4).
    VoltageAndCurrent,
}

impl MonitorKind {
    /// The kind a `BATT_MONITOR` value selects.
    pub fn from_param(value: f64) -> Self {
        match value.round() as i64 {
            3 => Self::Voltage,
            4 => Self::VoltageAndCurrent,
            _ => Self::Off,
        }
    }

    /// The monitor measures the current (and so the charge used and left).
    pub fn measures_current(self) -> bool {
        self == Self::VoltageAndCurrent
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arduplane_values() {
        assert_eq!(MonitorKind::from_param(0.0), MonitorKind::Off);
        assert_eq!(MonitorKind::from_param(1.0), MonitorKind::Off);
        assert_eq!(MonitorKind::from_param(3.0), MonitorKind::Voltage);
        assert_eq!(MonitorKind::from_param(4.0), MonitorKind::VoltageAndCurrent);
        assert_eq!(MonitorKind::from_param(f64::NAN), MonitorKind::Off);
    }
}
