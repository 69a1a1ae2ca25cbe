//! The simulation's own parameters, as ArduPilot's SITL library owns its `SIM_`
//! ones (`class SITL` in libraries/SITL/SITL.h holds wind, noise, faults and their
//! `var_info`): their names ([`names`]), their specifications ([`SPECS`], each
//! parameter's only default and range), their values ([`SimParams`]) and what they
//! ask of the world ([`SimParams::faults`], [`SimParams::disturbances`], the wind).
//! The world holds them and applies a write ([`crate::World::set_sim_param`]); the
//! vehicle lists them beside the autopilot's parameters, and the autopilot never
//! sees them.

pub mod faults;
pub mod names;

use thiserror::Error;

use crate::actuators::{ActuatorFaults, ElevatorFault};
use crate::atmosphere::ISA_OFFSET_ABS_MAX_K;
use crate::disturbance::{DisturbanceError, DisturbanceSpec};
use crate::sensors::{SensorError, SensorNoise};
pub use faults::InjectedFaults;

/// How a SIM_ parameter relates to ArduPilot's parameter of the same name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SitlCounterpart {
    /// ArduPilot SITL's name, unit and meaning.
    Sitl,
    /// ArduPilot SITL's name; the meaning differs as the description says.
    SitlDiffers,
    /// No ArduPilot parameter: morphsim's own.
    MorphsimOnly,
}

/// One SIM_ parameter: its name, type, default, range, unit and meaning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimParamSpec {
    pub name: &'static str,
    /// A whole number (an INT32 on the wire), else any finite value (REAL32).
    pub integer: bool,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
    pub description: &'static str,
    pub counterpart: SitlCounterpart,
    /// Only the start sets it (a scenario key or a start-up parameter file).
    pub at_start_only: bool,
}

const fn spec(
    name: &'static str,
    integer: bool,
    default: f64,
    range: (f64, f64),
    unit: &'static str,
    description: &'static str,
    counterpart: SitlCounterpart,
) -> SimParamSpec {
    SimParamSpec { name, integer, default, min: range.0, max: range.1, unit, description, counterpart, at_start_only: false }
}

use names::*;
use SitlCounterpart::{MorphsimOnly, Sitl, SitlDiffers};

/// Every SIM_ parameter, in the order the parameter list shows them.
#[rustfmt::skip]
pub const SPECS: [SimParamSpec; 20] = [
    spec(SIM_DIST_ENABLE, true, 0.0, (0.0, 1.0), "", "Inject the periodic disturbance", MorphsimOnly),
    spec(SIM_DIST_FORCE, false, 100.0, (0.0, 1000.0), "N", "Peak disturbance force on lift and drag", MorphsimOnly),
    spec(SIM_DIST_MOMENT, false, 100.0, (0.0, 1000.0), "N.m", "Peak disturbance pitching moment", MorphsimOnly),
    spec(SIM_DIST_PERIOD, false, std::f64::consts::TAU, (0.1, 100.0), "s", "Disturbance period", MorphsimOnly),
    spec(SIM_WIND_SPD, false, 0.0, (0.0, 30.0), "m/s", "Steady wind speed", Sitl),
    spec(SIM_WIND_DIR, false, 0.0, (0.0, 360.0), "deg", "Direction the steady wind blows from, clockwise from north", Sitl),
    spec(SIM_WIND_TURB, false, 0.0, (0.0, 10.0), "m/s", "Turbulence intensity", Sitl),
    spec(SIM_SEED, true, 0.0, (0.0, 16_777_216.0), "", "Mixed into the scenario's gust seed (0: the scenario's alone)", MorphsimOnly),
    SimParamSpec {
        at_start_only: true,
        ..spec(SIM_ISA_OFFSET, false, 0.0, (-ISA_OFFSET_ABS_MAX_K, ISA_OFFSET_ABS_MAX_K), "degC",
               "The day's temperature offset from ISA (set at start: scenario [atmosphere] isa_offset_c or --params)", MorphsimOnly)
    },
    // MAV_CMD_INJECT_FAILURE writes the faults when SIM_FAIL_EN = 1.
    spec(SIM_FAIL_EN, true, 0.0, (0.0, 1.0), "", "Accept MAV_CMD_INJECT_FAILURE", MorphsimOnly),
    spec(SIM_FLT_ELEV, true, 0.0, (0.0, 2.0), "", "Elevator fault: 0 healthy, 1 stuck where it is, 2 travel limited", MorphsimOnly),
    spec(SIM_FLT_ELEV_FR, false, 0.25, (0.0, 1.0), "", "Travel fraction of a limited elevator", MorphsimOnly),
    spec(SIM_FLT_THR_MAX, false, 1.0, (0.0, 1.0), "", "Largest throttle the engine delivers (0 thrust lost)", MorphsimOnly),
    spec(SIM_FLT_MORPH, true, 0.0, (0.0, 1.0), "", "Morph actuator jammed where it is", MorphsimOnly),
    spec(SIM_FLT_SOLVER, true, 0.0, (0.0, 1.0), "", "Every QP solve reports failure", MorphsimOnly),
    spec(SIM_ARSPD_RND, false, 0.0, (0.0, 20.0), "m/s", "Airspeed sensor noise, 1 sigma (SITL's is on the differential pressure, Pa)", SitlDiffers),
    spec(SIM_AOA_RND_DEG, false, 0.0, (0.0, 10.0), "deg", "Angle-of-attack sensor noise, 1 sigma", MorphsimOnly),
    spec(SIM_ATT_RND_DEG, false, 0.0, (0.0, 10.0), "deg", "Pitch-attitude noise, 1 sigma", MorphsimOnly),
    spec(SIM_GYR_RND_DPS, false, 0.0, (0.0, 50.0), "deg/s", "Pitch-rate (gyro) noise, 1 sigma", MorphsimOnly),
    spec(SIM_BARO_RND, false, 0.0, (0.0, 100.0), "m", "Barometric altitude noise, 1 sigma", Sitl),
];

/// A SIM_ parameter write that cannot be carried out.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimParamError {
    #[error("no simulation parameter {0}")]
    Unknown(String),
    #[error("{name} = {value}: must be finite and within {min}..{max}")]
    OutOfRange { name: &'static str, value: f64, min: f64, max: f64 },
    #[error("{name} = {value}: must be a whole number")]
    NotWhole { name: &'static str, value: f64 },
    #[error("{name} is a start condition: set it at start (the scenario or --params), not in flight")]
    AtStartOnly { name: &'static str },
    #[error("{name}: {source}")]
    Disturbance { name: &'static str, source: DisturbanceError },
    #[error("{name}: {source}")]
    Sensors { name: &'static str, source: SensorError },
}

/// The values of the SIM_ parameters, in [`SPECS`]' order.
#[derive(Debug, Clone, PartialEq)]
pub struct SimParams {
    values: [f64; SPECS.len()],
}

impl Default for SimParams {
    fn default() -> Self {
        Self { values: SPECS.map(|s| s.default) }
    }
}

/// What a write changes, for the one who applies it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimParamEffect {
    /// An injected fault: the actuators, the sensors or the solver.
    Faults,
    /// The steady wind.
    Wind,
    /// The disturbances and turbulence (restarted from now).
    Disturbances,
    /// Nothing the world applies (the failure-injection gate, a start condition).
    Stored,
}

impl SimParams {
    fn index(name: &str) -> Option<usize> {
        SPECS.iter().position(|s| s.name == name)
    }

    /// The specification of `name`.
    pub fn spec(name: &str) -> Option<&'static SimParamSpec> {
        SPECS.iter().find(|s| s.name == name)
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        Self::index(name).map(|i| self.values[i])
    }

    /// Checks `value` against `name`'s specification and stores it.
    pub fn set(&mut self, name: &str, value: f64) -> Result<SimParamEffect, SimParamError> {
        let i = Self::index(name).ok_or_else(|| SimParamError::Unknown(name.to_owned()))?;
        let s = &SPECS[i];
        if !(s.min..=s.max).contains(&value) {
            return Err(SimParamError::OutOfRange { name: s.name, value, min: s.min, max: s.max });
        }
        if s.integer && value.fract() != 0.0 {
            return Err(SimParamError::NotWhole { name: s.name, value });
        }
        self.values[i] = value;
        Ok(effect_of(s.name))
    }

    fn value(&self, name: &'static str) -> f64 {
        // Every name asked for here is in SPECS (a unit test reads each).
        self.get(name).unwrap_or(f64::NAN)
    }

    /// The steady wind: speed, m/s, and the direction it blows from, rad.
    pub fn wind(&self) -> (f64, f64) {
        (self.value(SIM_WIND_SPD), self.value(SIM_WIND_DIR).to_radians())
    }

    /// The day's ISA temperature offset, K.
    pub fn isa_offset_k(&self) -> f64 {
        self.value(SIM_ISA_OFFSET)
    }

    /// The gust seed: the scenario's, mixed with SIM_SEED.
    pub fn seed(&self, scenario_seed: u64) -> u64 {
        scenario_seed ^ (self.value(SIM_SEED) as u64)
    }

    /// The turbulence intensity asked for, m/s (0: none).
    pub fn turbulence_sigma_mps(&self) -> f64 {
        self.value(SIM_WIND_TURB)
    }

    /// The periodic disturbance from `start_s` on, when enabled.
    pub fn periodic_disturbance(&self, start_s: f64) -> Option<DisturbanceSpec> {
        (self.value(SIM_DIST_ENABLE) >= 1.0).then(|| {
            let force = self.value(SIM_DIST_FORCE);
            DisturbanceSpec::Periodic {
                period_s: self.value(SIM_DIST_PERIOD),
                lift_n: force,
                drag_n: force,
                moment_nm: self.value(SIM_DIST_MOMENT),
                start_s,
                end_s: f64::INFINITY,
            }
        })
    }

    /// The faults the parameters describe.
    pub fn faults(&self) -> InjectedFaults {
        let elevator = match self.value(SIM_FLT_ELEV) as u8 {
            1 => ElevatorFault::Stuck,
            2 => ElevatorFault::Limited { fraction: self.value(SIM_FLT_ELEV_FR) },
            _ => ElevatorFault::Healthy,
        };
        InjectedFaults {
            actuators: ActuatorFaults {
                elevator,
                throttle_max: self.value(SIM_FLT_THR_MAX),
                morph_jammed: self.value(SIM_FLT_MORPH) >= 1.0,
            },
            noise: SensorNoise {
                airspeed_mps: self.value(SIM_ARSPD_RND),
                alpha_rad: self.value(SIM_AOA_RND_DEG).to_radians(),
                theta_rad: self.value(SIM_ATT_RND_DEG).to_radians(),
                pitch_rate_radps: self.value(SIM_GYR_RND_DPS).to_radians(),
                altitude_m: self.value(SIM_BARO_RND),
            },
            solver: self.value(SIM_FLT_SOLVER) >= 1.0,
        }
    }
}

fn effect_of(name: &str) -> SimParamEffect {
    if FAULTS.contains(&name) {
        SimParamEffect::Faults
    } else if name == SIM_WIND_SPD || name == SIM_WIND_DIR {
        SimParamEffect::Wind
    } else if name == SIM_FAIL_EN || name == SIM_ISA_OFFSET {
        SimParamEffect::Stored
    } else {
        SimParamEffect::Disturbances
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_are_unique_in_range_and_every_name_is_specified() {
        for (i, s) in SPECS.iter().enumerate() {
            assert!(SPECS[..i].iter().all(|o| o.name != s.name), "{} twice", s.name);
            assert!(s.min <= s.default && s.default <= s.max, "{}'s default outside its range", s.name);
            assert!(s.name.starts_with("SIM_"));
        }
        let source = include_str!("names.rs");
        let declared: Vec<&str> = source.lines().filter_map(|l| l.strip_prefix("pub const SIM_")?.split('"').nth(1)).collect();
        assert_eq!(declared.len(), SPECS.len());
        assert!(declared.iter().all(|n| SimParams::spec(n).is_some()));
    }

    #[test]
    fn defaults_are_healthy_and_still_air() {
        let p = SimParams::default();
        assert!(p.faults().is_healthy());
        assert_eq!(p.wind(), (0.0, 0.0));
        assert_eq!((p.turbulence_sigma_mps(), p.isa_offset_k(), p.seed(7)), (0.0, 0.0, 7));
        assert!(p.periodic_disturbance(0.0).is_none());
    }

    #[test]
    fn writes_are_checked_and_say_what_they_change() {
        let mut p = SimParams::default();
        assert_eq!(p.set(SIM_FLT_ELEV_FR, 0.3), Ok(SimParamEffect::Faults));
        assert_eq!(p.set(SIM_FLT_ELEV, 2.0), Ok(SimParamEffect::Faults));
        assert_eq!(p.faults().actuators.elevator, ElevatorFault::Limited { fraction: 0.3 });
        assert_eq!(p.set(SIM_WIND_SPD, 5.0), Ok(SimParamEffect::Wind));
        assert_eq!(p.set(SIM_DIST_ENABLE, 1.0), Ok(SimParamEffect::Disturbances));
        assert!(p.periodic_disturbance(2.0).is_some());
        let before = p.clone();
        assert!(matches!(p.set(SIM_FLT_ELEV, 1.5), Err(SimParamError::NotWhole { .. })));
        assert!(matches!(p.set(SIM_ARSPD_RND, f64::NAN), Err(SimParamError::OutOfRange { .. })));
        assert!(matches!(p.set(SIM_WIND_SPD, 31.0), Err(SimParamError::OutOfRange { .. })));
        assert!(matches!(p.set("SIM_NOPE", 0.0), Err(SimParamError::Unknown(_))));
        assert_eq!(p, before, "a refused write changes nothing");
    }
}

#[cfg(test)]
mod world_tests {
    use super::*;
    use crate::{Aircraft, World};

    fn world() -> World {
        let aircraft = Aircraft::default_aircraft();
        let trim = crate::trim(&aircraft, 40.0, 3000.0, 0.0, 0.0).unwrap();
        World::at_trim(aircraft, &trim, 0.01, &[], 3).unwrap()
    }

    #[test]
    fn the_world_applies_each_kind_of_write() {
        let mut w = world();
        assert_eq!(w.set_sim_param(SIM_WIND_SPD, 5.0), Ok(SimParamEffect::Wind));
        assert_eq!(w.set_sim_param(SIM_WIND_DIR, 90.0), Ok(SimParamEffect::Wind));
        let (north, east) = w.wind_ne_mps();
        assert!(north.abs() < 1e-9 && (east + 5.0).abs() < 1e-9, "from the east blows west: {north} {east}");
        assert_eq!(w.set_sim_param(SIM_FLT_THR_MAX, 0.0), Ok(SimParamEffect::Faults));
        assert_eq!(w.plant().faults().throttle_max, 0.0);
        assert_eq!(w.set_sim_param(SIM_DIST_ENABLE, 1.0), Ok(SimParamEffect::Disturbances));
        let cmd = crate::ActuatorCommand { elevator: 0.0, throttle: 0.5, xi: 0.0, aileron: 0.0, rudder: 0.0 };
        for _ in 0..200 {
            w.step(&cmd).unwrap();
        }
        assert!(w.disturbance().pitch_moment.abs() > 1.0, "the periodic moment acts: {:?}", w.disturbance());
        assert_eq!(w.sim_params().get(SIM_DIST_ENABLE), Some(1.0));
    }

    #[test]
    fn the_day_is_a_start_condition_and_a_refused_write_changes_nothing() {
        let mut w = world();
        assert_eq!(w.sim_params().isa_offset_k(), 0.0);
        assert_eq!(w.set_sim_param(SIM_ISA_OFFSET, 0.0), Ok(SimParamEffect::Stored));
        assert!(matches!(w.set_sim_param(SIM_ISA_OFFSET, 20.0), Err(SimParamError::AtStartOnly { .. })));
        let before = w.sim_params().clone();
        assert!(w.set_sim_param(SIM_WIND_SPD, -1.0).is_err());
        assert_eq!(w.sim_params(), &before);
        let hot = Aircraft { isa_offset_k: 20.0, ..Aircraft::default_aircraft() };
        let trim = crate::trim(&hot, 40.0, 3000.0, 0.0, 0.0).unwrap();
        let w = World::at_trim(hot, &trim, 0.01, &[], 3).unwrap();
        assert_eq!(w.sim_params().get(SIM_ISA_OFFSET), Some(20.0));
    }
}
