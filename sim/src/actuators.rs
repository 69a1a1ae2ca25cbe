//! Actuators: elevator with travel and slew-rate limits, throttle with a
//! first-order lag and 0..100 % travel, the morph actuator that slews xi
//! toward its command at a bounded rate, and the bank command, saturated at
//! the bank limit (the bank angle follows it through the roll loop, a state
//! of the plant: [`crate::lateral::bank_rate`]).

use crate::aircraft::Aircraft;
use crate::dynamics::Controls;

/// What the autopilot asks of the actuators.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ActuatorCommand {
    /// Elevator, rad.
    pub elevator: f64,
    /// Throttle, fraction 0..1.
    pub throttle: f64,
    /// Morphing-ratio command, 0..1.
    pub xi: f64,
    /// Bank-angle command, rad (positive right wing down).
    pub bank: f64,
}

/// Actuator positions.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Actuators {
    pub controls: Controls,
    /// Current morphing ratio.
    pub xi: f64,
    /// Bank command the roll loop follows, rad, inside the bank limit.
    pub bank_command: f64,
}

/// Moves `from` toward `to` by at most `max_step`.
fn slew(from: f64, to: f64, max_step: f64) -> f64 {
    from + (to - from).clamp(-max_step, max_step)
}

impl Actuators {
    /// Advances the actuators by `dt` (s). Non-finite commands hold the last
    /// position rather than poison the state.
    pub fn step(&mut self, aircraft: &Aircraft, cmd: &ActuatorCommand, dt: f64) {
        let lim = &aircraft.actuators;
        if cmd.elevator.is_finite() {
            let target = cmd.elevator.clamp(aircraft.elevator_min(), aircraft.elevator_max());
            self.controls.elevator = slew(self.controls.elevator, target, lim.elevator_rate_max_dps.to_radians() * dt);
        }
        if cmd.throttle.is_finite() {
            let target = cmd.throttle.clamp(0.0, 1.0);
            // Exact discretisation of the first-order lag over dt.
            let blend = 1.0 - (-dt / lim.throttle_time_constant_s).exp();
            self.controls.throttle += (target - self.controls.throttle) * blend;
        }
        if cmd.xi.is_finite() {
            self.xi = slew(self.xi, cmd.xi.clamp(0.0, 1.0), lim.morph_rate_max_per_s * dt);
        }
        if cmd.bank.is_finite() {
            let max = aircraft.bank_max();
            self.bank_command = cmd.bank.clamp(-max, max);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_hold() {
        let a = Aircraft::default_aircraft();
        let mut act = Actuators::default();
        let cmd = ActuatorCommand { elevator: 1.0, throttle: 2.0, xi: 5.0, bank: 2.0 };
        act.step(&a, &cmd, 0.01);
        assert!((act.controls.elevator - 0.6f64.to_radians()).abs() < 1e-12, "60 deg/s for 10 ms");
        assert!((act.xi - 0.01 / 30.0).abs() < 1e-12);
        for _ in 0..10_000 {
            act.step(&a, &cmd, 0.01);
        }
        assert!((act.controls.elevator - 40f64.to_radians()).abs() < 1e-12);
        assert!((act.controls.throttle - 1.0).abs() < 1e-9 && act.controls.throttle <= 1.0);
        assert_eq!(act.xi, 1.0);
        assert_eq!(act.bank_command, a.bank_max(), "the bank command saturates at the limit");
        let before = act;
        act.step(&a, &ActuatorCommand { elevator: f64::NAN, throttle: f64::INFINITY, xi: f64::NAN, bank: f64::NAN }, 0.01);
        assert_eq!(act, before);
    }

    #[test]
    fn morph_takes_thirty_seconds() {
        let a = Aircraft::default_aircraft();
        let mut act = Actuators::default();
        let cmd = ActuatorCommand { xi: 1.0, ..Default::default() };
        for _ in 0..2999 {
            act.step(&a, &cmd, 0.01);
        }
        assert!(act.xi < 1.0);
        act.step(&a, &cmd, 0.01);
        assert!((act.xi - 1.0).abs() < 1e-9);
    }
}
