//! The headless runner: flies a scenario on the one vehicle ([`SimVehicle`], as
//! `morphsim serve` does), stepped as fast as it goes and configured to end where
//! the plant leaves its validity, and records everything a summary, a CSV or a
//! plot needs. A scenario with a mission is flown in AUTO by the autopilot (guidance,
//! mission executor, setpoints, protections, the controller `CTRL_TYPE` selects at
//! the autopilot's tuning); one without is flown by the controller bare
//! ([`vehicle::pilot`]) with the scenario's `[controller]` settings at its initial
//! operating point. Open-loop runs also carry the LPV model along with the same
//! inputs and disturbances (paper section 4.1).
//!
//! The vehicle plays the scenario's timetable (faults as parameter writes, input
//! offsets, the bare pilot's morph ramps); the scenario's `[params]` are its
//! parameters at the start. Every STATUSTEXT the vehicle sends is kept with its
//! time, and every mission item it refuses.
//!
//! Time is an integer tick of `integration.step_s`; nothing here reads the
//! wall clock except to time the controller and the whole run.

use std::time::Instant;

use autopilot::control::{ControlError, ControllerKind, ControllerSettings, FallbackLevel, SolveStatus, StateLimits};
use autopilot::pilot::param_for_controller;
use autopilot::pilot::takeoff::law::TakeoffPhase;
use autopilot::vehicle::{
    names, CommandOutcome, FlightMode, Home, MorphStatus, Notice, ParamTable, Severity, Vehicle, VehicleCommand,
};
use missions::{Mission, MissionCommand, Scenario};
use serde::{Deserialize, Serialize};
use sim::dynamics::{DisturbanceVector, InputVector, LonVector};
use sim::events::FlightEvent;
use sim::integrator::rk4_step;
use sim::lpv::LpvModel;
use sim::{Aircraft, Disturbance, PlantError, State, Trim};

use crate::record::{FlightStats, Recorder, SampleSink};
use crate::vehicle::{OnLeavingValidity, PilotSetup, SimVehicle, VehicleError, VehicleSetup};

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
    /// The wing's angle of attack including the gust, rad.
    pub wing_alpha: f64,
    /// Airspeed in the local (gusting) air, m/s.
    pub aero_airspeed_mps: f64,
    /// The inertial sensors' body rates and specific force over the step.
    pub imu: sim::imu::ImuReading,
    /// Sideslip, rad (positive: the air from the right).
    pub sideslip: f64,
    /// Aileron and rudder as the servos hold them, rad.
    pub surfaces: sim::rigid_body::Surfaces,
    /// The bank the roll loop flies to, rad (a bare controller's: wings level).
    pub bank_demand: f64,
    /// Wall time of the controller step that produced the held command, us.
    pub solve_us: f64,
    pub solver_status: &'static str,
    /// The morph's mode, the automatic schedule's target and its reason.
    pub morph: MorphStatus,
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
    /// Mission runs: the items the vehicle refused, in order.
    pub refused_items: Vec<RefusedItem>,
    /// Every STATUSTEXT the vehicle sent, with its time.
    pub notices: NoticeLog,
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
    /// Altitude above the item's target when reached, m (items with an altitude).
    pub altitude_error_m: Option<f64>,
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
    #[error("{0}")]
    Vehicle(VehicleError),
    #[error("mission: {0}")]
    Mission(String),
    #[error("scenario {0}")]
    Fault(String),
    #[error("scenario {0}")]
    Params(String),
}

/// Polynomial degree in xi of the LPV fit a flight's controller is built on, unless asked.
pub const DEFAULT_LPV_DEGREE: usize = 1;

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
        let on_the_day = scenario.atmosphere.aircraft_on_the_day(aircraft);
        let aircraft_today = &on_the_day;
        let initial = sim::trim(aircraft_today, i.airspeed_mps, i.altitude_m, i.xi, i.flight_path_deg.to_radians())
            .map_err(FlightError::InitialTrim)?;
        let lpv = LpvModel::fit(aircraft_today, i.airspeed_mps, i.altitude_m, lpv_degree)?.model;
        let mut settings = controller_settings(scenario, preset)?;
        // Checked against the vehicle's whole table (the autopilot's and the SIM_ ones).
        let mut params = vehicle::sim_params::vehicle_table(&ParamTable::with_defaults());
        for (name, value) in &scenario.params {
            params.set_by_name(name, *value).map_err(|e| FlightError::Params(format!("params.{name}: {e}")))?;
        }
        if automatic_morph(&params) && !scenario.morph.is_empty() {
            return Err(FlightError::Params(
                "params.MORPH_MODE 1 has the autopilot choose the span, which the [[morph]] ramps command: keep one".into(),
            ));
        }
        // The stall protection off takes the stall-derived alpha bound with it.
        if params.get(names::STALL_PREVENTION) == Some(0.0) && settings.state_limits == StateLimits::Aircraft {
            settings.state_limits = StateLimits::Unprotected;
        }
        Ok(Self { scenario, aircraft, lpv, initial, settings, params })
    }

    /// The vehicle that flies the scenario with controller `kind`: the autopilot in
    /// AUTO when the scenario has a mission (`CTRL_TYPE` selects `kind`), in CRUISE at
    /// the initial condition when `MORPH_MODE` is 1 (the schedule is the autopilot's),
    /// else `kind` bare at the scenario's operating point with the scenario's settings.
    pub fn vehicle_setup(&self, kind: ControllerKind) -> Result<VehicleSetup, FlightError> {
        let mut setup = VehicleSetup::from_scenario(self.aircraft.clone(), self.scenario);
        if self.scenario.mission().is_some() || automatic_morph(&self.params) {
            let ctrl = param_for_controller(kind)
                .ok_or_else(|| FlightError::Mission(format!("controller {kind} cannot fly the autopilot (no CTRL_TYPE)")))?;
            setup.params.push((names::CTRL_TYPE.to_owned(), ctrl));
        } else {
            setup.pilot = PilotSetup::Bare { kind, settings: Box::new(self.settings.clone()), lpv: Box::new(self.lpv.clone()) };
        }
        Ok(setup)
    }

    /// Flies one controller through the scenario.
    pub fn fly(&self, kind: ControllerKind) -> Result<FlightRecord, FlightError> {
        self.fly_into(kind, &mut ())
    }

    /// Flies one controller through the scenario on the one vehicle ([`SimVehicle`]),
    /// ending where the plant leaves its validity, handing each output-step sample to
    /// `sink` as it comes: memory does not grow with the number of steps.
    pub fn fly_into(&self, kind: ControllerKind, sink: &mut dyn SampleSink) -> Result<FlightRecord, FlightError> {
        let sc = self.scenario;
        let mission = sc.mission();
        let setup_start = Instant::now();
        let mut setup = self.vehicle_setup(kind)?;
        setup.on_leaving_validity = OnLeavingValidity::End;
        // Loaded below as an upload, so a refusal names the mission.
        setup.mission = None;
        let home = setup.home;
        let ground_start = setup.start == missions::Start::Ground;
        let mut vehicle = SimVehicle::new(setup).map_err(|e| match e {
            VehicleError::Controller(c) => FlightError::Controller(c),
            e => FlightError::Vehicle(e),
        })?;
        if let Some(mission) = &mission {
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
        }
        let setup_s = setup_start.elapsed().as_secs_f64();

        let wall = Instant::now();
        let dt = vehicle.step_s();
        let n_steps = (sc.duration_s / dt).round() as u64;
        let open_loop = kind == ControllerKind::OpenLoop;
        let ltp = home.tangent_plane();
        let mut recorder = Recorder::new(sc, kind.as_str(), &home, sink);
        let mut solve_times_us = Vec::with_capacity((n_steps as f64 * dt / vehicle.sample_time_s()) as usize + 1);
        let mut reached = Vec::new();
        let mut notices = NoticeLog::default();
        let mut refused_items = Vec::new();
        let (mut underspeed_at_s, mut engine_failed_at_s, mut elevator_failed_at_s) = (None, None, None);
        let mut events = Vec::new();
        let mut rotation = None;
        let mut climb_out: Option<crate::summary::ClimbOut> = None;
        let (mut ending, mut steps_outside_fit, mut solve_us) = (Ending::Completed, 0, 0.0);
        let mut lpv_dx = LonVector::zeros();
        let status_of = |s: SolveStatus| if open_loop { "open-loop" } else { status_name(s) };
        let record = |v: &SimVehicle, lpv_dx: &LonVector, solve_us: f64, status: &'static str| Sample {
            time_s: v.time_s(),
            xi: v.world().plant().xi(),
            xi_command: v.xi_command(),
            state: v.world().truth(),
            reference: v.reference().state.lon(),
            reference_input: v.reference().controls.to_vector(),
            elevator: v.world().plant().controls().elevator,
            throttle: v.world().plant().controls().throttle,
            disturbance: v.world().disturbance(),
            wing_alpha: v.world().wing_alpha_rad(),
            aero_airspeed_mps: v.world().aero_velocity().airspeed_mps,
            imu: v.world().imu(),
            sideslip: v.world().sideslip_rad(),
            surfaces: v.world().plant().surfaces(),
            bank_demand: v.autopilot().map_or(0.0, |a| a.bank_demand_rad()),
            solve_us,
            solver_status: status,
            morph: v
                .autopilot()
                .map_or(MorphStatus { target_xi: v.xi_command(), ..MorphStatus::default() }, |a| a.morph_status()),
            lpv: open_loop.then(|| v.reference().state.lon() + lpv_dx),
        };
        recorder.add(record(&vehicle, &lpv_dx, 0.0, status_of(SolveStatus::NotRun)));
        for _ in 0..n_steps {
            if crate::interrupt::requested() {
                ending = Ending::Interrupted { at_s: vehicle.time_s() };
                break;
            }
            let takeoff_phase = |v: &SimVehicle| v.autopilot().and_then(|a| a.takeoff_phase());
            let rolling = takeoff_phase(&vehicle) == Some(TakeoffPhase::Roll);
            let altitude_before_m = vehicle.world().truth().altitude;
            vehicle.step();
            if takeoff_phase(&vehicle) == Some(TakeoffPhase::Climb) {
                let s = vehicle.world().truth();
                climb_out.get_or_insert_default().add(&s, dt, s.altitude - altitude_before_m);
            }
            if rolling && rotation.is_none() && takeoff_phase(&vehicle) != Some(TakeoffPhase::Roll) {
                // From a standing start the ground track so far is the roll.
                let w = vehicle.world();
                rotation = Some(crate::summary::Rotation {
                    time_s: vehicle.time_s(),
                    airspeed_mps: w.truth().airspeed,
                    ground_roll_m: w.ground_distance_m(),
                    xi: w.plant().xi(),
                });
            }
            while let Some(n) = vehicle.poll_notice() {
                notices.push(vehicle.time_s(), n);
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
            if let Some(a) = vehicle.autopilot() {
                let t = vehicle.time_s();
                if a.underspeed() {
                    underspeed_at_s.get_or_insert(t);
                }
                if a.engine_failed() {
                    engine_failed_at_s.get_or_insert(t);
                }
                if a.elevator_failed() {
                    elevator_failed_at_s.get_or_insert(t);
                }
            }
            while let Some(seq) = vehicle.poll_reached() {
                let s = vehicle.world().truth();
                let item = mission.as_ref().and_then(|m| m.items.get(usize::from(seq)));
                let point = item.and_then(|item| item_point(item, &home));
                let distance_m = point.map(|(lat, lon)| {
                    let (n, e) = ltp.to_local(lat, lon);
                    (s.north - n).hypot(s.east - e)
                });
                let altitude_error_m = item.and_then(item_altitude_m).map(|h| s.altitude - h);
                reached.push(ReachedItem { seq, time_s: vehicle.time_s(), distance_m, altitude_error_m });
            }
            while let Some(r) = vehicle.poll_refused_item() {
                if refused_items.len() < REFUSED_ITEMS_MAX {
                    refused_items.push(RefusedItem { seq: r.seq, time_s: vehicle.time_s(), reason: r.reason });
                }
            }
            if open_loop {
                // The LPV model flies the step with the actuator positions and the xi
                // the airframe felt over it (both held over the step).
                let xi = vehicle.world().plant().xi();
                let du: InputVector = vehicle.world().plant().controls().to_vector() - vehicle.reference().controls.to_vector();
                let wv: DisturbanceVector = vehicle.world().disturbance().to_vector();
                lpv_dx = rk4_step(|dx| self.lpv.derivative(xi, dx, &du, &wv), &lpv_dx, dt);
            }
            recorder.add(record(&vehicle, &lpv_dx, solve_us, status_of(step.status)));
        }
        let landings = vehicle.landings().to_vec();
        let autopilot = vehicle.autopilot();
        let ended_parked =
            autopilot.is_some_and(|a| !a.armed()) && vehicle.world().on_ground() && vehicle.world().truth().airspeed == 0.0;
        let stats = vehicle.controller_stats();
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
            sample_time_s: vehicle.sample_time_s(),
            emergency: autopilot.is_some_and(|a| a.controller_emergency()),
            underspeed_at_s,
            engine_failed_at_s,
            elevator_failed_at_s,
            setup_s,
            wall_s: wall.elapsed().as_secs_f64(),
            reached,
            refused_items,
            notices,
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

/// The scenario's parameters set the automatic span schedule (`MORPH_MODE` 1).
fn automatic_morph(params: &ParamTable) -> bool {
    params
        .get(names::MORPH_MODE)
        .is_some_and(|v| autopilot::vehicle::MorphMode::from_param(v) == autopilot::vehicle::MorphMode::Automatic)
}

/// The vehicle `morphsim serve --scenario` flies: the autopilot flying the scenario's
/// mission, or its controller bare (`kind`, else the first it lists), built exactly
/// as [`FlightSetup::fly_into`] builds it.
pub fn served_setup(aircraft: &Aircraft, scenario: &Scenario, kind: Option<ControllerKind>) -> Result<VehicleSetup, FlightError> {
    if scenario.mission().is_some() {
        if kind.is_some() {
            return Err(FlightError::Mission(
                "a controller is chosen for a scenario without a mission; CTRL_TYPE selects the autopilot's".into(),
            ));
        }
        return Ok(VehicleSetup::from_scenario(aircraft.clone(), scenario));
    }
    let kind = match kind {
        Some(k) => k,
        None => {
            let first = scenario.controllers.first().ok_or_else(|| FlightError::Settings("controllers lists none".into()))?;
            first.parse().map_err(|e: autopilot::control::UnknownControllerKind| FlightError::Settings(e.to_string()))?
        }
    };
    FlightSetup::new(scenario, aircraft, DEFAULT_LPV_DEGREE, Preset::Default)?.vehicle_setup(kind)
}

/// Refused mission items a flight keeps (a bound for a mission that loops).
const REFUSED_ITEMS_MAX: usize = 1000;

/// Notices a flight keeps in full; later ones are counted.
pub const NOTICES_MAX: usize = 10_000;

/// A STATUSTEXT the vehicle sent, with its simulated time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimedNotice {
    pub time_s: f64,
    pub severity: &'static str,
    pub text: String,
}

/// What the vehicle said during a flight: the first [`NOTICES_MAX`], and how many more.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct NoticeLog {
    pub notices: Vec<TimedNotice>,
    pub dropped: u64,
}

impl NoticeLog {
    fn push(&mut self, time_s: f64, n: Notice) {
        if self.notices.len() >= NOTICES_MAX {
            self.dropped += 1;
            return;
        }
        self.notices.push(TimedNotice { time_s, severity: severity_name(n.severity), text: n.text });
    }
}

/// MAVLink's name of a severity, without its MAV_SEVERITY_ prefix.
pub fn severity_name(s: Severity) -> &'static str {
    match s {
        Severity::Critical => "CRITICAL",
        Severity::Error => "ERROR",
        Severity::Warning => "WARNING",
        Severity::Notice => "NOTICE",
        Severity::Info => "INFO",
    }
}

/// A mission item the vehicle refused while flying it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RefusedItem {
    pub seq: u16,
    pub time_s: f64,
    pub reason: String,
}

/// The altitude target of a navigation item, m AMSL.
fn item_altitude_m(item: &MissionCommand) -> Option<f64> {
    match *item {
        MissionCommand::Waypoint { altitude_m, .. }
        | MissionCommand::LoiterUnlimited { altitude_m, .. }
        | MissionCommand::LoiterTime { altitude_m, .. }
        | MissionCommand::LoiterTurns { altitude_m, .. } => Some(altitude_m),
        _ => None,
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
