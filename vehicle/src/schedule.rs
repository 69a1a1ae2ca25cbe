//! A scenario's timetable ([`missions::Timetable`]) played by the vehicle at its
//! ticks: faults become parameter writes when they fall due, the input offsets are
//! added to whatever the pilot commands, and the morph ramps are the bare pilot's
//! xi command (the autopilot morphs on commands: a scenario that flies a mission
//! and also schedules the morph is refused when it is loaded).

use missions::{FaultSpec, Timetable};

/// The schedule's values at one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ScheduleNow {
    /// The morph command now.
    pub xi_command: f64,
    /// The target of the ramp under way (the command itself between ramps).
    pub xi_target: f64,
    /// That ramp's rate, 1/s (0 between ramps).
    pub xi_rate_per_s: f64,
    /// Added to the pilot's elevator command, rad.
    pub elevator_offset_rad: f64,
    /// Added to the pilot's throttle command, fraction.
    pub throttle_offset: f64,
}

/// The timetable and how far it has been played.
#[derive(Clone, Debug, Default)]
pub struct Schedule {
    table: Timetable,
    next_fault: usize,
}

impl Schedule {
    pub fn new(table: Timetable) -> Self {
        Self { table, next_fault: 0 }
    }

    /// The schedule's values at `time_s`.
    pub fn at(&self, time_s: f64) -> ScheduleNow {
        let (xi_target, xi_rate_per_s) = self.table.morph_ahead(time_s);
        let (elevator_offset_rad, throttle_offset) = self.table.input_offset(time_s);
        ScheduleNow { xi_command: self.table.xi_command(time_s), xi_target, xi_rate_per_s, elevator_offset_rad, throttle_offset }
    }

    /// The next fault that is due at `time_s`, with its index in the scenario's
    /// list (each once, in order).
    pub fn take_due_fault(&mut self, time_s: f64) -> Option<(usize, &FaultSpec)> {
        let spec = self.table.fault.get(self.next_fault).filter(|s| s.at_s <= time_s)?;
        self.next_fault += 1;
        Some((self.next_fault - 1, spec))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use missions::FaultKind;

    #[test]
    fn faults_fall_due_once_in_order() {
        let fault = |at_s| FaultSpec {
            at_s,
            kind: FaultKind::MorphJam,
            fraction: None,
            airspeed_mps: 0.0,
            alpha_deg: 0.0,
            theta_deg: 0.0,
            pitch_rate_dps: 0.0,
            altitude_m: 0.0,
        };
        let mut s = Schedule::new(Timetable { fault: vec![fault(1.0), fault(1.0), fault(2.0)], ..Timetable::default() });
        assert!(s.take_due_fault(0.5).is_none());
        assert_eq!(s.take_due_fault(1.0).map(|(i, _)| i), Some(0));
        assert_eq!(s.take_due_fault(1.0).map(|(i, _)| i), Some(1));
        assert!(s.take_due_fault(1.5).is_none());
        assert_eq!(s.take_due_fault(3.0).map(|(i, _)| i), Some(2));
        assert!(s.take_due_fault(9.0).is_none());
    }
}
