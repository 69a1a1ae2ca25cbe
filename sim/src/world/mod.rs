//! The world step: everything outside the autopilot, stepped by one function
//! whoever drives it (`morphsim serve`, `morphsim fly`, the tests).
//!
//! One step of [`World::step`] is, in order:
//! 1. the disturbance field sampled at the step's start ([`DisturbanceField`]):
//!    forces, and the local air's motion, turbulence and the wind shear's
//!    departure from the steady wind ([`crate::air`]),
//! 2. the plant (actuators with their injected faults, then the airframe, RK4),
//! 3. the steady wind carrying the air mass on ([`WindDrift`]),
//! 4. the ground track (ground velocity, distance flown over the ground),
//! 5. stall and departure judged on the truth ([`FlightEventMonitor`]) in the
//!    air, the stall and overspeed at the wing's angle and airspeed in the local flow; liftoff, touchdown and a hard touchdown from the plant's ground contact
//!    ([`crate::ground`]),
//! 6. the battery, drawn by the propulsion's electrical power at the applied
//!    throttle and the airspeed ([`crate::propulsion`]).
//!
//! On the runway the wheels hold the aircraft to the ground: the air mass does
//! not carry it, the plant's speed is over the ground along the nose, and the
//! wing meets it less the wind at the wing's height (a tailwind landing rolls at
//! its airspeed plus the tailwind). At touchdown the ground velocity along the
//! nose rolls on (the tyres take the part across it); at liftoff the ground
//! velocity less the wind is the air-mass velocity, the nose slipping from it.
//!
//! [`World::measure`] is the sensor layer on top: the truth at its ground
//! position with the sensors' seeded noise. The plant flies in the air mass;
//! everything the autopilot or an observer sees is over the ground.
//!
//! Time is an integer tick of a fixed step; nothing here reads a clock.

use thiserror::Error;

use crate::actuators::{ActuatorCommand, ActuatorFaults, Actuators};
use crate::air::{self, AeroVelocity, AirMotion, DrydenScales, Severity};
use crate::aircraft::Aircraft;
use crate::disturbance::{DisturbanceError, DisturbanceField, DisturbanceSpec};
use crate::dynamics::{density, Disturbance, State};
use crate::events::{EventSettings, EventSettingsError, FlightEvent, FlightEventMonitor, MAX_EVENTS_PER_STEP};
use crate::ground::{ContactEvent, GroundError, GroundSettings, WING_HEIGHT_M};
use crate::imu::{Imu, ImuReading, Motion};
use crate::lateral::WindDrift;
use crate::plant::{Plant, PlantError, Validity};
use crate::propulsion::{self, Battery, BatteryReading};
use crate::runway::{RunwayGeometry, RunwayMonitor, RunwayPosition, WheelsAt, MAX_RUNWAY_EVENTS_PER_STEP};
use crate::sensors::{SensorError, SensorNoise, Sensors};
use crate::sitl::{SimParamEffect, SimParamError, SimParams};
use crate::trim::Trim;

/// Mixed into the scenario's seed for the sensor noise, so that noise and gusts
/// draw from different streams.
const SENSOR_SEED: u64 = 0x5345_4e53;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum WorldError {
    #[error("integration step {0} s: must be finite and > 0")]
    Step(f64),
    #[error(transparent)]
    Disturbance(#[from] DisturbanceError),
    #[error(transparent)]
    Sensors(#[from] SensorError),
    #[error(transparent)]
    Events(#[from] EventSettingsError),
    #[error(transparent)]
    Ground(#[from] GroundError),
    #[error(transparent)]
    SimParam(SimParamError),
}

/// Most events one step can bring: the flight monitor's (a stall's, a departure's and
/// an overspeed's start or end), a liftoff or touchdown, a hard touchdown, the
/// battery's exhaustion, the runway's.
pub const EVENTS_PER_STEP: usize = MAX_EVENTS_PER_STEP + 3 + MAX_RUNWAY_EVENTS_PER_STEP;

/// The world around the autopilot: plant, disturbances, wind and sensors.
#[derive(Clone, Debug)]
pub struct World {
    plant: Plant,
    field: DisturbanceField,
    wind: WindDrift,
    sensors: Sensors,
    step_s: f64,
    tick: u64,
    /// The disturbance held over the last step.
    disturbance: Disturbance,
    /// The local air's motion held over the last step: turbulence and shear.
    air: AirMotion,
    ground_velocity_ne_mps: (f64, f64),
    ground_distance_m: f64,
    /// Stall and departure, judged on the truth after every step.
    monitor: FlightEventMonitor,
    /// The events of the last step.
    events: [Option<FlightEvent>; EVENTS_PER_STEP],
    /// The propulsion's battery, drawn every step.
    battery: Battery,
    /// The battery is used up: the motor is stopped for the rest of the run.
    battery_exhausted: bool,
    /// The runway's edges and the wheels judged against them (none: a ground without edges).
    runway: Option<RunwayMonitor>,
    /// The simulation's SIM_ parameters in force.
    sim_params: SimParams,
    /// The scenario's own disturbances and seed, under the ones SIM_ parameters add.
    scenario_disturbances: Vec<DisturbanceSpec>,
    scenario_seed: u64,
    /// Body rates and specific force of the last step ([`crate::imu`]).
    imu: Imu,
}

impl World {
    /// The world at a trim point, with the scenario's disturbances, drawing gusts
    /// and sensor noise from streams of `seed`; exact sensors and still air until set.
    pub fn at_trim(
        aircraft: Aircraft,
        trim: &Trim,
        step_s: f64,
        disturbances: &[DisturbanceSpec],
        seed: u64,
    ) -> Result<Self, WorldError> {
        Self::around(Plant::at_trim(aircraft, trim), step_s, disturbances, seed)
    }

    /// The world with the aircraft at rest on `runway`, pointing along its heading,
    /// disarmed-still: engine idle, brakes on.
    pub fn on_runway(
        aircraft: Aircraft,
        runway: &Runway,
        xi: f64,
        step_s: f64,
        disturbances: &[DisturbanceSpec],
        seed: u64,
    ) -> Result<Self, WorldError> {
        let mut plant = Plant::on_runway(aircraft, runway.ground, runway.elevation_m, runway.heading_rad, xi)?;
        plant.set_brakes(true);
        Self::around(plant, step_s, disturbances, seed)
    }

    fn around(plant: Plant, step_s: f64, disturbances: &[DisturbanceSpec], seed: u64) -> Result<Self, WorldError> {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(WorldError::Step(step_s));
        }
        let monitor = FlightEventMonitor::new(plant.aircraft(), EventSettings::default())?;
        let mut battery = Battery::full(&plant.aircraft().propulsion);
        // The draw at the start (a trim's cruise power), so the first step's trapezoid is right.
        battery.draw(
            &plant.aircraft().propulsion,
            propulsion::electrical_power_w(plant.aircraft(), plant.state(), plant.controls()),
            0.0,
        );
        let mut sim_params = SimParams::default();
        sim_params.set(crate::sitl::names::SIM_ISA_OFFSET, plant.aircraft().isa_offset_k).map_err(WorldError::SimParam)?;
        Ok(Self {
            battery,
            battery_exhausted: false,
            sim_params,
            scenario_disturbances: disturbances.to_vec(),
            scenario_seed: seed,
            imu: Imu::default(),
            ground_velocity_ne_mps: plant.state().velocity_ne(),
            plant,
            field: DisturbanceField::new(disturbances, seed)?,
            wind: WindDrift::default(),
            sensors: Sensors::new(SensorNoise::default(), seed ^ SENSOR_SEED)?,
            step_s,
            tick: 0,
            disturbance: Disturbance::default(),
            air: AirMotion::default(),
            ground_distance_m: 0.0,
            monitor,
            events: [None; EVENTS_PER_STEP],
            runway: None,
        })
    }

    /// The runway's edges from now on ([`crate::runway`]); `on_the_runway`: the
    /// aircraft stands at its takeoff end, about to roll.
    pub fn set_runway_geometry(&mut self, geometry: RunwayGeometry, on_the_runway: bool) {
        self.runway = Some(RunwayMonitor::new(geometry, on_the_runway));
    }

    /// The runway's edges, if set.
    pub fn runway_geometry(&self) -> Option<&RunwayGeometry> {
        self.runway.as_ref().map(RunwayMonitor::geometry)
    }

    /// The runway under a world in flight (its elevation, gear and friction).
    pub fn set_runway(&mut self, settings: GroundSettings, elevation_m: f64) -> Result<(), GroundError> {
        self.plant.set_ground(settings, elevation_m)
    }

    /// Wheel brakes on or off (they act only on the ground).
    pub fn set_brakes(&mut self, on: bool) {
        self.plant.set_brakes(on);
    }

    /// The wheels are on the runway.
    pub fn on_ground(&self) -> bool {
        self.plant.ground().on_ground()
    }

    /// Advances one step under `cmd`. A step the plant cannot take leaves the
    /// airframe, time and track as they were and says why (the gusts' random
    /// streams have moved on: the caller ends the flight or resets the airframe).
    pub fn step(&mut self, cmd: &ActuatorCommand) -> Result<Validity, PlantError> {
        let w = self.field.sample(self.time_s(), self.step_s);
        let was_on_ground = self.on_ground();
        let air = self.air_at(&self.plant.state().clone(), was_on_ground);
        let validity = self.plant.step_in_air(cmd, &w, &air, self.step_s)?;
        self.disturbance = w;
        self.air = air;
        let on_ground = self.on_ground();
        // The wheels roll over the ground; in the air the plant flies in the air mass.
        if was_on_ground != on_ground {
            if on_ground {
                self.plant.onto_wheels(self.wind.velocity_ne_mps);
            } else {
                self.plant.off_wheels(self.wind.velocity_ne_mps);
            }
            // The wind's part of the local air in the new frame (the gust's stays).
            let state = *self.plant.state();
            let (old, new) = (self.wind_over(&state, was_on_ground), self.wind_over(&state, on_ground));
            self.air.along_mps += new.along_mps - old.along_mps;
            self.air.side_mps += new.side_mps - old.side_mps;
            self.air.up_mps += new.up_mps - old.up_mps;
        }
        let [air_n, air_e, _] = self.plant.air_velocity_ned_mps();
        let air_ne = (air_n, air_e);
        if on_ground {
            self.ground_velocity_ne_mps = air_ne;
        } else {
            self.wind.step(self.step_s);
            self.ground_velocity_ne_mps = self.wind.ground_velocity(air_ne);
        }
        let (vn, ve) = self.ground_velocity_ne_mps;
        self.ground_distance_m += vn.hypot(ve) * self.step_s;
        self.imu.update(self.motion(), self.step_s);
        let aircraft = self.plant.aircraft();
        let power_w = propulsion::electrical_power_w(aircraft, self.plant.state(), self.plant.controls());
        self.battery.draw(&aircraft.propulsion, power_w, self.step_s);
        self.tick += 1;
        self.events = [None; EVENTS_PER_STEP];
        let time_s = self.time_s();
        let exhausted = (!self.battery_exhausted && self.battery.reading().remaining <= 0.0).then(|| {
            self.battery_exhausted = true;
            self.plant.set_faults(with_battery(*self.plant.faults(), true));
            FlightEvent::BatteryExhausted { consumed_mah: self.battery.reading().consumed_mah, time_s }
        });
        let (state, xi) = (*self.plant.state(), self.plant.xi());
        // The wing's angle and the airspeed of the local flow are what stall and overspeed.
        let aero = air::aero_velocity(state.airspeed, &self.air);
        let wing = State { alpha: state.alpha + aero.flow_angle_rad, airspeed: aero.airspeed_mps, ..state };
        let density_kgpm3 = density(self.plant.aircraft(), state.altitude);
        let flight = (!on_ground).then(|| self.monitor.observe(&wing, xi, density_kgpm3, self.step_s)).into_iter().flatten();
        let contact = self.plant.contact();
        // The runway sees the nose's heading and the airspeed the instruments read.
        let seen = self.aircraft_frame();
        let runway = self.runway.as_mut().map(|m| {
            let (north_m, east_m) = self.wind.ground_position(state.north, state.east);
            let wheels = WheelsAt {
                north_m,
                east_m,
                heading_rad: seen.heading,
                on_ground,
                touched_down: matches!(contact, Some(ContactEvent::Touchdown { .. })),
                lifted_off: matches!(contact, Some(ContactEvent::Liftoff { .. })),
                airspeed_mps: seen.airspeed,
            };
            m.observe(&wheels, time_s)
        });
        let at = self.runway.as_ref().map(|m| {
            let (north_m, east_m) = self.wind.ground_position(state.north, state.east);
            m.geometry().position_of(north_m, east_m, seen.heading)
        });
        let contact = contact.into_iter().flat_map(|c| contact_events(c, &self.plant, at, time_s)).flatten();
        let runway = runway.into_iter().flatten().flatten();
        for (slot, event) in self.events.iter_mut().zip(flight.chain(contact).chain(exhausted).chain(runway)) {
            *slot = Some(event);
        }
        Ok(validity)
    }

    /// The flight events (stall, departure, overspeed, liftoff, touchdown) of the last step.
    pub fn events(&self) -> impl Iterator<Item = FlightEvent> + '_ {
        self.events.iter().flatten().copied()
    }

    /// Stalled now (past the stall angle longer than the monitor's dwell).
    pub fn stalled(&self) -> bool {
        self.monitor.stalled()
    }

    /// Departed now (pitch control lost).
    pub fn departed(&self) -> bool {
        self.monitor.departed()
    }

    /// Past the never-exceed speed now.
    pub fn overspeed(&self) -> bool {
        self.monitor.overspeed()
    }

    /// The air's density at the aircraft now, kg/m^3: the day's (its temperature
    /// offset from ISA), what an air-data computer finds from static pressure and
    /// outside air temperature.
    pub fn air_density_kgpm3(&self) -> f64 {
        density(self.plant.aircraft(), self.plant.state().altitude)
    }

    /// What the sensors read now: the truth at its ground position, with noise.
    pub fn measure(&mut self) -> State {
        let mut state = self.sensors.measure(&self.aircraft_frame());
        (state.north, state.east) = self.wind.ground_position(state.north, state.east);
        state
    }

    /// The plant's state as the aircraft's instruments see it (the heading is
    /// where the nose points); on the wheels the airspeed of the wind over the wing.
    fn aircraft_frame(&self) -> State {
        let mut state = *self.plant.state();
        if self.on_ground() {
            state.airspeed = self.aero_velocity().airspeed_mps;
        }
        state
    }

    /// The attitude (the nose's heading) and the velocity over the ground now.
    fn motion(&self) -> Motion {
        let s = self.plant.state();
        let (vn, ve) = self.ground_velocity_ne_mps;
        let down = self.plant.air_velocity_ned_mps()[2];
        Motion { attitude_rad: [s.bank, s.theta, s.heading], velocity_ned_mps: [vn, ve, down] }
    }

    /// What the inertial sensors read over the last step: body rates and specific force.
    pub fn imu(&self) -> ImuReading {
        self.imu.reading()
    }

    /// Sideslip of the local flow, rad (positive: the air from the right), as a vane
    /// reads it: the rigid body's sideslip through the air mass and the flow's tilt
    /// by the local air moving across the path (a side gust; on the wheels the wind).
    pub fn sideslip_rad(&self) -> f64 {
        let along = self.plant.state().airspeed - self.air.along_mps;
        self.plant.lateral().sideslip_rad - self.air.side_mps.atan2(along)
    }

    /// The truth at its ground position (what an observer on the ground tracks).
    pub fn truth(&self) -> State {
        let mut state = self.aircraft_frame();
        (state.north, state.east) = self.wind.ground_position(state.north, state.east);
        state
    }

    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    pub fn aircraft(&self) -> &Aircraft {
        self.plant.aircraft()
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    pub fn time_s(&self) -> f64 {
        self.tick as f64 * self.step_s
    }

    /// The disturbance held over the last step.
    pub fn disturbance(&self) -> Disturbance {
        self.disturbance
    }

    /// Ground velocity, north and east, m/s.
    pub fn ground_velocity_ne_mps(&self) -> (f64, f64) {
        self.ground_velocity_ne_mps
    }

    pub fn groundspeed_mps(&self) -> f64 {
        self.ground_velocity_ne_mps.0.hypot(self.ground_velocity_ne_mps.1)
    }

    /// Distance flown over the ground, m.
    pub fn ground_distance_m(&self) -> f64 {
        self.ground_distance_m
    }

    /// A steady wind of `speed_mps` blowing from `from_rad` (clockwise from north).
    pub fn set_wind(&mut self, speed_mps: f64, from_rad: f64) {
        let before = self.wind.velocity_ne_mps;
        self.wind.set_from(speed_mps, from_rad);
        if !self.on_ground() {
            // The aircraft flies in the air mass: a new wind carries it, it does not accelerate it.
            let after = self.wind.velocity_ne_mps;
            self.imu.carry([after.0 - before.0, after.1 - before.1, 0.0]);
        }
    }

    /// The steady wind: the air's velocity over the ground (north, east), m/s.
    pub fn wind_ne_mps(&self) -> (f64, f64) {
        self.wind.velocity_ne_mps
    }

    /// What the battery monitor reads now.
    pub fn battery(&self) -> BatteryReading {
        self.battery.reading()
    }

    /// The battery's capacity from now on, mAh (BATT_CAPACITY); the charge used stays.
    pub fn set_battery_capacity_mah(&mut self, capacity_mah: f64) {
        self.battery.set_capacity_mah(&self.plant.aircraft().propulsion, capacity_mah);
    }

    /// Replaces the disturbances from now on (gusts restart from `seed`'s streams).
    pub fn set_disturbances(&mut self, specs: &[DisturbanceSpec], seed: u64) -> Result<(), DisturbanceError> {
        self.field = DisturbanceField::new(specs, seed)?;
        Ok(())
    }

    /// Injects (or clears) actuator faults from the next step on (a used-up
    /// battery keeps the motor stopped whatever they say).
    pub fn set_actuator_faults(&mut self, faults: ActuatorFaults) {
        self.plant.set_faults(with_battery(faults, self.battery_exhausted));
    }

    /// The battery is used up and the motor stopped.
    pub fn battery_exhausted(&self) -> bool {
        self.battery_exhausted
    }

    /// Changes the sensors' noise; the random stream goes on, so a run replays.
    pub fn set_sensor_noise(&mut self, noise: SensorNoise) -> Result<(), SensorError> {
        self.sensors.set_noise(noise)
    }

    /// The simulation's SIM_ parameters in force.
    pub fn sim_params(&self) -> &SimParams {
        &self.sim_params
    }

    /// Writes a SIM_ parameter and applies it from the next step: faults to the
    /// actuators and sensors, the steady wind, or the disturbances (the scenario's
    /// with the periodic one and the turbulence the parameters ask for, restarted
    /// from now). A refused write changes nothing.
    pub fn set_sim_param(&mut self, name: &str, value: f64) -> Result<SimParamEffect, SimParamError> {
        let spec = SimParams::spec(name).ok_or_else(|| SimParamError::Unknown(name.to_owned()))?;
        if spec.at_start_only && self.sim_params.get(name) != Some(value) {
            return Err(SimParamError::AtStartOnly { name: spec.name });
        }
        let mut next = self.sim_params.clone();
        let effect = next.set(name, value)?;
        match effect {
            SimParamEffect::Faults => {
                let faults = next.faults();
                self.set_sensor_noise(faults.noise).map_err(|source| SimParamError::Sensors { name: spec.name, source })?;
                self.set_actuator_faults(faults.actuators);
            }
            SimParamEffect::Wind => {
                let (speed_mps, from_rad) = next.wind();
                self.set_wind(speed_mps, from_rad);
            }
            SimParamEffect::Disturbances => {
                let now_s = self.time_s();
                let mut specs = self.scenario_disturbances.clone();
                specs.extend(next.periodic_disturbance(now_s));
                let sigma_w_mps = next.turbulence_sigma_mps();
                if sigma_w_mps > 0.0 {
                    specs.push(self.turbulence(sigma_w_mps, now_s));
                }
                self.set_disturbances(&specs, next.seed(self.scenario_seed))
                    .map_err(|source| SimParamError::Disturbance { name: spec.name, source })?;
            }
            SimParamEffect::Stored => {}
        }
        self.sim_params = next;
        Ok(effect)
    }

    /// The morph actuator's rate limit, xi per second.
    pub fn set_morph_rate(&mut self, rate_per_s: f64) {
        self.plant.aircraft_mut().actuators.morph_rate_max_per_s = rate_per_s;
    }

    /// Puts the airframe at `state`, in the air, with its actuators at `actuators`
    /// (a reset after leaving the model's validity); faults, runway, wind, time and
    /// the track stay.
    pub fn put_at(&mut self, state: State, actuators: Actuators) {
        self.plant.put_at(state, actuators);
        self.imu.reset();
    }

    /// Turbulence in the air of vertical-gust intensity `sigma_w_mps` at the
    /// current height: MIL-F-8785C moderate turbulence, its intensities scaled so
    /// that sigma_w is `sigma_w_mps` here (the scale holds as the height changes;
    /// none where the handbook has no moderate turbulence).
    pub fn turbulence(&self, sigma_w_mps: f64, start_s: f64) -> DisturbanceSpec {
        let table = DrydenScales::at(self.height_agl_m(), Severity::Moderate).sigma_w_mps;
        let scale = if table > 0.0 { sigma_w_mps / table } else { 0.0 };
        DisturbanceSpec::Turbulence { severity: Severity::Moderate, scale, start_s, end_s: f64::INFINITY }
    }

    /// Height above the runway, m.
    pub fn height_agl_m(&self) -> f64 {
        self.plant.state().altitude - self.plant.ground().elevation_m()
    }

    /// The local air's motion for the step from `state`: the field's turbulence
    /// (advanced by a step) and the wind ([`World::wind_over`]).
    fn air_at(&mut self, state: &State, on_ground: bool) -> AirMotion {
        let height = state.altitude - self.plant.ground().elevation_m() + WING_HEIGHT_M;
        let gust = self.field.sample_air(self.time_s(), self.step_s, state.airspeed, height);
        let wind = self.wind_over(state, on_ground);
        AirMotion {
            along_mps: gust.along_mps + wind.along_mps,
            side_mps: gust.side_mps + wind.side_mps,
            up_mps: gust.up_mps + wind.up_mps,
        }
    }

    /// The mean wind's part of the local air at `state`: in the air the shear's
    /// departure from the steady wind in the path's frame, on the wheels the wind
    /// at the wing's height over the runway in the nose's frame.
    fn wind_over(&self, state: &State, on_ground: bool) -> AirMotion {
        let height = state.altitude - self.plant.ground().elevation_m() + WING_HEIGHT_M;
        let (wn, we) = self.wind.velocity_ne_mps;
        // The path's direction through the air mass (on the wheels, the nose's).
        let [an, ae, _] = self.plant.air_velocity_ned_mps();
        let track = if on_ground || an.hypot(ae) == 0.0 { state.heading } else { ae.atan2(an) };
        let (sp, cp) = track.sin_cos();
        if on_ground {
            let (wn, we) = (air::shear_factor(height) * wn, air::shear_factor(height) * we);
            return AirMotion { along_mps: wn * cp + we * sp, side_mps: -wn * sp + we * cp, up_mps: 0.0 };
        }
        let deficit = air::shear_factor(height) - 1.0;
        if deficit == 0.0 || (wn == 0.0 && we == 0.0) {
            return AirMotion::default();
        }
        let (dn, de) = (deficit * wn, deficit * we);
        let (sg, cg) = state.flight_path_angle().sin_cos();
        let horizontal = dn * cp + de * sp;
        AirMotion { along_mps: horizontal * cg, side_mps: -dn * sp + de * cp, up_mps: -horizontal * sg }
    }

    /// The local air's motion held over the last step (turbulence and shear).
    pub fn air(&self) -> AirMotion {
        self.air
    }

    /// The velocity the wing meets now ([`crate::air::aero_velocity`]).
    pub fn aero_velocity(&self) -> AeroVelocity {
        air::aero_velocity(self.plant.state().airspeed, &self.air)
    }

    /// The wing's angle of attack including the gust now, rad.
    pub fn wing_alpha_rad(&self) -> f64 {
        self.plant.state().alpha + self.aero_velocity().flow_angle_rad
    }
}

/// Where a ground start puts the aircraft.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Runway {
    /// Elevation above mean sea level, m.
    pub elevation_m: f64,
    /// Direction the aircraft points along, rad clockwise from north.
    pub heading_rad: f64,
    pub ground: GroundSettings,
}

/// A contact change as flight events: liftoff, touchdown, and a hard touchdown too.
fn contact_events(contact: ContactEvent, plant: &Plant, runway: Option<RunwayPosition>, time_s: f64) -> [Option<FlightEvent>; 2] {
    match contact {
        ContactEvent::Liftoff { airspeed_mps, ground_roll_m } => {
            [Some(FlightEvent::Liftoff { airspeed_mps, ground_roll_m, xi: plant.xi(), time_s }), None]
        }
        ContactEvent::Touchdown { sink_rate_mps, airspeed_mps, pitch_rad, hard } => {
            let touchdown = FlightEvent::Touchdown { sink_rate_mps, airspeed_mps, pitch_rad, runway, time_s };
            let limit_mps = plant.ground().settings().hard_touchdown_sink_mps;
            [Some(touchdown), hard.then_some(FlightEvent::HardTouchdown { sink_rate_mps, limit_mps, time_s })]
        }
    }
}

/// `faults` with the motor stopped when the battery is used up (its ESC cuts off:
/// the throttle actuator moves to idle, which the autopilot sees as an engine failure).
fn with_battery(faults: ActuatorFaults, exhausted: bool) -> ActuatorFaults {
    if exhausted {
        ActuatorFaults { throttle_max: 0.0, ..faults }
    } else {
        faults
    }
}

#[cfg(test)]
mod tests;
