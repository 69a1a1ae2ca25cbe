//! The headless runner: flies a scenario on the nonlinear plant at its
//! integration step, with the controller at its sample time (its output held
//! in between), and records everything a summary, a CSV or a plot needs.
//! Open-loop runs also carry the LPV model along with the same inputs and
//! disturbances (paper section 4.1). A scenario with a mission is flown in AUTO
//! by the whole autopilot instead (guidance, mission executor, setpoints and
//! the controller chosen by `CTRL_TYPE`, at the autopilot's default tuning;
//! the scenario's `[controller]` table and morph schedule do not apply).
//!
//! Both fly the one world step ([`sim::World`]); a mission flight flies the one
//! vehicle ([`crate::vehicle::SimVehicle`], as `morphsim serve` does) configured
//! to end the flight where the plant leaves its validity.
//!
//! Scheduled faults (`[[fault]]`, [`crate::faults`]) are parameter writes at
//! their time: to the vehicle's parameters in a mission flight, to the SIM_
//! parameters of the bare run otherwise; either way they act on the world's
//! actuators, its sensor layer and the solver. The controller emergency (the
//! switch to LQR) is the autopilot's, so it happens in mission flights, while a
//! bare controller only falls back.
//! The scenario's `[params]` are the vehicle's parameters at the start (written as
//! PARAM_SETs would be); of them a bare controller reads only `STALL_PREVENTION`,
//! which puts its elevator through the autopilot's angle-of-attack limiter
//! ([`autopilot::energy::limit_elevator`]) once the autopilot's engine monitor sees
//! the engine failed ([`autopilot::energy::EngineMonitor`]; the throttle command is
//! the controller's).
//!
//! Time is an integer tick of `integration.step_s`; nothing here reads the
//! wall clock except to time the controller and the whole run.

use std::time::Instant;

use autopilot::control::{
    ControlContext, ControlError, Controller, ControllerKind, ControllerSettings, FallbackLevel, Reference, SolveStatus,
    StateLimits,
};
use autopilot::pilot::param_for_controller;
use autopilot::takeoff::TakeoffPhase;
use autopilot::vehicle::{names, CommandOutcome, FlightMode, Home, ParamTable, Vehicle, VehicleCommand};
use missions::{Mission, MissionCommand, Scenario};
use serde::Deserialize;
use sim::dynamics::{DisturbanceVector, InputVector, LonVector};
use sim::events::FlightEvent;
use sim::integrator::rk4_step;
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Aircraft, Disturbance, PlantError, State, Trim, World};

use crate::faults::FaultSchedule;
use crate::record::{FlightStats, Recorder, SampleSink};
use crate::vehicle::{OnLeavingValidity, SimVehicle, VehicleSetup};

/// One integration step's record (the record keeps those at the output step).
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub time_s: f64,
    pub xi: f64,
    pub xi_command: f64,
    pub state: State,
    /// Trim at the current xi: the reference deviations are measured from.
    pub reference: LonVector,
    /// Trim input at the current xi [elevator rad, throttle fraction].
    pub reference_input: InputVector,
    pub elevator: f64,
    pub throttle: f64,
    pub disturbance: Disturbance,
    /// Wall time of the controller step that produced the held command, us.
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
    /// Stopped by a signal ([`crate::interrupt`]) at this simulated time, s.
    Interrupted {
        at_s: f64,
    },
}

#[derive(Clone, Debug)]
pub struct FlightRecord {
    pub controller: String,
    /// The samples at the scenario's output step, at most [`TRACE_MAX`](crate::record::TRACE_MAX) (evenly
    /// thinned beyond), ending with the last.
    pub samples: Vec<Sample>,
    /// The summary's numbers, from every integration step.
    pub stats: FlightStats,
    pub ending: Ending,
    /// Integration steps with alpha outside the fitted range.
    pub steps_outside_fit: u64,
    pub solves: u64,
    pub solver_failures: u64,
    pub fallbacks: u64,
    /// Share of the QP controllers' steps that took the exact fast path.
    pub fast_path_share: f64,
    /// Wall time of every controller step, us.
    pub solve_times_us: Vec<f64>,
    /// The controller's sample time, s: the wall-time budget of a step in real time.
    pub sample_time_s: f64,
    /// Mission runs: whether the autopilot declared the controller emergency.
    pub emergency: bool,
    /// Mission runs: when the stall protection first declared underspeed, s.
    pub underspeed_at_s: Option<f64>,
    /// Mission runs: when the autopilot first declared the engine failed, s.
    pub engine_failed_at_s: Option<f64>,
    /// Mission runs: when the autopilot first declared the elevator failed, s.
    pub elevator_failed_at_s: Option<f64>,
    /// Building the controller (terminal sets, schedules), s.
    pub setup_s: f64,
    /// Flying the scenario, s.
    pub wall_s: f64,
    /// Mission runs: the items reached, in order.
    pub reached: Vec<ReachedItem>,
    /// The origin of the local tangent plane the track (`north`, `east`) lives on.
    pub home: Home,
    /// Stall and departure, as the world's monitor saw them, in order.
    pub events: Vec<FlightEvent>,
    /// The propulsion battery at the end.
    pub battery: sim::propulsion::BatteryReading,
    /// Distance flown over the ground, m.
    pub ground_distance_m: f64,
    /// Mission runs from the runway: where the takeoff rotated.
    pub rotation: Option<crate::summary::Rotation>,
    /// Mission runs from the runway: the controller's climb-out.
    pub climb_out: Option<crate::summary::ClimbOut>,
    /// Mission runs: the touchdowns of the autopilot's landings.
    pub landings: Vec<crate::vehicle::LandingReport>,
    /// Mission runs: the flight ended disarmed, at rest on the runway.
    pub ended_parked: bool,
}

/// One MISSION_ITEM_REACHED of a mission run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachedItem {
    pub seq: u16,
    pub time_s: f64,
    /// Horizontal distance to the item's point when reached, m (items with a point).
    pub distance_m: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    #[error("no trim at the scenario's initial condition: {0}")]
    InitialTrim(sim::TrimError),
    #[error("cannot build the LPV model: {0}")]
    Lpv(#[from] sim::lpv::LpvError),
    #[error("disturbance: {0}")]
    Disturbance(#[from] sim::disturbance::DisturbanceError),
    #[error("world: {0}")]
    World(#[from] sim::WorldError),
    #[error("scenario `controller.{0}`")]
    Settings(String),
    #[error("controller: {0}")]
    Controller(#[from] ControlError),
    #[error("autopilot: {0}")]
    Autopilot(#[from] autopilot::pilot::AutopilotError),
    #[error("mission: {0}")]
    Mission(String),
    #[error("scenario {0}")]
    Fault(String),
    #[error("scenario {0}")]
    Params(String),
}

/// Which settings the scenario's `[controller]` table starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Preset {
    /// morphsim's defaults (Ts = 0.1 s, DARE terminal weight).
    #[default]
    Default,
    /// The paper's tuning (Ts = 1 s, N = 10, S = 5 I).
    Paper,
}

/// Settings from the preset, overridden by the scenario's `[controller]` table.
pub fn controller_settings(scenario: &Scenario, preset: Preset) -> Result<ControllerSettings, FlightError> {
    let base = match preset {
        Preset::Default => ControllerSettings::default(),
        Preset::Paper => ControllerSettings::paper_preset(),
    };
    let mut table = match toml::Value::try_from(&base) {
        Ok(toml::Value::Table(t)) => t,
        _ => return Err(FlightError::Settings("could not be prepared".into())),
    };
    for (k, v) in &scenario.controller {
        table.insert(k.clone(), v.clone());
    }
    let settings =
        ControllerSettings::deserialize(toml::Value::Table(table)).map_err(|e| FlightError::Settings(e.to_string()))?;
    settings.validate()?;
    Ok(settings)
}

fn status_name(s: SolveStatus) -> &'static str {
    match s {
        SolveStatus::Solved => "solved",
        SolveStatus::AlmostSolved => "almost-solved",
        SolveStatus::Fallback(FallbackLevel::SlackedStateLimits) => "fallback-slack",
        SolveStatus::Fallback(FallbackLevel::ShiftedPlan) => "fallback-shifted",
        SolveStatus::Fallback(FallbackLevel::Trim) => "fallback-trim",
        SolveStatus::NotRun => "not-run",
    }
}

/// Everything that stays the same across the controllers flown in one scenario.
pub struct FlightSetup<'a> {
    pub scenario: &'a Scenario,
    pub aircraft: &'a Aircraft,
    pub lpv: LpvModel,
    pub initial: Trim,
    pub settings: ControllerSettings,
    /// The vehicle's parameters: defaults and the scenario's `[params]`.
    pub params: ParamTable,
}

impl<'a> FlightSetup<'a> {
    pub fn new(scenario: &'a Scenario, aircraft: &'a Aircraft, lpv_degree: usize, preset: Preset) -> Result<Self, FlightError> {
        let i = &scenario.initial;
        let initial = sim::trim(aircraft, i.airspeed_mps, i.altitude_m, i.xi, i.flight_path_deg.to_radians())
            .map_err(FlightError::InitialTrim)?;
        let lpv = LpvModel::fit(aircraft, i.airspeed_mps, i.altitude_m, lpv_degree)?.model;
        let mut settings = controller_settings(scenario, preset)?;
        // Checked against the vehicle's whole table (the autopilot's and the SIM_ ones).
        let mut params = crate::sim_params::vehicle_table(&ParamTable::with_defaults());
        for (name, value) in &scenario.params {
            params.set_by_name(name, *value).map_err(|e| FlightError::Params(format!("params.{name}: {e}")))?;
        }
        // The stall protection off takes the stall-derived alpha bound with it.
        if params.get(names::STALL_PREVENTION) == Some(0.0) && settings.state_limits == StateLimits::Aircraft {
            settings.state_limits = StateLimits::Unprotected;
        }
        Ok(Self { scenario, aircraft, lpv, initial, settings, params })
    }

    /// The reference at shape xi: trim at the scenario's airspeed, altitude and
    /// flight-path angle; `last` is kept where no trim exists.
    fn reference(&self, xi: f64, last: &Trim) -> Trim {
        let i = &self.scenario.initial;
        sim::trim(self.aircraft, i.airspeed_mps, i.altitude_m, xi, i.flight_path_deg.to_radians()).unwrap_or(*last)
    }

    /// Flies one controller through the scenario.
    pub fn fly(&self, kind: ControllerKind) -> Result<FlightRecord, FlightError> {
        self.fly_into(kind, &mut ())
    }

    /// Flies one controller through the scenario, handing each output-step sample
    /// to `sink` as it comes: memory does not grow with the number of steps.
    pub fn fly_into(&self, kind: ControllerKind, sink: &mut dyn SampleSink) -> Result<FlightRecord, FlightError> {
        if self.scenario.mission().is_some() {
            return self.fly_mission(kind, sink);
        }
        let setup_start = Instant::now();
        let mut controller = Controller::new(kind, &self.settings, &self.lpv, self.aircraft)?;
        let setup_s = setup_start.elapsed().as_secs_f64();
        let open_loop = kind == ControllerKind::OpenLoop;

        let wall = Instant::now();
        let sc = self.scenario;
        let dt = sc.integration.step_s;
        let n_steps = (sc.duration_s / dt).round() as u64;
        let ticks_per_sample = ((controller.sample_time_s() / dt).round() as u64).max(1);
        let mut world = World::at_trim(self.aircraft.clone(), &self.initial, dt, &sc.disturbance, sc.seed)?;
        // The pack is the aircraft file's unless the scenario sizes it.
        if let Some(capacity_mah) = sc.params.get(names::BATT_CAPACITY) {
            world.set_battery_capacity_mah(*capacity_mah);
        }
        // The plane's origin: the scenario's home (its position in the CSV).
        let home = crate::vehicle::scenario_home(sc);
        let mut recorder = Recorder::new(sc, kind.as_str(), &home, sink);
        let mut solve_times_us = Vec::with_capacity((n_steps / ticks_per_sample) as usize + 1);
        let mut reference = self.initial;
        let mut lpv_dx = LonVector::zeros();
        let mut ending = Ending::Completed;
        let mut steps_outside_fit = 0;
        let mut held = (self.initial.controls.elevator, self.initial.controls.throttle);
        let mut solve_us = 0.0;
        let mut status = if open_loop { "open-loop" } else { "not-run" };
        let xi_rate_max = self.aircraft.actuators.morph_rate_max_per_s;
        let mut faults = FaultSchedule::new(&sc.fault);
        // A bare controller has no autopilot: its faults are the SIM_ parameters alone.
        let mut sim_params = crate::sim_params::table();
        let mut events = Vec::new();
        // The autopilot's angle-of-attack limiter guards the bare controllers too.
        let alpha_limiter = !open_loop && self.params.get(names::STALL_PREVENTION) != Some(0.0);
        let stall_margin = self.params.get("STALL_MARGIN").unwrap_or(1.0);
        let mut engine = autopilot::energy::EngineMonitor::new(self.aircraft, self.initial.controls.throttle);

        let record = |world: &World, reference: &Trim, lpv_dx: &LonVector, solve_us: f64, status| Sample {
            time_s: world.time_s(),
            xi: world.plant().xi(),
            xi_command: sc.xi_command(world.time_s()),
            state: world.truth(),
            reference: reference.state.lon(),
            reference_input: reference.controls.to_vector(),
            elevator: world.plant().controls().elevator,
            throttle: world.plant().controls().throttle,
            disturbance: world.disturbance(),
            solve_us,
            solver_status: status,
            lpv: open_loop.then(|| reference.state.lon() + lpv_dx),
        };
        recorder.add(record(&world, &reference, &lpv_dx, 0.0, status));

        for k in 0..n_steps {
            let t = world.time_s();
            if crate::interrupt::requested() {
                ending = Ending::Interrupted { at_s: t };
                break;
            }
            let due = faults.take_due(t);
            if !due.is_empty() {
                for i in due {
                    let spec = faults.spec(i).ok_or_else(|| FlightError::Fault(format!("fault[{i}] missing")))?;
                    crate::faults::apply(spec, &mut sim_params)
                        .map_err(|e| FlightError::Fault(format!("fault[{i}] ({:?}): {e}", spec.kind)))?;
                }
                let f = crate::faults::from_params(&sim_params);
                f.apply_to(&mut world).map_err(|e| FlightError::Fault(e.to_string()))?;
                controller.set_solver_fault(f.solver);
            }
            if k % ticks_per_sample == 0 {
                let (xi_target, ramp_rate) = sc.morph_ahead(t);
                let ctx = ControlContext {
                    time_s: t,
                    state: world.measure().lon(),
                    xi: world.plant().xi(),
                    xi_command: xi_target,
                    xi_rate_max_per_s: ramp_rate.min(xi_rate_max),
                    reference: Reference { state: reference.state.lon(), input: reference.controls.to_vector() },
                };
                let started = Instant::now();
                let out = controller.step(&ctx);
                solve_us = started.elapsed().as_secs_f64() * 1e6;
                solve_times_us.push(solve_us);
                let elevator = if alpha_limiter && engine.failed() {
                    autopilot::energy::limit_elevator(
                        self.aircraft,
                        world.plant().xi(),
                        &ctx.state,
                        world.plant().controls().throttle,
                        out.elevator,
                        stall_margin,
                    )
                } else {
                    out.elevator
                };
                held = (elevator, out.throttle);
                if !open_loop {
                    status = status_name(out.status);
                }
            }
            let (de, dth) = sc.input_offset(t);
            let cmd = ActuatorCommand { elevator: held.0 + de, throttle: held.1 + dth, xi: sc.xi_command(t), bank: 0.0 };
            match world.step(&cmd) {
                Ok(sim::Validity::Valid) => {}
                Ok(sim::Validity::AlphaOutsideFit { .. }) => steps_outside_fit += 1,
                Err(e) => {
                    ending = Ending::LeftValidity(e);
                    break;
                }
            }
            events.extend(world.events());
            engine.step(cmd.throttle, world.plant().controls().throttle, dt);
            let xi = world.plant().xi();
            let next_reference = self.reference(xi, &reference);
            if open_loop {
                // The LPV model flies the step with the actuator positions and
                // the xi the airframe felt over it (both held over the step).
                let du: InputVector = world.plant().controls().to_vector() - next_reference.controls.to_vector();
                let wv: DisturbanceVector = world.disturbance().to_vector();
                lpv_dx = rk4_step(|dx| self.lpv.derivative(xi, dx, &du, &wv), &lpv_dx, dt);
            }
            reference = next_reference;
            recorder.add(record(&world, &reference, &lpv_dx, solve_us, status));
        }
        let stats = controller.stats();
        let (samples, flight_stats) = recorder.finish();
        Ok(FlightRecord {
            controller: kind.as_str().to_owned(),
            samples,
            stats: flight_stats,
            ending,
            steps_outside_fit,
            solves: stats.solves,
            solver_failures: stats.failures,
            fallbacks: stats.fallbacks,
            fast_path_share: stats.fast_path_share(),
            solve_times_us,
            sample_time_s: controller.sample_time_s(),
            emergency: false,
            underspeed_at_s: None,
            engine_failed_at_s: None,
            elevator_failed_at_s: None,
            setup_s,
            wall_s: wall.elapsed().as_secs_f64(),
            reached: Vec::new(),
            home,
            events,
            battery: world.battery(),
            ground_distance_m: world.ground_distance_m(),
            rotation: None,
            climb_out: None,
            landings: Vec::new(),
            ended_parked: false,
        })
    }

    /// Flies the scenario's mission in AUTO: the vehicle `morphsim serve` flies,
    /// with controller `kind`, ending where the plant leaves its validity.
    fn fly_mission(&self, kind: ControllerKind, sink: &mut dyn SampleSink) -> Result<FlightRecord, FlightError> {
        let sc = self.scenario;
        let mission = sc.mission().unwrap_or_default();
        let setup_start = Instant::now();
        let ctrl = param_for_controller(kind)
            .ok_or_else(|| FlightError::Mission(format!("controller {kind} cannot fly a mission (no CTRL_TYPE)")))?;
        let mut setup = VehicleSetup::from_scenario(self.aircraft.clone(), sc);
        setup.on_leaving_validity = OnLeavingValidity::End;
        setup.params.push((names::CTRL_TYPE.to_owned(), ctrl));
        setup.mission = None;
        let home = setup.home;
        let ground_start = setup.start == missions::Start::Ground;
        let mut vehicle = SimVehicle::new(setup).map_err(|e| FlightError::Mission(e.to_string()))?;
        let refused =
            |what: &str, o: CommandOutcome| FlightError::Mission(format!("{what}: {}", o.reason().unwrap_or("refused")));
        match vehicle.command(VehicleCommand::SetMission(mission.clone())) {
            CommandOutcome::Accepted => {}
            o => return Err(refused("loading", o)),
        }
        // From the runway the operator arms first; AUTO then takes off (NAV_TAKEOFF).
        if ground_start {
            match vehicle.command(VehicleCommand::Arm { arm: true, force: false }) {
                CommandOutcome::Accepted => {}
                o => return Err(refused("arming", o)),
            }
        }
        match vehicle.command(VehicleCommand::SetMode(FlightMode::Auto)) {
            CommandOutcome::Accepted => {}
            o => return Err(refused("AUTO", o)),
        }
        let setup_s = setup_start.elapsed().as_secs_f64();

        let wall = Instant::now();
        let dt = vehicle.step_s();
        let n_steps = (sc.duration_s / dt).round() as u64;
        let ltp = home.tangent_plane();
        let mut faults = FaultSchedule::new(&sc.fault);
        let mut recorder = Recorder::new(sc, kind.as_str(), &home, sink);
        let mut solve_times_us = Vec::new();
        let mut reached = Vec::new();
        let (mut underspeed_at_s, mut engine_failed_at_s, mut elevator_failed_at_s) = (None, None, None);
        let mut events = Vec::new();
        let mut rotation = None;
        let mut climb_out: Option<crate::summary::ClimbOut> = None;
        let (mut ending, mut steps_outside_fit, mut solve_us) = (Ending::Completed, 0, 0.0);
        let record = |v: &SimVehicle, solve_us: f64, status: &'static str| Sample {
            time_s: v.time_s(),
            xi: v.world().plant().xi(),
            xi_command: v.autopilot().xi_command(),
            state: v.world().truth(),
            reference: v.autopilot().reference().state.lon(),
            reference_input: v.autopilot().reference().controls.to_vector(),
            elevator: v.world().plant().controls().elevator,
            throttle: v.world().plant().controls().throttle,
            disturbance: v.world().disturbance(),
            solve_us,
            solver_status: status,
            lpv: None,
        };
        recorder.add(record(&vehicle, 0.0, "not-run"));
        for _ in 0..n_steps {
            let t = vehicle.time_s();
            for i in faults.take_due(t) {
                let spec = faults.spec(i).ok_or_else(|| FlightError::Fault(format!("fault[{i}] missing")))?;
                for (name, value) in crate::faults::param_writes(spec, vehicle.params()) {
                    vehicle
                        .set_param_by_name(name, value)
                        .map_err(|e| FlightError::Fault(format!("fault[{i}] ({:?}): {e}", spec.kind)))?;
                }
            }
            if crate::interrupt::requested() {
                ending = Ending::Interrupted { at_s: vehicle.time_s() };
                break;
            }
            let rolling = vehicle.autopilot().takeoff_phase() == Some(TakeoffPhase::Roll);
            let altitude_before_m = vehicle.world().truth().altitude;
            vehicle.step();
            if vehicle.autopilot().takeoff_phase() == Some(TakeoffPhase::Climb) {
                let s = vehicle.world().truth();
                climb_out.get_or_insert_default().add(&s, dt, s.altitude - altitude_before_m);
            }
            if rolling && rotation.is_none() && vehicle.autopilot().takeoff_phase() != Some(TakeoffPhase::Roll) {
                // From a standing start the ground track so far is the roll.
                let w = vehicle.world();
                rotation = Some(crate::summary::Rotation {
                    time_s: vehicle.time_s(),
                    airspeed_mps: w.truth().airspeed,
                    ground_roll_m: w.ground_distance_m(),
                    xi: w.plant().xi(),
                });
            }
            if let Some(e) = vehicle.ended() {
                ending = Ending::LeftValidity(e);
                break;
            }
            let step = vehicle.last_step();
            if step.ran_controller {
                solve_us = step.solve_time_s * 1e6;
                solve_times_us.push(solve_us);
            }
            if matches!(step.validity, sim::Validity::AlphaOutsideFit { .. }) {
                steps_outside_fit += 1;
            }
            events.extend(vehicle.world().events());
            if underspeed_at_s.is_none() && vehicle.autopilot().underspeed() {
                underspeed_at_s = Some(vehicle.time_s());
            }
            if engine_failed_at_s.is_none() && vehicle.autopilot().engine_failed() {
                engine_failed_at_s = Some(vehicle.time_s());
            }
            if elevator_failed_at_s.is_none() && vehicle.autopilot().elevator_failed() {
                elevator_failed_at_s = Some(vehicle.time_s());
            }
            while let Some(seq) = vehicle.poll_reached() {
                let s = vehicle.world().truth();
                let point = mission.items.get(usize::from(seq)).and_then(|item| item_point(item, &home));
                let distance_m = point.map(|(lat, lon)| {
                    let (n, e) = ltp.to_local(lat, lon);
                    (s.north - n).hypot(s.east - e)
                });
                reached.push(ReachedItem { seq, time_s: vehicle.time_s(), distance_m });
            }
            while vehicle.poll_notice().is_some() {}
            recorder.add(record(&vehicle, solve_us, status_name(step.status)));
        }
        let landings = vehicle.landings().to_vec();
        let ended_parked = !vehicle.autopilot().armed() && vehicle.world().on_ground() && vehicle.world().truth().airspeed == 0.0;
        let pilot = vehicle.autopilot();
        let stats = pilot.controller_stats();
        let (samples, flight_stats) = recorder.finish();
        Ok(FlightRecord {
            controller: kind.as_str().to_owned(),
            samples,
            stats: flight_stats,
            ending,
            steps_outside_fit,
            solves: stats.solves,
            solver_failures: stats.failures,
            fallbacks: stats.fallbacks,
            fast_path_share: stats.fast_path_share(),
            solve_times_us,
            sample_time_s: pilot.sample_time_s(),
            emergency: pilot.controller_emergency(),
            underspeed_at_s,
            engine_failed_at_s,
            elevator_failed_at_s,
            setup_s,
            wall_s: wall.elapsed().as_secs_f64(),
            reached,
            home,
            events,
            battery: vehicle.world().battery(),
            ground_distance_m: vehicle.world().ground_distance_m(),
            rotation,
            climb_out,
            landings,
            ended_parked,
        })
    }
}

/// The point (lat, lon degrees) a navigation item flies to.
fn item_point(item: &MissionCommand, home: &Home) -> Option<(f64, f64)> {
    match *item {
        MissionCommand::Waypoint { lat_deg, lon_deg, .. }
        | MissionCommand::LoiterUnlimited { lat_deg, lon_deg, .. }
        | MissionCommand::LoiterTime { lat_deg, lon_deg, .. }
        | MissionCommand::LoiterTurns { lat_deg, lon_deg, .. }
        | MissionCommand::Land { lat_deg, lon_deg, .. } => Some((lat_deg, lon_deg)),
        MissionCommand::ReturnToLaunch => Some(home.position_ne(0.0, 0.0)),
        _ => None,
    }
}

/// A navigation item's point on the flight's tangent plane, for plots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionPoint {
    pub seq: u16,
    pub north_m: f64,
    pub east_m: f64,
    /// The item's altitude target, m AMSL (None for return to launch, flown at the current altitude).
    pub altitude_m: Option<f64>,
    /// Loiters: the circle's radius, m (0: the autopilot's default).
    pub radius_m: Option<f64>,
}

/// The navigation items of `mission` that have a point, on `home`'s tangent plane.
pub fn mission_points(mission: &Mission, home: &Home) -> Vec<MissionPoint> {
    let ltp = home.tangent_plane();
    mission
        .items
        .iter()
        .enumerate()
        .filter_map(|(seq, item)| {
            let (lat, lon) = item_point(item, home)?;
            let (north_m, east_m) = ltp.to_local(lat, lon);
            let (altitude_m, radius_m) = match *item {
                MissionCommand::Waypoint { altitude_m, .. } | MissionCommand::Land { altitude_m, .. } => (Some(altitude_m), None),
                MissionCommand::LoiterUnlimited { altitude_m, radius_m, .. }
                | MissionCommand::LoiterTime { altitude_m, radius_m, .. }
                | MissionCommand::LoiterTurns { altitude_m, radius_m, .. } => (Some(altitude_m), Some(radius_m.abs())),
                _ => (None, None),
            };
            Some(MissionPoint { seq: seq as u16, north_m, east_m, altitude_m, radius_m })
        })
        .collect()
}
