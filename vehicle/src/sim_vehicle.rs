//! The vehicle: the world ([`sim::World`]: plant, actuators and their faults,
//! sensors, disturbances, wind) flown by its [`Pilot`], stepped together at a
//! fixed step by [`SimVehicle::step`]. One type for every driver: `morphsim serve`
//! paces it against the wall clock, `morphsim fly` and `sweep` step it as fast as
//! they go, the tests step it by hand. What differs between them is configuration
//! ([`VehicleSetup`]: the pilot, the step, what happens on leaving the model's
//! validity), not code.
//!
//! Each step: the scenario's faults that fall due are written as parameters; the
//! pilot answers the observation (the sensors at the end of the last step) with a
//! command, to which the schedule's input offsets are added; the world steps; its
//! events become notices; the sensors are read for the next step.
//!
//! The vehicle owns the simulation's SIM_ parameters ([`crate::sim_params`]) and
//! applies them to the world: `SIM_DIST_*` (the paper's periodic disturbance,
//! started when enabled), `SIM_WIND_SPD` and `SIM_WIND_DIR` (a steady wind, from
//! that direction as ArduPilot's SITL has it; a scenario's `[wind]` sets them at
//! start), `SIM_WIND_TURB` with `SIM_SEED` (turbulence). `MORPH_RATE` is the
//! autopilot's parameter; the vehicle gives it to the morph actuator.
//! `BATT_CAPACITY` sizes the propulsion battery ([`sim::propulsion`]).
//!
//! Injected faults (`SIM_FLT_*`, `SIM_*_RND`, see [`crate::faults`]) reach the
//! vehicle one way, as parameter writes (a ground station's PARAM_SET, the
//! bridge's MAV_CMD_INJECT_FAILURE, a scenario's `[[fault]]`), and act where they
//! would on an aircraft: actuator faults in the world's actuator model, sensor
//! noise in its sensor layer, a solver fault in the autopilot's controller. The
//! autopilot is not told; it notices what it can.
//!
//! Stall and departure ([`sim::events`]) and leaving the model's validity are
//! the world's typed events: each sends a CRITICAL notice (a STATUSTEXT) and
//! makes the vehicle's health critical (MAV_STATE_CRITICAL) while it lasts.
//!
//! The deadline monitor ([`crate::deadline`]) times every control step against
//! the sample time divided by the pace the driver announced ([`Vehicle::set_pace`]).
//! A controller build inside the step (a refit, [`Builds::Inline`]) is timed with
//! it; `serve` builds on the autopilot's builder thread ([`Builds::Threaded`]) so
//! that the step stays within its budget, `fly` and the lockstep tests inline so
//! that a run replays bit for bit.
//!
//! A bare pilot ([`PilotSetup::Bare`]) takes parameter writes of what it reads and
//! refuses every other command with the reason.

use std::time::Instant;

use autopilot::control::{ControllerKind, ControllerSettings, ControllerStats, SolveStatus};
pub use autopilot::pilot::builds::worker::Builds;
use autopilot::pilot::{Autopilot, AutopilotError, Observation};
use autopilot::vehicle::{
    names, BatteryFailsafe, CommandOutcome, FenceStatus, FlightMode, Home, LandedState, MissionEnd, Notice, ParamTable, Severity,
    SystemHealth, Ticket, TrackedSetpoints, Vehicle, VehicleCommand, VehicleTelemetry,
};
use missions::{HomeLocation, Mission, Scenario, Start, Timetable};
use sim::disturbance::DisturbanceSpec;
use sim::ground::GroundSettings;
use sim::lpv::LpvModel;
use sim::{ActuatorCommand, Actuators, Aircraft, PlantError, Runway, State, Trim, Validity, World};

use crate::deadline::{DeadlineMonitor, DeadlineStats};
use crate::pilot::{BarePilot, OperatingPoint, Pilot, BARE_PARAMS};
use crate::schedule::Schedule;
use crate::sim_params;

/// Integration step of a served vehicle, s (the scenario files' default).
pub const STEP_S: f64 = 0.01;

/// Notices waiting for the driver (a bound for one that never polls).
const NOTICES_MAX: usize = 64;

/// Landing reports kept (a bound on memory for a vehicle served for days).
const LANDINGS_MAX: usize = 1000;

/// How long the vehicle reports MAV_STATE_CRITICAL after the plant left its validity, s.
pub const MODEL_LIMIT_CRITICAL_S: f64 = 10.0;

/// What the vehicle does when the plant leaves the model's validity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OnLeavingValidity {
    /// Put the aircraft back at the trim of its reference and fly on, saying so
    /// (a served vehicle: the ground station stays connected to something).
    #[default]
    ResetToTrim,
    /// Stop: the world no longer moves and [`SimVehicle::ended`] says why (a
    /// headless flight, whose record ends there).
    End,
}

/// Who flies the vehicle.
#[derive(Clone, Debug, Default)]
pub enum PilotSetup {
    /// The autopilot, with the controller `CTRL_TYPE` selects.
    #[default]
    Autopilot,
    /// One controller at the initial condition's operating point, with these
    /// settings, on this model ([`crate::pilot`]).
    Bare { kind: ControllerKind, settings: Box<ControllerSettings>, lpv: Box<LpvModel> },
}

/// Where and how the vehicle starts.
#[derive(Clone, Debug)]
pub struct VehicleSetup {
    pub pilot: PilotSetup,
    /// The scenario's morph ramps, input offsets and faults, played at their ticks.
    pub timetable: Timetable,
    pub aircraft: Aircraft,
    pub altitude_m: f64,
    pub airspeed_mps: f64,
    pub xi: f64,
    /// Flight-path angle of the initial trim, rad.
    pub flight_path_rad: f64,
    pub disturbances: Vec<DisturbanceSpec>,
    pub seed: u64,
    pub home: Home,
    /// The runway's length and width from home along its heading, and the
    /// touchdown's alignment limit ([`sim::runway`]).
    pub runway: sim::runway::RunwaySize,
    /// In the air at the initial condition, armed; or on the runway at home, disarmed.
    pub start: Start,
    /// Mission loaded at start (a scenario's `mission_file`), checked like an upload.
    pub mission: Option<Mission>,
    /// Steady wind at start (a scenario's `[wind]`): `SIM_WIND_SPD`, `SIM_WIND_DIR`.
    pub wind: Option<missions::scenario::Wind>,
    /// Parameters written before the autopilot is built (the autopilot's and SIM_
    /// ones), as PARAM_SETs would be.
    pub params: Vec<(String, f64)>,
    /// Integration step, s.
    pub step_s: f64,
    pub on_leaving_validity: OnLeavingValidity,
    /// Where controller builds run ([`Builds::Inline`]: at the request, replayable;
    /// [`Builds::Threaded`]: off the control step, for a vehicle paced in real time).
    /// The autopilot's first controller is built inline either way.
    pub builds: Builds,
}

impl VehicleSetup {
    /// The paper's start: 5000 m, 40 m/s, xi = 0.
    pub fn paper(aircraft: Aircraft) -> Self {
        Self {
            pilot: PilotSetup::Autopilot,
            timetable: Timetable::default(),
            aircraft,
            altitude_m: 5000.0,
            airspeed_mps: 40.0,
            xi: 0.0,
            flight_path_rad: 0.0,
            disturbances: Vec::new(),
            seed: 0,
            home: Home::default(),
            runway: sim::runway::RunwaySize::default(),
            start: Start::Air,
            mission: None,
            wind: None,
            params: Vec::new(),
            step_s: STEP_S,
            on_leaving_validity: OnLeavingValidity::ResetToTrim,
            builds: Builds::Inline,
        }
    }

    /// The start of a scenario file, flown by the autopilot ([`Self::pilot`] makes
    /// it a bare controller's), its timetable played by the vehicle.
    pub fn from_scenario(aircraft: Aircraft, scenario: &Scenario) -> Self {
        Self {
            pilot: PilotSetup::Autopilot,
            timetable: Timetable::of(scenario),
            aircraft: scenario.atmosphere.aircraft_on_the_day(&aircraft),
            altitude_m: scenario.initial.altitude_m,
            airspeed_mps: scenario.initial.airspeed_mps,
            xi: scenario.initial.xi,
            flight_path_rad: scenario.initial.flight_path_deg.to_radians(),
            disturbances: scenario.disturbance.clone(),
            seed: scenario.seed,
            home: scenario_home(scenario),
            runway: scenario.runway,
            start: scenario.start,
            mission: scenario.mission(),
            wind: scenario.wind,
            params: scenario.params.iter().map(|(k, v)| (k.clone(), *v)).collect(),
            step_s: scenario.integration.step_s,
            on_leaving_validity: OnLeavingValidity::ResetToTrim,
            builds: Builds::Inline,
        }
    }
}

/// Home of a scenario: its `home` key, else its mission file's planned home (where
/// relative altitudes count from), else the default.
pub fn scenario_home(scenario: &Scenario) -> Home {
    if let Some(h) = scenario.home {
        return home_at(&h);
    }
    match scenario.mission.as_ref().and_then(|m| m.home) {
        Some(h) => Home { lat_deg: h.lat_deg, lon_deg: h.lon_deg, altitude_amsl_m: h.altitude_m, ..Home::default() },
        None => Home::default(),
    }
}

/// Home from ArduPilot SITL's `LAT,LON,ALT_M,HEADING_DEG`.
pub fn home_at(h: &HomeLocation) -> Home {
    Home {
        lat_deg: h.lat_deg,
        lon_deg: h.lon_deg,
        altitude_amsl_m: h.altitude_m,
        heading_rad: h.heading_deg.to_radians().rem_euclid(std::f64::consts::TAU),
    }
}

/// Above home, the autopilot's first controller is built for the takeoff's end:
/// the operating point it takes over at, m.
const GROUND_START_TRIM_ABOVE_HOME_M: f64 = 100.0;

#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    #[error("no trim at the initial condition: {0}")]
    Trim(#[from] sim::TrimError),
    #[error(transparent)]
    Autopilot(#[from] AutopilotError),
    #[error(transparent)]
    World(#[from] sim::WorldError),
    #[error(transparent)]
    Disturbance(#[from] sim::disturbance::DisturbanceError),
    #[error("parameter {0}")]
    SimParam(#[from] sim::sitl::SimParamError),
    #[error("{0}")]
    Mission(String),
    #[error("parameter {0}")]
    Param(String),
    #[error("{0}")]
    Setup(String),
    #[error("controller: {0}")]
    Controller(#[from] autopilot::control::ControlError),
}

/// What the last step did, for a driver that records it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// The controller ran this step.
    pub ran_controller: bool,
    /// Wall time of the last controller step, s.
    pub solve_time_s: f64,
    /// Outcome of the last controller step.
    pub status: SolveStatus,
    /// The plant's word on the step.
    pub validity: Validity,
    /// What was sent to the actuators: the pilot's command plus the schedule's offsets.
    pub command: ActuatorCommand,
}

pub struct SimVehicle {
    world: World,
    pilot: Pilot,
    /// The autopilot's parameters (same indices, mirrored) followed by the SIM_ ones.
    params: ParamTable,
    /// How many of [`Self::params`] are the autopilot's (the rest are SIM_).
    autopilot_params: usize,
    schedule: Schedule,
    setup: VehicleSetup,
    notices: std::collections::VecDeque<Notice>,
    /// Times the plant left its validity and was put back at trim.
    resets: u64,
    /// Why the flight ended ([`OnLeavingValidity::End`]).
    ended: Option<PlantError>,
    /// When the plant last left its validity.
    model_limit_at_s: Option<f64>,
    /// The measurement the next step will fly on (commands between steps see it too).
    last_obs: Observation,
    last_step: StepInfo,
    deadline: DeadlineMonitor,
    /// Speed-up the driver paces the steps at (1 in real time).
    pace: f64,
    /// Touchdowns of the autopilot's landings, in order.
    landings: Vec<LandingReport>,
}

/// Where and how a landing's wheels met the runway: the plant's touchdown (its
/// sink rate is the ground model's) against the point the autopilot aimed at.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LandingReport {
    pub time_s: f64,
    /// Sink rate at the touchdown, m/s.
    pub sink_rate_mps: f64,
    pub airspeed_mps: f64,
    /// Horizontal distance of the touchdown from the aim point, m.
    pub distance_from_aim_m: f64,
    /// Its share along the heading (positive: long) and across it (positive: right), m.
    pub long_m: f64,
    pub right_m: f64,
    /// Harder than the gear's limit sink rate.
    pub hard: bool,
}

impl std::fmt::Display for LandingReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // One STATUSTEXT (50 characters).
        write!(
            f,
            "Landed {:.1}m from aim, {:.1} right, sink {:.2}m/s",
            self.distance_from_aim_m, self.right_m, self.sink_rate_mps
        )
    }
}

impl SimVehicle {
    pub fn new(mut setup: VehicleSetup) -> Result<Self, VehicleError> {
        // The day's temperature is a start condition of the aircraft and its models.
        if let Some((_, offset_c)) = setup.params.iter().rev().find(|(n, _)| n == names::SIM_ISA_OFFSET) {
            let mut day = sim::sitl::SimParams::default();
            day.set(names::SIM_ISA_OFFSET, *offset_c).map_err(|e| VehicleError::Param(e.to_string()))?;
            setup.aircraft.isa_offset_k = day.isa_offset_k();
        }
        let ground_start = setup.start == Start::Ground;
        let bare = matches!(setup.pilot, PilotSetup::Bare { .. });
        if bare && ground_start {
            return Err(VehicleError::Setup("a bare controller flies from the air: a ground start needs the autopilot".into()));
        }
        if !bare && setup.timetable.commands_morph() {
            return Err(VehicleError::Setup(
                "[[morph]] schedules a bare controller's morph; the autopilot morphs on commands (DO_SET_ACTUATOR items)".into(),
            ));
        }
        // A ground start builds its controller for level flight a little above home.
        let (trim_altitude_m, trim_path_rad) = if ground_start {
            (setup.home.altitude_amsl_m + GROUND_START_TRIM_ABOVE_HOME_M, 0.0)
        } else {
            (setup.altitude_m, setup.flight_path_rad)
        };
        let mut trim = sim::trim(&setup.aircraft, setup.airspeed_mps, trim_altitude_m, setup.xi, trim_path_rad)?;
        trim.state.heading = setup.home.heading_rad.rem_euclid(std::f64::consts::TAU);
        let mut autopilot_params = ParamTable::with_defaults();
        let autopilot_param_count = autopilot_params.len();
        let mut params = sim_params::vehicle_table(&autopilot_params);
        params
            .set_by_name(names::BATT_CAPACITY, setup.aircraft.propulsion.capacity_mah.round())
            .map_err(|e| VehicleError::Param(format!("{}: aircraft file's capacity: {e}", names::BATT_CAPACITY)))?;
        params
            .set_by_name(names::SIM_ISA_OFFSET, setup.aircraft.isa_offset_k)
            .map_err(|e| VehicleError::Param(format!("{}: the day's offset: {e}", names::SIM_ISA_OFFSET)))?;
        for (name, value) in &setup.params {
            let autopilot_param = autopilot_params.index_of(name).is_some();
            if bare && autopilot_param && !BARE_PARAMS.contains(&name.as_str()) {
                return Err(VehicleError::Param(format!(
                    "{name}: a bare controller reads only {} of the autopilot's parameters ([controller] sets the controller)",
                    BARE_PARAMS.join(", ")
                )));
            }
            let table = if autopilot_param { &mut autopilot_params } else { &mut params };
            table.set_by_name(name, *value).map_err(|e| VehicleError::Param(format!("{name} = {value}: {e}")))?;
        }
        let pilot = match &setup.pilot {
            PilotSetup::Autopilot => {
                let mut autopilot = Autopilot::new(setup.aircraft.clone(), autopilot_params, &trim)?;
                autopilot.set_builds(setup.builds);
                autopilot.set_home(setup.home);
                if let Some(mission) = &setup.mission {
                    if let Some(reason) = autopilot.set_mission(mission.clone()).reason() {
                        return Err(VehicleError::Mission(reason.to_owned()));
                    }
                }
                if ground_start {
                    autopilot.start_on_ground();
                }
                Pilot::Autopilot(Box::new(autopilot))
            }
            PilotSetup::Bare { kind, settings, lpv } => {
                if setup.mission.is_some() {
                    return Err(VehicleError::Setup("a bare controller flies no mission".into()));
                }
                for (i, (_, value)) in autopilot_params.iter().enumerate() {
                    let _ = params.set(i, value);
                }
                let point = OperatingPoint {
                    airspeed_mps: setup.airspeed_mps,
                    altitude_m: setup.altitude_m,
                    flight_path_rad: setup.flight_path_rad,
                };
                let bare = BarePilot::new(*kind, settings, lpv, &setup.aircraft, point, &trim, &params)?;
                Pilot::Bare(Box::new(bare))
            }
        };
        let ground = GroundSettings::default();
        let mut world = if ground_start {
            let runway = Runway { elevation_m: setup.home.altitude_amsl_m, heading_rad: setup.home.heading_rad, ground };
            World::on_runway(setup.aircraft.clone(), &runway, setup.xi, setup.step_s, &setup.disturbances, setup.seed)?
        } else {
            let mut world = World::at_trim(setup.aircraft.clone(), &trim, setup.step_s, &setup.disturbances, setup.seed)?;
            world.set_runway(ground, setup.home.altitude_amsl_m).map_err(sim::WorldError::from)?;
            world
        };
        let geometry = sim::runway::RunwayGeometry::new(setup.runway, setup.home.heading_rad)
            .map_err(|e| VehicleError::Setup(e.to_string()))?;
        world.set_runway_geometry(geometry, ground_start);
        let last_obs = Observation {
            time_s: 0.0,
            state: world.truth(),
            xi: world.plant().xi(),
            throttle_applied: world.plant().controls().throttle,
            elevator_applied: world.plant().controls().elevator,
            on_ground: world.on_ground(),
            battery: world.battery(),
            ground_velocity_ne_mps: world.ground_velocity_ne_mps(),
            air_density_kgpm3: world.air_density_kgpm3(),
        };
        let mut vehicle = Self {
            world,
            pilot,
            params,
            autopilot_params: autopilot_param_count,
            schedule: Schedule::new(setup.timetable.clone()),
            notices: std::collections::VecDeque::new(),
            resets: 0,
            ended: None,
            model_limit_at_s: None,
            last_obs,
            last_step: StepInfo {
                ran_controller: false,
                solve_time_s: 0.0,
                status: SolveStatus::NotRun,
                validity: Validity::Valid,
                command: ActuatorCommand {
                    elevator: trim.controls.elevator,
                    throttle: trim.controls.throttle,
                    xi: setup.xi,
                    bank: 0.0,
                },
            },
            deadline: DeadlineMonitor::default(),
            pace: 1.0,
            landings: Vec::new(),
            setup,
        };
        vehicle.sync_autopilot_params();
        if let Some(w) = vehicle.setup.wind {
            // As parameters, so a ground station sees and changes them.
            vehicle.set_param_by_name(names::SIM_WIND_SPD, w.speed_mps)?;
            vehicle.set_param_by_name(names::SIM_WIND_DIR, w.from_deg.rem_euclid(360.0))?;
        }
        vehicle.apply_sim_params()?;
        vehicle.apply_faults();
        // Faults set before the start are in force from it, without a notice.
        vehicle.notices.clear();
        Ok(vehicle)
    }

    /// Writes a parameter as a PARAM_SET would, naming it when refused.
    pub fn set_param_by_name(&mut self, name: &str, value: f64) -> Result<(), VehicleError> {
        let index = self.params.index_of(name).ok_or_else(|| VehicleError::Param(format!("{name}: no such parameter")))?;
        match self.command(VehicleCommand::SetParam { index, value }).reason() {
            Some(reason) => Err(VehicleError::Param(format!("{name} = {value}: {reason}"))),
            None => Ok(()),
        }
    }

    pub fn time_s(&self) -> f64 {
        self.world.time_s()
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    pub fn plant(&self) -> &sim::Plant {
        self.world.plant()
    }

    /// The autopilot, when it flies the vehicle (not a bare controller).
    pub fn autopilot(&self) -> Option<&Autopilot> {
        self.pilot.autopilot()
    }

    fn autopilot_mut(&mut self) -> Option<&mut Autopilot> {
        match &mut self.pilot {
            Pilot::Autopilot(a) => Some(a),
            Pilot::Bare(_) => None,
        }
    }

    pub fn pilot(&self) -> &Pilot {
        &self.pilot
    }

    /// The trim the pilot's controller regulates to now.
    pub fn reference(&self) -> &Trim {
        self.pilot.reference()
    }

    /// The next mission item the autopilot refused while flying it, oldest first.
    pub fn poll_refused_item(&mut self) -> Option<autopilot::pilot::RefusedItem> {
        self.autopilot_mut()?.poll_refused_item()
    }

    /// The morph command now: the autopilot's, or the bare pilot's schedule at this time.
    pub fn xi_command(&self) -> f64 {
        match &self.pilot {
            Pilot::Autopilot(a) => a.xi_command(),
            Pilot::Bare(_) => self.schedule.at(self.world.time_s()).xi_command,
        }
    }

    pub fn sample_time_s(&self) -> f64 {
        self.pilot.sample_time_s()
    }

    pub fn controller_kind(&self) -> ControllerKind {
        self.pilot.controller_kind()
    }

    pub fn controller_stats(&self) -> ControllerStats {
        self.pilot.controller_stats()
    }

    /// What the last step did.
    pub fn last_step(&self) -> StepInfo {
        self.last_step
    }

    /// Why the flight ended, once the plant left its validity under
    /// [`OnLeavingValidity::End`].
    pub fn ended(&self) -> Option<PlantError> {
        self.ended
    }

    /// What the autopilot measures now: the world's sensors at the ground position.
    fn observe(&mut self) -> Observation {
        Observation {
            time_s: self.world.time_s(),
            state: self.world.measure(),
            xi: self.world.plant().xi(),
            throttle_applied: self.world.plant().controls().throttle,
            elevator_applied: self.world.plant().controls().elevator,
            on_ground: self.world.on_ground(),
            battery: self.world.battery(),
            ground_velocity_ne_mps: self.world.ground_velocity_ne_mps(),
            air_density_kgpm3: self.world.air_density_kgpm3(),
        }
    }

    /// The autopilot's health, made critical while the world says the aircraft is
    /// stalled or departed, and for [`MODEL_LIMIT_CRITICAL_S`] after the plant left
    /// its validity: the ground station must see what the verdict would say.
    pub fn health(&self) -> SystemHealth {
        let recent_limit = self.model_limit_at_s.is_some_and(|t| self.world.time_s() - t < MODEL_LIMIT_CRITICAL_S);
        if self.world.stalled() || self.world.departed() || self.world.overspeed() || recent_limit || self.ended.is_some() {
            SystemHealth::Critical
        } else {
            self.pilot.health()
        }
    }

    /// The touchdowns of the autopilot's landings so far.
    pub fn landings(&self) -> &[LandingReport] {
        &self.landings
    }

    /// Reports a touchdown of the world against the autopilot's aim point, if it was landing.
    fn report_landing(&mut self, event: &sim::events::FlightEvent) {
        let sim::events::FlightEvent::Touchdown { sink_rate_mps, airspeed_mps, time_s, .. } = *event else { return };
        let Some((aim, _)) = self.autopilot().and_then(Autopilot::landing_aim) else { return };
        let s = self.world.truth();
        let (dn, de) = (s.north - aim.north, s.east - aim.east);
        let (sh, ch) = s.heading.sin_cos();
        let report = LandingReport {
            time_s,
            sink_rate_mps,
            airspeed_mps,
            distance_from_aim_m: dn.hypot(de),
            long_m: dn * ch + de * sh,
            right_m: -dn * sh + de * ch,
            hard: sink_rate_mps > self.world.plant().ground().settings().hard_touchdown_sink_mps,
        };
        self.notify(if report.hard { Severity::Critical } else { Severity::Info }, report.to_string());
        if self.landings.len() < LANDINGS_MAX {
            self.landings.push(report);
        }
    }

    /// Puts the aircraft at `state` with the actuators where they are, as a gust or
    /// an upset would leave it: the next step flies from there.
    pub fn put_at(&mut self, state: State) {
        let actuators = Actuators {
            controls: *self.world.plant().controls(),
            xi: self.world.plant().xi(),
            bank_command: self.world.plant().bank_command(),
        };
        self.world.put_at(state, actuators);
        self.last_obs = self.observe();
    }

    /// Times the plant left its validity and was put back at trim (a real aircraft
    /// would have been lost each time).
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// The deadline monitor's numbers so far (control steps timed, misses, percentiles).
    pub fn deadline_stats(&self) -> DeadlineStats {
        self.deadline.stats()
    }

    /// Copies the autopilot's parameter values (it changes some itself: MORPH_XI
    /// as xi is commanded, CTRL_TYPE in a controller emergency) into the vehicle's table.
    fn sync_autopilot_params(&mut self) {
        let Pilot::Autopilot(autopilot) = &self.pilot else { return };
        for (i, (_, value)) in autopilot.params().iter().enumerate() {
            let _ = self.params.set(i, value);
        }
    }

    /// Gives the pilot the solver fault the world's parameters hold, and says which
    /// faults are in force.
    fn apply_faults(&mut self) {
        let f = self.world.sim_params().faults();
        self.pilot.set_solver_fault(f.solver);
        self.notify(Severity::Warning, format!("SIM faults: {}", f.describe()));
    }

    /// What AUTO does after the mission's last item (see [`Autopilot::set_mission_end`]).
    pub fn set_mission_end(&mut self, end: MissionEnd) {
        if let Some(a) = self.autopilot_mut() {
            a.set_mission_end(end);
        }
    }

    /// Where controller builds run from now on (see [`Autopilot::set_builds`]): a
    /// driver that writes start-up parameters inline, then flies threaded.
    pub fn set_builds(&mut self, builds: Builds) {
        if let Some(a) = self.autopilot_mut() {
            a.set_builds(builds);
        }
    }

    /// Loads a mission (see [`Autopilot::set_mission`]).
    pub fn set_mission(&mut self, mission: Mission) -> CommandOutcome {
        match self.autopilot_mut() {
            Some(a) => a.set_mission(mission),
            None => CommandOutcome::denied("a bare controller flies no mission"),
        }
    }

    /// Makes item `seq` current (see [`Autopilot::set_current_item`]).
    pub fn set_current_item(&mut self, seq: u16) -> CommandOutcome {
        match self.autopilot_mut() {
            Some(a) => a.set_current_item(seq),
            None => CommandOutcome::denied("a bare controller flies no mission"),
        }
    }

    /// Hands the SIM_ parameters of the table that differ from the world's to the
    /// world (at start: the setup's writes and the scenario's wind), with the morph
    /// rate and the battery's capacity.
    fn apply_sim_params(&mut self) -> Result<(), sim::sitl::SimParamError> {
        if let Some(a) = self.autopilot() {
            self.world.set_morph_rate(a.morph_rate());
        }
        if let Some(capacity_mah) = self.params.get(names::BATT_CAPACITY) {
            self.world.set_battery_capacity_mah(capacity_mah);
        }
        for spec in &sim::sitl::SPECS {
            let value = self.params.get(spec.name);
            if let Some(value) = value.filter(|v| Some(*v) != self.world.sim_params().get(spec.name)) {
                self.world.set_sim_param(spec.name, value)?;
            }
        }
        Ok(())
    }

    /// A SIM_ parameter write: the world checks and applies it; the table mirrors it.
    fn set_sim_param(&mut self, index: usize, value: f64) -> CommandOutcome {
        let Some(name) = self.params.descriptor(index).map(|d| d.name) else {
            return CommandOutcome::denied(format!("no parameter {index}"));
        };
        if let Err(e) = self.params.descriptor(index).map_or(Ok(()), |d| d.check(value)) {
            return CommandOutcome::denied(e.to_string());
        }
        if name == names::BATT_CAPACITY {
            self.world.set_battery_capacity_mah(value);
        } else if crate::stored_params::is_stored(name) {
            // Stored only (SYSID_THISMAV applies at the next start).
        } else {
            match self.world.set_sim_param(name, value) {
                Ok(sim::sitl::SimParamEffect::Faults) => {
                    let _ = self.params.set(index, value);
                    self.apply_faults();
                    return CommandOutcome::Accepted;
                }
                Ok(_) => {}
                Err(e) => return CommandOutcome::denied(e.to_string()),
            }
        }
        let _ = self.params.set(index, value);
        CommandOutcome::Accepted
    }

    /// Writes the scenario's faults that fall due at `time_s`, as parameter writes.
    fn write_due_faults(&mut self, time_s: f64) {
        while let Some((i, spec)) = self.schedule.take_due_fault(time_s) {
            let spec = *spec;
            for (name, value) in crate::faults::param_writes(&spec) {
                if let Err(e) = self.set_param_by_name(name, value) {
                    self.notify(Severity::Error, format!("Scenario fault {i} ({:?}) refused: {e}", spec.kind));
                }
            }
        }
    }

    fn notify(&mut self, severity: Severity, text: String) {
        if self.notices.len() >= NOTICES_MAX {
            self.notices.pop_front();
        }
        self.notices.push_back(Notice { severity, text });
    }

    /// Puts the aircraft back at the trim of its reference after the plant left
    /// its validity (a real vehicle would have crashed; a simulator flies on and says so).
    fn reset_to_trim(&mut self, why: &PlantError) {
        self.resets += 1;
        self.model_limit_at_s = Some(self.world.time_s());
        let r: Trim = *self.pilot.reference();
        // Where it was, heading as it was, wings level at the reference's trim.
        let s = self.world.plant().state();
        let state = State { downrange: s.downrange, north: s.north, east: s.east, heading: s.heading, bank: 0.0, ..r.state };
        let actuators = Actuators { controls: r.controls, xi: self.world.plant().xi(), bank_command: 0.0 };
        self.world.put_at(state, actuators);
        self.notify(Severity::Critical, format!("Model limit: {why}; reset to trim"));
    }
}

impl Vehicle for SimVehicle {
    fn command(&mut self, command: VehicleCommand) -> CommandOutcome {
        if let VehicleCommand::SetParam { index, value } = command {
            if index >= self.autopilot_params {
                return self.set_sim_param(index, value);
            }
        }
        let obs = self.last_obs;
        match &mut self.pilot {
            Pilot::Autopilot(autopilot) => {
                let morph_rate = matches!(command, VehicleCommand::SetParam { index, .. }
                    if self.params.descriptor(index).is_some_and(|d| d.name == names::MORPH_RATE));
                let outcome = autopilot.command(command, &obs);
                if morph_rate && outcome == CommandOutcome::Accepted {
                    self.world.set_morph_rate(autopilot.morph_rate());
                }
                self.sync_autopilot_params();
                outcome
            }
            Pilot::Bare(_) => {
                // The bare pilot reads the vehicle's table: write first, undo if refused.
                let mut undo = None;
                if let VehicleCommand::SetParam { index, value } = command {
                    let takes = self.params.descriptor(index).is_some_and(|d| BARE_PARAMS.contains(&d.name));
                    if takes {
                        match self.params.set(index, value) {
                            Ok(old) => undo = Some((index, old)),
                            Err(e) => return CommandOutcome::denied(e.to_string()),
                        }
                    }
                }
                let outcome = self.pilot.command(command, &obs, &self.params);
                if let (Some((index, old)), false) = (undo, outcome == CommandOutcome::Accepted) {
                    let _ = self.params.set(index, old);
                }
                outcome
            }
        }
    }

    fn set_pace(&mut self, speedup: f64) {
        if speedup.is_finite() && speedup > 0.0 {
            self.pace = speedup;
        }
    }

    fn step(&mut self) {
        if self.ended.is_some() {
            return;
        }
        let t = self.world.time_s();
        let dt = self.world.step_s();
        self.write_due_faults(t);
        // Measured at the end of the last step (commands in between saw the same).
        let obs = self.last_obs;
        let now = self.schedule.at(t);
        let started = Instant::now();
        let out = self.pilot.step(&obs, dt, &now);
        if out.ran_controller {
            self.last_step.solve_time_s = started.elapsed().as_secs_f64();
            self.deadline.record(self.last_step.solve_time_s, self.pilot.sample_time_s() / self.pace, t);
        }
        self.last_step.ran_controller = out.ran_controller;
        self.last_step.status = out.status;
        let mut command = out.command;
        command.elevator += now.elevator_offset_rad;
        command.throttle += now.throttle_offset;
        self.last_step.command = command;
        // The parking brake holds a disarmed aircraft; the landing brakes on its rollout.
        self.world.set_brakes(self.pilot.braking());
        match self.world.step(&command) {
            Ok(v) => {
                self.last_step.validity = v;
                for i in 0..sim::world::EVENTS_PER_STEP {
                    let Some(event) = self.world.events().nth(i) else { break };
                    let severity = if event.is_critical() { Severity::Critical } else { Severity::Notice };
                    self.notify(severity, event.to_string());
                    self.report_landing(&event);
                }
            }
            Err(e) => match self.setup.on_leaving_validity {
                OnLeavingValidity::ResetToTrim => self.reset_to_trim(&e),
                OnLeavingValidity::End => {
                    self.ended = Some(e);
                    self.model_limit_at_s = Some(self.world.time_s());
                    self.notify(Severity::Critical, format!("Model limit: {e}; flight ended"));
                }
            },
        }
        self.sync_autopilot_params();
        self.last_obs = self.observe();
        self.pilot.after_step(&self.last_obs, &command, dt);
        while let Some(n) = self.autopilot_mut().and_then(Autopilot::poll_notice) {
            self.notify(n.severity, n.text);
        }
    }

    fn step_s(&self) -> f64 {
        self.world.step_s()
    }

    fn telemetry(&self) -> VehicleTelemetry {
        let s = self.world.truth();
        let c = self.world.plant().controls();
        let (lat_deg, lon_deg) = self.setup.home.position_ne(s.north, s.east);
        let (velocity_north_mps, velocity_east_mps) = self.world.ground_velocity_ne_mps();
        let ap = self.autopilot();
        let guidance = ap.and_then(Autopilot::guidance);
        let stats = self.pilot.controller_stats();
        let reference = self.pilot.reference();
        VehicleTelemetry {
            tick: self.world.tick(),
            time_s: self.world.time_s(),
            airspeed_mps: s.airspeed,
            groundspeed_mps: self.world.groundspeed_mps(),
            alpha_rad: s.alpha,
            theta_rad: s.theta,
            pitch_rate_radps: s.pitch_rate,
            altitude_amsl_m: s.altitude,
            climb_rate_mps: s.climb_rate_mps(),
            downrange_m: self.world.ground_distance_m(),
            roll_rad: s.bank,
            heading_rad: s.heading,
            velocity_north_mps,
            velocity_east_mps,
            lat_deg,
            lon_deg,
            nav_roll_rad: guidance.map_or(0.0, |g| g.bank_command),
            target_bearing_rad: guidance.map_or(s.heading, |g| g.target_bearing_rad),
            wp_distance_m: guidance.map_or(0.0, |g| g.distance_m),
            xtrack_error_m: guidance.map_or(0.0, |g| g.cross_track_m),
            xi: self.world.plant().xi(),
            xi_cmd: self.xi_command(),
            elevator_rad: c.elevator,
            throttle: c.throttle,
            bank_command_rad: self.world.plant().bank_command(),
            sticks: ap.map_or_else(Default::default, |a| a.sticks(self.world.time_s())),
            sticks_live: ap.is_some_and(|a| a.rc_live(self.world.time_s())),
            // A bare controller holds wings level at its operating point, as CRUISE does.
            mode: ap.map_or(FlightMode::Cruise, Autopilot::mode),
            armed: ap.is_none_or(Autopilot::armed),
            in_air: !self.world.on_ground(),
            landed_state: ap.map_or(LandedState::InAir, |a| a.landed_state(self.world.on_ground())),
            setpoints: ap.map_or(
                TrackedSetpoints {
                    altitude_amsl_m: reference.state.altitude,
                    airspeed_mps: reference.state.airspeed,
                    xi: self.xi_command(),
                },
                Autopilot::tracked_setpoints,
            ),
            controller: self.pilot.controller_kind(),
            ctrl_solve_time_s: self.last_step.solve_time_s,
            ctrl_deadline_misses: self.deadline.misses(),
            ctrl_load: self.deadline.load(),
            health: self.health(),
            ctrl_fail_count: ap.map_or(stats.failures + stats.fallbacks, Autopilot::controller_failures),
            ctrl_fast_path_share: stats.fast_path_share(),
            home: self.setup.home,
            // A bare controller flies no mission: the atmosphere's range.
            altitude_range_m: ap.map_or([sim::atmosphere::FLOOR_M, sim::atmosphere::CEILING_M], Autopilot::altitude_range_m),
            mission_seq: ap.map_or(0, Autopilot::current_item),
            mission_count: u16::try_from(self.mission().items.len()).unwrap_or(u16::MAX),
            guided_target: ap.and_then(Autopilot::guided_target),
            mission_complete: ap.is_some_and(Autopilot::mission_complete),
            battery: self.world.battery(),
            battery_failsafe: ap.map_or(BatteryFailsafe::None, Autopilot::battery_failsafe),
            wind_ne_mps: self.world.wind_ne_mps(),
            fence: ap.map_or_else(FenceStatus::default, Autopilot::fence_status),
        }
    }

    fn params(&self) -> &ParamTable {
        &self.params
    }

    fn poll_notice(&mut self) -> Option<Notice> {
        self.notices.pop_front()
    }

    fn mission(&self) -> &Mission {
        self.autopilot().map_or(&NO_MISSION, Autopilot::mission)
    }

    fn poll_reached(&mut self) -> Option<u16> {
        self.autopilot_mut()?.poll_reached()
    }

    fn poll_outcome(&mut self) -> Option<(Ticket, CommandOutcome)> {
        self.autopilot_mut()?.poll_outcome()
    }
}

/// The mission of a bare controller's vehicle.
static NO_MISSION: Mission = Mission { items: Vec::new() };
