//! Injected faults, one way in: parameters. A ground station writes the
//! SIM_FLT_* and SIM_*_RND parameters (directly, or through
//! MAV_CMD_INJECT_FAILURE, which the bridge turns into the same writes when
//! `SIM_FAIL_EN` is 1); a scenario's `[[fault]]` entries become the same
//! writes at their time ([`param_writes`]). The world holds and applies them
//! ([`sim::sitl`]): its actuator model, its sensor layer between truth and
//! observation, and the solver fault that the vehicle hands to whatever flies.

use autopilot::vehicle::names;
use missions::{FaultKind, FaultSpec};
use sim::sitl::SimParams;

pub use sim::sitl::InjectedFaults;

/// The parameter writes a scheduled fault stands for, in order.
pub fn param_writes(spec: &FaultSpec) -> Vec<(&'static str, f64)> {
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
        FaultKind::Clear => names::FAULTS.iter().filter_map(|n| SimParams::spec(n)).map(|s| (s.name, s.default)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::{ActuatorFaults, ElevatorFault};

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

    fn apply(spec: &FaultSpec, p: &mut SimParams) -> Result<(), sim::sitl::SimParamError> {
        let mut trial = p.clone();
        for (name, value) in param_writes(spec) {
            trial.set(name, value)?;
        }
        *p = trial;
        Ok(())
    }

    #[test]
    fn defaults_are_healthy_and_each_fault_maps() {
        let mut p = SimParams::default();
        assert!(p.faults().is_healthy());
        apply(&spec(FaultKind::ElevatorLimited, Some(0.3)), &mut p).unwrap();
        assert_eq!(p.faults().actuators.elevator, ElevatorFault::Limited { fraction: 0.3 });
        apply(&spec(FaultKind::ElevatorStuck, None), &mut p).unwrap();
        apply(&spec(FaultKind::ThrottleLoss, None), &mut p).unwrap();
        apply(&spec(FaultKind::MorphJam, None), &mut p).unwrap();
        apply(&spec(FaultKind::SolverFailure, None), &mut p).unwrap();
        apply(&FaultSpec { theta_deg: 0.5, altitude_m: 2.0, ..spec(FaultKind::SensorNoise, None) }, &mut p).unwrap();
        let f = p.faults();
        assert_eq!(f.actuators, ActuatorFaults { elevator: ElevatorFault::Stuck, throttle_max: 0.0, morph_jammed: true });
        assert!(f.solver);
        assert_eq!((f.noise.theta_rad, f.noise.altitude_m), (0.5f64.to_radians(), 2.0));
        apply(&spec(FaultKind::Clear, None), &mut p).unwrap();
        assert!(p.faults().is_healthy());
    }

    #[test]
    fn a_refused_write_changes_nothing() {
        let mut p = SimParams::default();
        let before = p.clone();
        assert!(apply(&FaultSpec { airspeed_mps: 1e9, ..spec(FaultKind::SensorNoise, None) }, &mut p).is_err());
        assert_eq!(p, before);
    }
}
