//! Actuators: elevator with travel and slew-rate limits, throttle with a
//! first-order lag and 0..100 % travel, the morph actuator that slews xi
//! toward its command at a bounded rate. Ailerons and rudder are servos of their
//! own ([`crate::rigid_body::SurfaceActuators`]), moved by the same command.
//!
//! Injected faults ([`ActuatorFaults`]) act here, where a real failure would:
//! between the command and the surface. A stuck elevator keeps the deflection it
//! had when it stuck; a limited one reaches only a fraction of its travel either
//! side of zero; a throttle cap limits what the engine delivers (0: thrust lost;
//! the lag still applies, so thrust spools down over the time constant); a
//! jammed morph actuator holds xi. The plant knows nothing of who commands it.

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
    /// Aileron, rad (positive rolls right: right aileron up).
    pub aileron: f64,
    /// Rudder, rad (positive yaws the nose left: trailing edge left).
    pub rudder: f64,
}

/// Actuator positions.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Actuators {
    pub controls: Controls,
    /// Current morphing ratio.
    pub xi: f64,
}

/// How the elevator is failing.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ElevatorFault {
    #[default]
    Healthy,
    /// Holds the deflection it had when the fault began, whatever is commanded.
    Stuck,
    /// Reaches only `fraction` (0..1) of its travel either side of zero.
    Limited { fraction: f64 },
}

/// Faults injected into the actuators (by the simulator, not known to the autopilot).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorFaults {
    pub elevator: ElevatorFault,
    /// Largest throttle the engine delivers, fraction 0..1: 1 healthy, 0 thrust lost.
    pub throttle_max: f64,
    /// The morph actuator holds xi where it is.
    pub morph_jammed: bool,
}

impl Default for ActuatorFaults {
    fn default() -> Self {
        Self { elevator: ElevatorFault::Healthy, throttle_max: 1.0, morph_jammed: false }
    }
}

impl ActuatorFaults {
    /// True when no fault is active.
    pub fn is_healthy(&self) -> bool {
        *self == Self::default()
    }
}

/// Moves `from` toward `to` by at most `max_step`.
fn slew(from: f64, to: f64, max_step: f64) -> f64 {
    from + (to - from).clamp(-max_step, max_step)
}

impl Actuators {
    /// Advances the actuators by `dt` (s) under `faults`. Non-finite commands
    /// (and non-finite fault values) hold the last position rather than poison the state.
    pub fn step(&mut self, aircraft: &Aircraft, cmd: &ActuatorCommand, faults: &ActuatorFaults, dt: f64) {
        let lim = &aircraft.actuators;
        let (lo, hi) = match faults.elevator {
            ElevatorFault::Healthy => (aircraft.elevator_min(), aircraft.elevator_max()),
            ElevatorFault::Stuck => (self.controls.elevator, self.controls.elevator),
            ElevatorFault::Limited { fraction } => {
                let f = if fraction.is_finite() { fraction.clamp(0.0, 1.0) } else { 0.0 };
                (f * aircraft.elevator_min(), f * aircraft.elevator_max())
            }
        };
        if cmd.elevator.is_finite() {
            let target = cmd.elevator.clamp(lo, hi);
            self.controls.elevator = slew(self.controls.elevator, target, lim.elevator_rate_max_dps.to_radians() * dt);
        }
        if cmd.throttle.is_finite() {
            let cap = if faults.throttle_max.is_finite() { faults.throttle_max.clamp(0.0, 1.0) } else { 0.0 };
            let target = cmd.throttle.clamp(0.0, cap);
            // Exact discretisation of the first-order lag over dt.
            let blend = 1.0 - (-dt / lim.throttle_time_constant_s).exp();
            self.controls.throttle += (target - self.controls.throttle) * blend;
        }
        if cmd.xi.is_finite() && !faults.morph_jammed {
            self.xi = slew(self.xi, cmd.xi.clamp(0.0, 1.0), lim.morph_rate_max_per_s * dt);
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
        let cmd = ActuatorCommand { elevator: 1.0, throttle: 2.0, xi: 5.0, ..Default::default() };
        act.step(&a, &cmd, &ActuatorFaults::default(), 0.01);
        assert!((act.controls.elevator - 0.6f64.to_radians()).abs() < 1e-12, "60 deg/s for 10 ms");
        assert!((act.xi - 0.01 / 30.0).abs() < 1e-12);
        for _ in 0..10_000 {
            act.step(&a, &cmd, &ActuatorFaults::default(), 0.01);
        }
        assert!((act.controls.elevator - 40f64.to_radians()).abs() < 1e-12);
        assert!((act.controls.throttle - 1.0).abs() < 1e-9 && act.controls.throttle <= 1.0);
        assert_eq!(act.xi, 1.0);
        let before = act;
        let nan = ActuatorCommand { elevator: f64::NAN, throttle: f64::INFINITY, xi: f64::NAN, ..Default::default() };
        act.step(&a, &nan, &ActuatorFaults::default(), 0.01);
        assert_eq!(act, before);
    }

    #[test]
    fn morph_takes_thirty_seconds() {
        let a = Aircraft::default_aircraft();
        let mut act = Actuators::default();
        let cmd = ActuatorCommand { xi: 1.0, ..Default::default() };
        for _ in 0..2999 {
            act.step(&a, &cmd, &ActuatorFaults::default(), 0.01);
        }
        assert!(act.xi < 1.0);
        act.step(&a, &cmd, &ActuatorFaults::default(), 0.01);
        assert!((act.xi - 1.0).abs() < 1e-9);
    }

    #[test]
    fn faults_act_between_command_and_surface() {
        let a = Aircraft::default_aircraft();
        let cmd = ActuatorCommand { elevator: -0.5, throttle: 1.0, xi: 1.0, ..Default::default() };
        let start = Actuators { controls: Controls { elevator: 0.05, throttle: 0.6 }, xi: 0.3 };
        let stuck = ActuatorFaults { elevator: ElevatorFault::Stuck, throttle_max: 0.0, morph_jammed: true };
        let mut act = start;
        for _ in 0..1000 {
            act.step(&a, &cmd, &stuck, 0.01);
        }
        assert_eq!(act.controls.elevator, 0.05, "stuck where it was");
        assert_eq!(act.xi, 0.3, "jammed");
        assert!(act.controls.throttle < 1e-12, "thrust lost: {}", act.controls.throttle);
        let limited =
            ActuatorFaults { elevator: ElevatorFault::Limited { fraction: 0.25 }, throttle_max: 0.5, ..Default::default() };
        let mut act = start;
        for _ in 0..3000 {
            act.step(&a, &cmd, &limited, 0.01);
        }
        assert!((act.controls.elevator - 0.25 * a.elevator_min()).abs() < 1e-12, "a quarter of the travel");
        assert!((act.controls.throttle - 0.5).abs() < 1e-9, "capped: spools down to the cap");
        assert!((act.xi - 1.0).abs() < 1e-12, "the morph is healthy");
        let nonsense = ActuatorFaults {
            elevator: ElevatorFault::Limited { fraction: f64::NAN },
            throttle_max: f64::NAN,
            ..Default::default()
        };
        act.step(&a, &cmd, &nonsense, 0.01);
        assert!(act.controls.elevator.is_finite() && act.controls.throttle.is_finite());
    }
}
