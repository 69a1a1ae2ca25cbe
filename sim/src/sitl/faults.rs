//! What the fault parameters ask for, layer by layer: the actuators' model, the
//! sensors between truth and observation, and the solver of whatever flies.

use crate::actuators::{ActuatorFaults, ElevatorFault};
use crate::sensors::SensorNoise;

/// The injected faults the SIM_FLT_* and SIM_*_RND parameters describe.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct InjectedFaults {
    pub actuators: ActuatorFaults,
    pub noise: SensorNoise,
    /// Every QP solve reports failure (for the caller's controller: the world has none).
    pub solver: bool,
}

impl InjectedFaults {
    pub fn is_healthy(&self) -> bool {
        self.actuators.is_healthy() && self.noise.is_zero() && !self.solver
    }

    /// A short list for the operator ("none" when healthy).
    pub fn describe(&self) -> String {
        let a = &self.actuators;
        let mut parts = Vec::new();
        match a.elevator {
            ElevatorFault::Healthy => {}
            ElevatorFault::Stuck => parts.push("elev stuck".to_owned()),
            ElevatorFault::Limited { fraction } => parts.push(format!("elev {:.0}%", 100.0 * fraction)),
        }
        if a.throttle_max < 1.0 {
            parts.push(format!("thr max {:.0}%", 100.0 * a.throttle_max));
        }
        if a.morph_jammed {
            parts.push("morph jam".into());
        }
        if self.solver {
            parts.push("solver".into());
        }
        if !self.noise.is_zero() {
            parts.push("noise".into());
        }
        if parts.is_empty() {
            "none".into()
        } else {
            parts.join(", ")
        }
    }
}
