//! The headless runner: flies a scenario on the nonlinear plant at its
//! integration step, with the controller at its sample time, and records
//! everything a summary, a CSV or a plot needs. Open-loop runs also carry the
//! LPV model along with the same inputs and disturbances (paper section 4.1).
//!
//! Time is an integer tick of `integration.step_s`; nothing here reads the
//! wall clock except to time the controller and the whole run.

use std::time::Instant;

use missions::Scenario;
use sim::dynamics::{DisturbanceVector, InputVector, LonVector};
use sim::integrator::rk4_step;
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Aircraft, Disturbance, Plant, PlantError, State, Trim};

/// One integration step's record.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub time_s: f64,
    pub xi: f64,
    pub xi_command: f64,
    pub state: State,
    /// Trim at the current xi: the reference deviations are measured from.
    pub reference: LonVector,
    pub elevator: f64,
    pub throttle: f64,
    pub disturbance: Disturbance,
    /// Wall time of the controller step that produced the held command, us (0 for open loop).
    pub solve_us: f64,
    pub solver_status: &'static str,
    /// The LPV model's state flown alongside (open loop only).
    pub lpv: Option<LonVector>,
}

/// How a flight ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    Completed,
    /// The plant left the model's validity; the record stops there.
    LeftValidity(PlantError),
}

#[derive(Clone, Debug)]
pub struct FlightRecord {
    pub controller: String,
    pub samples: Vec<Sample>,
    pub ending: Ending,
    /// Integration steps with alpha outside the fitted range.
    pub steps_outside_fit: u64,
    pub solves: u64,
    pub solver_failures: u64,
    pub fallbacks: u64,
    pub solve_times_us: Vec<f64>,
    pub wall_s: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    #[error("no trim at the scenario's initial condition: {0}")]
    InitialTrim(sim::TrimError),
    #[error("cannot build the LPV model: {0}")]
    Lpv(#[from] sim::lpv::LpvError),
    #[error("disturbance: {0}")]
    Disturbance(#[from] sim::disturbance::DisturbanceError),
    #[error("controller {0:?} is not available yet")]
    UnknownController(String),
}

/// Everything that stays the same across the controllers flown in one scenario.
pub struct FlightSetup<'a> {
    pub scenario: &'a Scenario,
    pub aircraft: &'a Aircraft,
    pub lpv: LpvModel,
    pub initial: Trim,
}

impl<'a> FlightSetup<'a> {
    pub fn new(scenario: &'a Scenario, aircraft: &'a Aircraft, lpv_degree: usize) -> Result<Self, FlightError> {
        let i = &scenario.initial;
        let initial = sim::trim(aircraft, i.airspeed_mps, i.altitude_m, i.xi, i.flight_path_deg.to_radians())
            .map_err(FlightError::InitialTrim)?;
        let lpv = LpvModel::fit(aircraft, i.airspeed_mps, i.altitude_m, lpv_degree)?.model;
        Ok(Self { scenario, aircraft, lpv, initial })
    }

    /// The reference at shape xi: trim at the scenario's airspeed, altitude and
    /// flight-path angle; `last` is kept where no trim exists.
    fn reference(&self, xi: f64, last: &Trim) -> Trim {
        let i = &self.scenario.initial;
        sim::trim(self.aircraft, i.airspeed_mps, i.altitude_m, xi, i.flight_path_deg.to_radians()).unwrap_or(*last)
    }

    /// Flies one controller through the scenario.
    pub fn fly(&self, controller: &str) -> Result<FlightRecord, FlightError> {
        if controller != "open-loop" {
            return Err(FlightError::UnknownController(controller.to_owned()));
        }
        let wall = Instant::now();
        let sc = self.scenario;
        let dt = sc.integration.step_s;
        let n_steps = (sc.duration_s / dt).round() as u64;
        let mut field = sim::disturbance::DisturbanceField::new(&sc.disturbance, sc.seed)?;
        let mut plant = Plant::at_trim(self.aircraft.clone(), &self.initial);
        let mut samples = Vec::with_capacity(n_steps as usize + 1);
        let mut reference = self.initial;
        let mut lpv_dx = LonVector::zeros();
        let mut ending = Ending::Completed;
        let mut steps_outside_fit = 0;

        let record = |plant: &Plant, reference: &Trim, t: f64, w: Disturbance, lpv_dx: &LonVector| Sample {
            time_s: t,
            xi: plant.xi(),
            xi_command: sc.xi_command(t),
            state: *plant.state(),
            reference: reference.state.lon(),
            elevator: plant.controls().elevator,
            throttle: plant.controls().throttle,
            disturbance: w,
            solve_us: 0.0,
            solver_status: "open-loop",
            lpv: Some(reference.state.lon() + lpv_dx),
        };
        samples.push(record(&plant, &reference, 0.0, Disturbance::default(), &lpv_dx));

        for k in 0..n_steps {
            let t = k as f64 * dt;
            let w = field.sample(t, dt);
            let (de, dth) = sc.input_offset(t);
            let cmd = ActuatorCommand {
                elevator: reference.controls.elevator + de,
                throttle: reference.controls.throttle + dth,
                xi: sc.xi_command(t),
            };
            match plant.step(&cmd, &w, dt) {
                Ok(sim::Validity::Valid) => {}
                Ok(sim::Validity::AlphaOutsideFit { .. }) => steps_outside_fit += 1,
                Err(e) => {
                    ending = Ending::LeftValidity(e);
                    break;
                }
            }
            // The LPV model flies the step with the actuator positions and the
            // xi the airframe felt over it (both held over the step).
            let xi = plant.xi();
            let u_ref = self.reference(xi, &reference).controls.to_vector();
            let du: InputVector = plant.controls().to_vector() - u_ref;
            let wv: DisturbanceVector = w.to_vector();
            lpv_dx = rk4_step(|dx| self.lpv.derivative(xi, dx, &du, &wv), &lpv_dx, dt);
            reference = self.reference(xi, &reference);
            samples.push(record(&plant, &reference, t + dt, w, &lpv_dx));
        }
        Ok(FlightRecord {
            controller: controller.to_owned(),
            samples,
            ending,
            steps_outside_fit,
            solves: 0,
            solver_failures: 0,
            fallbacks: 0,
            solve_times_us: Vec::new(),
            wall_s: wall.elapsed().as_secs_f64(),
        })
    }
}
