//! Injected faults, one way in: parameters. A ground station writes the
//! SIM_FLT_* and SIM_*_RND parameters (directly, or through
//! MAV_CMD_INJECT_FAILURE, which the bridge turns into the same writes when
//! `SIM_FAIL_EN` is 1); a scenario's `[[fault]]` entries become the same
//! writes at their time. [`from_params`] then says what each layer applies:
//! the world's actuator model ([`ActuatorFaults`]), its sensor layer between
//! truth and observation ([`SensorNoise`]), and the solver of whatever flies.

use autopilot::vehicle::{names, ParamError, ParamTable};
use missions::{FaultKind, FaultSpec};
use sim::sensors::SensorError;
use sim::{ActuatorFaults, ElevatorFault, SensorNoise, World};

/// What the fault parameters ask for.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct InjectedFaults {
    pub actuators: ActuatorFaults,
    pub noise: SensorNoise,
    /// Every QP solve reports failure.
    pub solver: bool,
}

impl InjectedFaults {
    /// Puts the actuator faults and sensor noise into the world (the solver
    /// fault is for the caller's controller).
    pub fn apply_to(&self, world: &mut World) -> Result<(), SensorError> {
        world.set_actuator_faults(self.actuators);
        world.set_sensor_noise(self.noise)
    }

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

/// The faults the parameters describe (a missing parameter is healthy).
pub fn from_params(params: &ParamTable) -> InjectedFaults {
    let get = |name: &str, healthy: f64| params.get(name).unwrap_or(healthy);
    let elevator = match get(names::SIM_FLT_ELEV, 0.0) as u8 {
        1 => ElevatorFault::Stuck,
        2 => ElevatorFault::Limited { fraction: get(names::SIM_FLT_ELEV_FR, 1.0) },
        _ => ElevatorFault::Healthy,
    };
    InjectedFaults {
        actuators: ActuatorFaults {
            elevator,
            throttle_max: get(names::SIM_FLT_THR_MAX, 1.0),
            morph_jammed: get(names::SIM_FLT_MORPH, 0.0) >= 1.0,
        },
        noise: SensorNoise {
            airspeed_mps: get(names::SIM_ARSPD_RND, 0.0),
            alpha_rad: get(names::SIM_AOA_RND_DEG, 0.0).to_radians(),
            theta_rad: get(names::SIM_ATT_RND_DEG, 0.0).to_radians(),
            pitch_rate_radps: get(names::SIM_GYR_RND_DPS, 0.0).to_radians(),
            altitude_m: get(names::SIM_BARO_RND, 0.0),
        },
        solver: get(names::SIM_FLT_SOLVER, 0.0) >= 1.0,
    }
}

/// The parameter writes a scheduled fault stands for, in order.
pub fn param_writes(spec: &FaultSpec, params: &ParamTable) -> Vec<(&'static str, f64)> {
    match spec.kind {
        FaultKind::ElevatorStuck => vec![(names::SIM_FLT_ELEV, 1.0)],
        FaultKind::ElevatorLimited => {
            vec![(names::SIM_FLT_ELEV_FR, spec.fraction.unwrap_or(1.0)), (names::SIM_FLT_ELEV, 2.0)]
        }
        FaultKind::ThrottleLoss => vec![(names::SIM_FLT_THR_MAX, spec.fraction.unwrap_or(0.0))],
        FaultKind::MorphJam => vec![(names::SIM_FLT_MORPH, 1.0)],
        FaultKind::SolverFailure => vec![(names::SIM_FLT_SOLVER, 1.0)],
        FaultKind::SensorNoise => vec![
            (names::SIM_ARSPD_RND, spec.airspeed_mps),
            (names::SIM_AOA_RND_DEG, spec.alpha_deg),
            (names::SIM_ATT_RND_DEG, spec.theta_deg),
            (names::SIM_GYR_RND_DPS, spec.pitch_rate_dps),
            (names::SIM_BARO_RND, spec.altitude_m),
        ],
        FaultKind::Clear => names::FAULTS
            .iter()
            .filter_map(|n| params.index_of(n).and_then(|i| params.descriptor(i)).map(|d| (d.name, d.default)))
            .collect(),
    }
}

/// Writes a scheduled fault into `params` (all or nothing).
pub fn apply(spec: &FaultSpec, params: &mut ParamTable) -> Result<(), ParamError> {
    let mut trial = params.clone();
    for (name, value) in param_writes(spec, params) {
        trial.set_by_name(name, value)?;
    }
    *params = trial;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(kind: FaultKind, fraction: Option<f64>) -> FaultSpec {
        FaultSpec {
            at_s: 0.0,
            kind,
            fraction,
            airspeed_mps: 0.0,
            alpha_deg: 0.0,
            theta_deg: 0.0,
            pitch_rate_dps: 0.0,
            altitude_m: 0.0,
        }
    }

    #[test]
    fn defaults_are_healthy_and_each_fault_maps() {
        let mut p = crate::sim_params::table();
        assert!(from_params(&p).is_healthy());
        apply(&spec(FaultKind::ElevatorLimited, Some(0.3)), &mut p).unwrap();
        assert_eq!(from_params(&p).actuators.elevator, ElevatorFault::Limited { fraction: 0.3 });
        apply(&spec(FaultKind::ElevatorStuck, None), &mut p).unwrap();
        apply(&spec(FaultKind::ThrottleLoss, None), &mut p).unwrap();
        apply(&spec(FaultKind::MorphJam, None), &mut p).unwrap();
        apply(&spec(FaultKind::SolverFailure, None), &mut p).unwrap();
        apply(&FaultSpec { theta_deg: 0.5, altitude_m: 2.0, ..spec(FaultKind::SensorNoise, None) }, &mut p).unwrap();
        let f = from_params(&p);
        assert_eq!(f.actuators, ActuatorFaults { elevator: ElevatorFault::Stuck, throttle_max: 0.0, morph_jammed: true });
        assert!(f.solver);
        assert_eq!((f.noise.theta_rad, f.noise.altitude_m), (0.5f64.to_radians(), 2.0));
        apply(&spec(FaultKind::Clear, None), &mut p).unwrap();
        assert!(from_params(&p).is_healthy());
    }

    #[test]
    fn a_refused_write_changes_nothing() {
        let mut p = crate::sim_params::table();
        let before = p.clone();
        assert!(apply(&FaultSpec { airspeed_mps: 1e9, ..spec(FaultKind::SensorNoise, None) }, &mut p).is_err());
        assert_eq!(p, before);
    }
}
