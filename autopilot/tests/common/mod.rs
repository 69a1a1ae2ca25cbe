//! Closed loops on the real nonlinear plant: the one vehicle every driver flies,
//! with a bare controller at the paper's point (the plant integrates at 0.01 s, the
//! controller runs every sample time and its output is held; the reference is the
//! exact trim at the current xi).
#![allow(dead_code)]

use autopilot::control::{ControllerKind, ControllerSettings, SolveStatus};
use autopilot::pilot::Observation;
use missions::scenario::MorphRamp;
use sim::disturbance::DisturbanceSpec;
use sim::dynamics::LonVector;
use sim::lpv::LpvModel;
use sim::Aircraft;

pub const DT: f64 = 0.01;

/// Period of the paper's disturbance, s: 6.28 as the paper prints it, not 2 pi.
#[allow(clippy::approx_constant)]
pub const PAPER_PERIOD_S: f64 = 6.28;

#[derive(Clone, Debug)]
pub struct Scenario {
    pub duration_s: f64,
    /// xi ramps 0 -> 1 over this window (None: xi stays 0).
    pub morph: Option<(f64, f64)>,
    /// Peak force (N) and moment (N m) of the paper's periodic disturbance, and its window.
    pub disturbance: Option<(f64, f64, f64, f64)>,
    /// Added to the trim state at t = 0 (SI).
    pub initial_offset: LonVector,
}

impl Scenario {
    pub fn quiet_morph() -> Self {
        Self { duration_s: 60.0, morph: Some((10.0, 40.0)), disturbance: None, initial_offset: LonVector::zeros() }
    }
    /// Paper experiment 2: morph 10..40 s, 100 N / 100 N m from 10 s to 70 s.
    pub fn controller_check() -> Self {
        Self {
            duration_s: 70.0,
            morph: Some((10.0, 40.0)),
            disturbance: Some((100.0, 100.0, 10.0, 70.0)),
            initial_offset: LonVector::zeros(),
        }
    }
    /// Paper experiment 3: morph 10..50 s, 120 N / 120 N m from 10 s to 70 s.
    pub fn robustness_check() -> Self {
        Self {
            duration_s: 70.0,
            morph: Some((10.0, 50.0)),
            disturbance: Some((120.0, 120.0, 10.0, 70.0)),
            initial_offset: LonVector::zeros(),
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct RunResult {
    pub completed: bool,
    pub error: Option<String>,
    /// max |x - x_ref| per state over the run (SI).
    pub max_dev: [f64; 5],
    /// max |x - x_ref| per state over t >= settle_from.
    pub max_dev_late: [f64; 5],
    pub min_state: [f64; 5],
    pub max_state: [f64; 5],
    pub input_violations: usize,
    pub non_finite_outputs: usize,
    pub steps: usize,
    pub fallback_steps: usize,
    pub stats: autopilot::control::ControllerStats,
    /// Last time |dV| > 0.1 m/s or |dh| > 0.2 m or |dalpha| > 0.1 deg (settling), s.
    pub last_unsettled_s: f64,
}

pub fn model() -> (Aircraft, LpvModel) {
    let ac = Aircraft::default_aircraft();
    let m = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
    (ac, m)
}

/// Flies `kind` bare on the one vehicle ([`vehicle::SimVehicle`], as `morphsim fly`
/// does) at the paper's point: the reference is the trim at the current xi, the
/// morph ramp is the scenario's, started off trim by its offset.
pub fn run(kind: ControllerKind, settings: &ControllerSettings, sc: &Scenario, settle_from: f64) -> RunResult {
    use autopilot::vehicle::Vehicle;
    let (ac, model) = model();
    let limits = autopilot::control::Limits::default().to_si();
    let disturbances: Vec<DisturbanceSpec> = sc
        .disturbance
        .map(|(f, m, t0, t1)| {
            vec![DisturbanceSpec::Periodic {
                period_s: PAPER_PERIOD_S,
                lift_n: f,
                drag_n: f,
                moment_nm: m,
                start_s: t0,
                end_s: t1,
            }]
        })
        .unwrap_or_default();
    let mut setup = vehicle::VehicleSetup::paper(ac.clone());
    setup.step_s = DT;
    setup.disturbances = disturbances;
    setup.timetable.morph = sc.morph.map(|(t0, t1)| vec![MorphRamp { start_s: t0, end_s: t1, xi: 1.0 }]).unwrap_or_default();
    setup.pilot = vehicle::PilotSetup::Bare { kind, settings: Box::new(settings.clone()), lpv: Box::new(model) };
    setup.on_leaving_validity = vehicle::OnLeavingValidity::End;
    let mut v = vehicle::SimVehicle::new(setup).expect("the vehicle builds");
    let trim0 = *v.reference();
    v.put_at(trim0.state.with_lon(&(trim0.state.lon() + sc.initial_offset)));
    let n = (sc.duration_s / DT).round() as usize;
    let mut res = RunResult { min_state: [f64::INFINITY; 5], max_state: [f64::NEG_INFINITY; 5], ..Default::default() };
    for k in 0..n {
        let t = k as f64 * DT;
        let x = v.world().truth().lon();
        let x_ref = v.reference().state.lon();
        for j in 0..5 {
            let d = (x[j] - x_ref[j]).abs();
            res.max_dev[j] = res.max_dev[j].max(d);
            if t >= settle_from {
                res.max_dev_late[j] = res.max_dev_late[j].max(d);
            }
            res.min_state[j] = res.min_state[j].min(x[j]);
            res.max_state[j] = res.max_state[j].max(x[j]);
        }
        let dx = x - x_ref;
        if dx[0].abs() > 0.1 || dx[4].abs() > 0.2 || dx[1].abs() > 0.1f64.to_radians() {
            res.last_unsettled_s = t;
        }
        v.step();
        if let Some(e) = v.ended() {
            res.error = Some(e.to_string());
            res.stats = v.controller_stats();
            return res;
        }
        let step = v.last_step();
        if step.ran_controller {
            let out = step.command;
            res.steps += 1;
            if !(out.elevator.is_finite() && out.throttle.is_finite()) {
                res.non_finite_outputs += 1;
            }
            if out.elevator < limits.u_min[0] - 1e-12
                || out.elevator > limits.u_max[0] + 1e-12
                || out.throttle < limits.u_min[1] - 1e-12
                || out.throttle > limits.u_max[1] + 1e-12
            {
                res.input_violations += 1;
            }
            if matches!(step.status, SolveStatus::Fallback(_)) {
                res.fallback_steps += 1;
            }
        }
    }
    res.completed = true;
    res.stats = v.controller_stats();
    res
}

/// True when every state stayed inside the paper's absolute limits.
pub fn inside_paper_limits(r: &RunResult) -> bool {
    let l = sim::paper::state_limits();
    (0..5).all(|j| r.min_state[j] >= l[j].0 && r.max_state[j] <= l[j].1)
}

pub fn describe(r: &RunResult) -> String {
    let d = |v: [f64; 5]| {
        format!(
            "V {:.3} m/s, a {:.3} deg, th {:.3} deg, q {:.3} deg/s, h {:.3} m",
            v[0],
            v[1].to_degrees(),
            v[2].to_degrees(),
            v[3].to_degrees(),
            v[4]
        )
    };
    format!(
        "completed {} err {:?}\n  max dev: {}\n  late dev: {}\n  min: {}\n  max: {}\n  steps {} fallback steps {} stats {:?} input viol {} settled after {:.2} s",
        r.completed, r.error, d(r.max_dev), d(r.max_dev_late), d(r.min_state), d(r.max_state), r.steps, r.fallback_steps, r.stats, r.input_violations, r.last_unsettled_s
    )
}

/// What the autopilot measures in steady flight at `trim` (its xi), `altitude` m
/// up: the actuators where the trim holds them, a full battery, still air.
pub fn observation_at_trim(trim: &sim::Trim, altitude: f64) -> Observation {
    Observation {
        time_s: 0.0,
        state: trim.state,
        xi: trim.xi,
        throttle_applied: trim.controls.throttle,
        elevator_applied: trim.controls.elevator,
        on_ground: false,
        battery: sim::propulsion::Battery::full(&sim::propulsion::ElectricPropulsion::default()).reading(),
        ground_velocity_ne_mps: trim.state.velocity_ne(),
        air_density_kgpm3: sim::atmosphere::isa(altitude).unwrap().density,
        imu: sim::imu::ImuReading::unaccelerated(trim.state.bank, trim.state.theta),
    }
}
