//! A scenario's timed tables, the part of a scenario that acts during the flight:
//! morph ramps, open-loop input offsets and faults, evaluated against simulation
//! time. The vehicle plays them at their ticks, whoever drives it.

use crate::scenario::{FaultSpec, InputOffset, MorphRamp, Scenario};

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timetable {
    /// The xi command before the first ramp.
    pub initial_xi: f64,
    /// In time order, as a validated scenario holds them.
    pub morph: Vec<MorphRamp>,
    pub input_offset: Vec<InputOffset>,
    /// In time order, as a validated scenario holds them.
    pub fault: Vec<FaultSpec>,
}

impl Timetable {
    pub fn of(scenario: &Scenario) -> Self {
        Self {
            initial_xi: scenario.initial.xi,
            morph: scenario.morph.clone(),
            input_offset: scenario.input_offset.clone(),
            fault: scenario.fault.clone(),
        }
    }

    /// Whether the scenario commands the morph itself.
    pub fn commands_morph(&self) -> bool {
        !self.morph.is_empty()
    }

    /// The xi command at time t (s).
    pub fn xi_command(&self, t: f64) -> f64 {
        let mut xi = self.initial_xi;
        for m in &self.morph {
            if t < m.start_s {
                break;
            }
            xi = if t >= m.end_s || m.end_s == m.start_s {
                m.xi
            } else {
                xi + (m.xi - xi) * (t - m.start_s) / (m.end_s - m.start_s)
            };
        }
        xi
    }

    /// What a controller may know of the morph at time t: the target of the
    /// ramp in progress (or the current command) and the ramp's rate, 1/s.
    pub fn morph_ahead(&self, t: f64) -> (f64, f64) {
        let mut from = self.initial_xi;
        for m in &self.morph {
            if t < m.start_s {
                break;
            }
            if t < m.end_s {
                return (m.xi, (m.xi - from).abs() / (m.end_s - m.start_s));
            }
            from = m.xi;
        }
        (self.xi_command(t), 0.0)
    }

    /// The open-loop offsets at time t: (elevator rad, throttle fraction).
    pub fn input_offset(&self, t: f64) -> (f64, f64) {
        self.input_offset
            .iter()
            .filter(|o| t >= o.start_s && t < o.end_s)
            .fold((0.0, 0.0), |(e, th), o| (e + o.elevator_deg.to_radians(), th + o.throttle_pct / 100.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramps_are_piecewise_linear_and_offsets_add() {
        let t = Timetable {
            initial_xi: 0.0,
            morph: vec![MorphRamp { start_s: 10.0, end_s: 40.0, xi: 1.0 }],
            input_offset: vec![
                InputOffset { start_s: 1.0, end_s: 3.0, elevator_deg: 1.0, throttle_pct: 10.0 },
                InputOffset { start_s: 2.0, end_s: 4.0, elevator_deg: 1.0, throttle_pct: 0.0 },
            ],
            fault: Vec::new(),
        };
        assert_eq!(t.xi_command(5.0), 0.0);
        assert!((t.xi_command(25.0) - 0.5).abs() < 1e-12);
        assert_eq!(t.xi_command(50.0), 1.0);
        assert_eq!(t.morph_ahead(25.0), (1.0, 1.0 / 30.0));
        assert_eq!(t.morph_ahead(50.0), (1.0, 0.0));
        let (de, dth) = t.input_offset(2.5);
        assert!((de - 2f64.to_radians()).abs() < 1e-15 && (dth - 0.1).abs() < 1e-15);
        assert_eq!(t.input_offset(4.0), (0.0, 0.0));
    }
}
