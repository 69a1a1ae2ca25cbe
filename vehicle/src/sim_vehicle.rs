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

use autopilot::control::{ControllerKind, ControllerStats, SolveStatus};
pub use autopilot::pilot::builds::worker::Builds;
use autopilot::pilot::{Autopilot, AutopilotError, Observation};
use autopilot::vehicle::{
    names, BatteryFailsafe, CommandOutcome, FenceStatus, FlightMode, LandedState, MissionEnd, Notice, ParamTable, Severity,
    SystemHealth, Ticket, TrackedSetpoints, Vehicle, VehicleCommand, VehicleTelemetry,
};
use missions::{Mission, Start};
use sim::ground::GroundSettings;
use sim::{ActuatorCommand, Actuators, PlantError, Runway, State, Trim, Validity, World};

use crate::deadline::{DeadlineMonitor, DeadlineStats};
use crate::pilot::{BarePilot, OperatingPoint, Pilot, BARE_PARAMS};
use crate::schedule::Schedule;
pub use crate::setup::*;
use crate::sim_params;

/// Integration step of a served vehicle, s (the scenario files' default).
pub const STEP_S: f64 = 0.01;

/// Notices waiting for the driver (a bound for one that never polls).
const NOTICES_MAX: usize = 64;

/// Landing reports kept (a bound on memory for a vehicle served for days).
const LANDINGS_MAX: usize = 1000;

/// How long the vehicle reports MAV_STATE_CRITICAL after the plant left its validity, s.
pub const MODEL_LIMIT_CRITICAL_S: f64 = 10.0;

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
            imu: world.imu(),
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
                    aileron: 0.0,
                    rudder: 0.0,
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
            imu: self.world.imu(),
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
        let actuators = Actuators { controls: *self.world.plant().controls(), xi: self.world.plant().xi() };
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
        let actuators = Actuators { controls: r.controls, xi: self.world.plant().xi() };
        self.world.put_at(state, actuators);
        self.notify(Severity::Critical, format!("Model limit: {why}; reset to trim"));
    }
}

#[path = "contract.rs"]
mod contract;
