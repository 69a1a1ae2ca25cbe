//! The plant: actuators, disturbance and dynamics stepped together with RK4.
//! Plain data in (actuator command, disturbance, step), truth state out.
//! In the air the airframe is the six-degree-of-freedom rigid body
//! ([`crate::rigid_body`]: the paper's longitudinal equations with sideslip, roll
//! and yaw, moved by ailerons and rudder); on the wheels it is the ground roll
//! ([`crate::ground`]), which rolls along the nose with the wings level.

use thiserror::Error;

use crate::actuators::{ActuatorCommand, ActuatorFaults, Actuators};
use crate::air::AirMotion;
use crate::aircraft::Aircraft;
use crate::atmosphere::{CEILING_M, FLOOR_M};
use crate::dynamics::{Controls, Disturbance, State, StateVector};
use crate::ground::{ContactEvent, Ground, GroundError, GroundSettings};
use crate::integrator::rk4_step;
use crate::poststall::ALPHA_LIMIT_RAD;
use crate::rigid_body::{self, LateralState, SurfaceActuators, Surfaces};
use crate::trim::Trim;

/// Below this airspeed the model (and the a' equation's 1/V) is meaningless, m/s.
pub const MIN_VALID_AIRSPEED_MPS: f64 = 5.0;

/// A step that was taken, and whether alpha stayed in the range the paper's
/// linear fits were made for (`aero.alpha_min_deg..alpha_max_deg`). Outside it the
/// model still holds (stall and flat-plate flow, [`crate::poststall`]): this is
/// information about the data behind the numbers, not an error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Validity {
    Valid,
    /// alpha outside the fitted range, inside the post-stall model's.
    AlphaOutsideFit {
        alpha: f64,
    },
}

/// A step that could not be taken: the state is left as it was before the step.
/// These are the model's limits: a non-finite state, airspeed below
/// [`MIN_VALID_AIRSPEED_MPS`], altitude outside the atmosphere, or |alpha| or
/// |beta| beyond [`ALPHA_LIMIT_RAD`] (flow from behind, which no part of the model covers).
#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum PlantError {
    #[error("state became non-finite at t = {time_s:.3} s")]
    NonFinite { time_s: f64 },
    #[error("airspeed {airspeed_mps:.2} m/s below the model's validity ({MIN_VALID_AIRSPEED_MPS} m/s) at t = {time_s:.3} s")]
    AirspeedTooLow { airspeed_mps: f64, time_s: f64 },
    #[error("altitude {altitude_m:.1} m outside the atmosphere model ({FLOOR_M}..{CEILING_M} m) at t = {time_s:.3} s")]
    AltitudeOutOfRange { altitude_m: f64, time_s: f64 },
    #[error("angle of attack {alpha_deg:.1} deg beyond the model's +-90 deg at t = {time_s:.3} s")]
    AlphaBeyondModel { alpha_deg: f64, time_s: f64 },
    #[error("sideslip {beta_deg:.1} deg beyond the model's +-90 deg at t = {time_s:.3} s")]
    SideslipBeyondModel { beta_deg: f64, time_s: f64 },
    #[error("invalid step length {0} s")]
    InvalidStep(f64),
}

#[derive(Clone, Debug)]
pub struct Plant {
    aircraft: Aircraft,
    /// The longitudinal states, the position, the nose's heading psi and the bank
    /// phi (Euler angles; theta the Euler pitch, q the body pitch rate).
    state: State,
    /// Sideslip and the body roll and yaw rates (zero on the wheels).
    lateral: LateralState,
    actuators: Actuators,
    /// Aileron and rudder servos.
    surfaces: SurfaceActuators,
    /// Injected actuator faults (healthy by default).
    faults: ActuatorFaults,
    /// Simulation time, s (the driver owns the tick; this is for messages).
    time_s: f64,
    /// The runway below: no flight below it, wheels on it.
    ground: Ground,
    /// Liftoff or touchdown in the last step.
    contact: Option<ContactEvent>,
    /// The velocity through the air mass (north, east) as the wheels met the runway.
    touchdown_air_ne_mps: (f64, f64),
}

impl Plant {
    /// A plant at a trim point with its actuators at the trim positions; a turn's
    /// trim starts with the body rates of its steady coordinated turn.
    pub fn at_trim(aircraft: Aircraft, trim: &Trim) -> Self {
        let actuators = Actuators { controls: trim.controls, xi: trim.xi };
        let (state, lateral) = LateralState::coordinated_turn(&trim.state);
        Self { lateral, ..Self::new(aircraft, state, actuators) }
    }

    /// A plant in flight at `state` (no sideslip, no roll or yaw rate), over a
    /// runway at sea level until [`Plant::set_ground`].
    pub fn new(aircraft: Aircraft, state: State, actuators: Actuators) -> Self {
        let ground = Ground::new(GroundSettings::default(), 0.0).expect("the default runway is valid");
        Self {
            aircraft,
            state,
            lateral: LateralState::default(),
            actuators,
            surfaces: SurfaceActuators::default(),
            faults: ActuatorFaults::default(),
            time_s: 0.0,
            ground,
            contact: None,
            touchdown_air_ne_mps: (0.0, 0.0),
        }
    }

    /// A plant at rest on a runway at `elevation_m`, pointing along `heading_rad`,
    /// shape `xi`, engine idle, elevator neutral, pitch at its rest attitude.
    pub fn on_runway(
        aircraft: Aircraft,
        settings: GroundSettings,
        elevation_m: f64,
        heading_rad: f64,
        xi: f64,
    ) -> Result<Self, GroundError> {
        let mut ground = Ground::new(settings, elevation_m)?;
        ground.set_on_ground(0.0);
        let pitch = ground.settings().rest_pitch();
        let state = State {
            alpha: pitch,
            theta: pitch,
            altitude: elevation_m,
            heading: heading_rad.rem_euclid(std::f64::consts::TAU),
            ..State::default()
        };
        let actuators = Actuators { controls: Controls::default(), xi: xi.clamp(0.0, 1.0) };
        Ok(Self { ground, ..Self::new(aircraft, state, actuators) })
    }

    /// Replaces the runway (its elevation, gear and friction) under an aircraft in
    /// flight above it; contact is found from the next step.
    pub fn set_ground(&mut self, settings: GroundSettings, elevation_m: f64) -> Result<(), GroundError> {
        if self.state.altitude < elevation_m {
            return Err(GroundError::Invalid {
                field: "elevation_m",
                reason: format!("{elevation_m} m is above the aircraft at {:.1} m", self.state.altitude),
            });
        }
        let brakes = self.ground.brakes();
        self.ground = Ground::new(settings, elevation_m)?;
        self.ground.set_brakes(brakes);
        Ok(())
    }

    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// Wheel brakes on or off (they act only on the ground).
    pub fn set_brakes(&mut self, on: bool) {
        self.ground.set_brakes(on);
    }

    /// The liftoff or touchdown of the last step.
    pub fn contact(&self) -> Option<ContactEvent> {
        self.contact
    }

    /// The airframe put at `state` (in the air, no sideslip or roll and yaw rate)
    /// with its actuators at `actuators`; surfaces, runway, faults and time stay.
    pub(crate) fn put_at(&mut self, state: State, actuators: Actuators) {
        self.state = state;
        self.lateral = LateralState::default();
        self.actuators = actuators;
        self.ground.set_airborne();
        self.contact = None;
    }

    /// Sideslip and the body roll and yaw rates.
    pub fn lateral(&self) -> LateralState {
        self.lateral
    }

    /// Aileron and rudder as the servos hold them.
    pub fn surfaces(&self) -> Surfaces {
        self.surfaces.position
    }

    /// Body rates p, q, r, rad/s.
    pub fn body_rates_radps(&self) -> [f64; 3] {
        [self.lateral.roll_rate_radps, self.state.pitch_rate, self.lateral.yaw_rate_radps]
    }

    /// Velocity through the air mass, north, east, down, m/s (on the wheels: the
    /// roll along the nose).
    pub fn air_velocity_ned_mps(&self) -> [f64; 3] {
        if self.ground.on_ground() {
            let (s, c) = self.state.heading.sin_cos();
            return [self.state.airspeed * c, self.state.airspeed * s, 0.0];
        }
        rigid_body::air_velocity_ned(&self.state, &self.lateral)
    }

    /// The wheels have met the runway: the velocity over the ground (the air-mass
    /// velocity plus the steady wind `wind_ne_mps`) along the nose rolls on, the
    /// tyres' side force takes its part across the nose.
    pub(crate) fn onto_wheels(&mut self, wind_ne_mps: (f64, f64)) {
        let (vn, ve) = self.touchdown_air_ne_mps;
        let (vn, ve) = (vn + wind_ne_mps.0, ve + wind_ne_mps.1);
        let (sn, cn) = self.state.heading.sin_cos();
        self.state.airspeed = (vn * cn + ve * sn).max(0.0);
        self.lateral = LateralState::default();
    }

    /// The wheels have left the runway: the ground velocity along the nose less
    /// the steady wind is the air-mass velocity; the nose keeps its heading, the
    /// air meeting it from the side as a sideslip.
    pub(crate) fn off_wheels(&mut self, wind_ne_mps: (f64, f64)) {
        if wind_ne_mps == (0.0, 0.0) {
            return;
        }
        let (sn, cn) = self.state.heading.sin_cos();
        let v = self.state.airspeed;
        let (vn, ve) = (v * cn - wind_ne_mps.0, v * sn - wind_ne_mps.1);
        let airspeed = vn.hypot(ve);
        self.state.airspeed = airspeed;
        let across = -vn * sn + ve * cn;
        self.lateral.sideslip_rad = if airspeed > 0.0 { (across / airspeed).clamp(-1.0, 1.0).asin() } else { 0.0 };
    }

    pub fn aircraft(&self) -> &Aircraft {
        &self.aircraft
    }

    /// For simulation-side changes at run time (a parameter that sets an
    /// actuator rate, an injected fault); the dynamics read it every step.
    pub fn aircraft_mut(&mut self) -> &mut Aircraft {
        &mut self.aircraft
    }

    /// Injects (or clears) actuator faults from the next step on.
    pub fn set_faults(&mut self, faults: ActuatorFaults) {
        self.faults = faults;
    }

    pub fn faults(&self) -> &ActuatorFaults {
        &self.faults
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn controls(&self) -> &Controls {
        &self.actuators.controls
    }

    pub fn xi(&self) -> f64 {
        self.actuators.xi
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Advances by `dt` s in still air ([`Plant::step_in_air`]).
    pub fn step(&mut self, cmd: &ActuatorCommand, disturbance: &Disturbance, dt: f64) -> Result<Validity, PlantError> {
        self.step_in_air(cmd, disturbance, &AirMotion::default(), dt)
    }

    /// Advances by `dt` s with the local air's motion `air` held over the step:
    /// actuators move first (their positions are held over the step), then RK4
    /// integrates the rigid body with the disturbance held, or the ground roll
    /// while the wheels are on the runway.
    pub fn step_in_air(
        &mut self,
        cmd: &ActuatorCommand,
        disturbance: &Disturbance,
        air: &AirMotion,
        dt: f64,
    ) -> Result<Validity, PlantError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PlantError::InvalidStep(dt));
        }
        let (mut actuators, mut servos) = (self.actuators, self.surfaces);
        actuators.step(&self.aircraft, cmd, &self.faults, dt);
        servos.step(&self.aircraft, &Surfaces { aileron: cmd.aileron, rudder: cmd.rudder }, dt);
        let (u, w, xi, s) = (actuators.controls.to_vector(), disturbance.to_vector(), actuators.xi, servos.position);
        let aircraft = &self.aircraft;
        let mut ground = self.ground;
        let on_ground = ground.on_ground();
        let (mut x, mut lateral) = if on_ground {
            let f = |x: &StateVector| ground.derivative_in_air(aircraft, xi, x, &u, &w, air);
            let mut x = rk4_step(f, &self.state.to_vector(), dt);
            ground.constrain(&mut x);
            (x, LateralState::default())
        } else {
            let f = |x: &rigid_body::RigidBodyVector| rigid_body::derivative(aircraft, xi, x, &u, &s, &w, air);
            let x = rk4_step(f, &rigid_body::joined(&self.state.to_vector(), &self.lateral), dt);
            rigid_body::split(&x)
        };
        let time_s = self.time_s + dt;
        if !(x.iter().all(|v| v.is_finite()) && lateral.is_finite()) {
            return Err(PlantError::NonFinite { time_s });
        }
        // The air velocity before the wheels constrain the attitude: what rolls on at a touchdown.
        let [air_n, air_e, _] = rigid_body::air_velocity_ned(&State::from_vector(&x), &lateral);
        let contact = if on_ground {
            ground.check_liftoff_in_air(aircraft, xi, &x, &u, &w, air)
        } else {
            ground.check_touchdown(&mut x, dt)
        };
        if ground.on_ground() {
            lateral = LateralState::default();
        }
        let mut next = State::from_vector(&x);
        next.heading = next.heading.rem_euclid(std::f64::consts::TAU);
        if !ground.on_ground() && next.airspeed < MIN_VALID_AIRSPEED_MPS {
            return Err(PlantError::AirspeedTooLow { airspeed_mps: next.airspeed, time_s });
        }
        if !(FLOOR_M..=CEILING_M).contains(&next.altitude) {
            return Err(PlantError::AltitudeOutOfRange { altitude_m: next.altitude, time_s });
        }
        if next.alpha.abs() > ALPHA_LIMIT_RAD {
            return Err(PlantError::AlphaBeyondModel { alpha_deg: next.alpha.to_degrees(), time_s });
        }
        if lateral.sideslip_rad.abs() > ALPHA_LIMIT_RAD {
            return Err(PlantError::SideslipBeyondModel { beta_deg: lateral.sideslip_rad.to_degrees(), time_s });
        }
        self.state = next;
        self.lateral = lateral;
        self.actuators = actuators;
        self.surfaces = servos;
        self.time_s = time_s;
        self.ground = ground;
        self.contact = contact;
        self.touchdown_air_ne_mps = (air_n, air_e);
        if next.alpha < aircraft.alpha_min() || next.alpha > aircraft.alpha_max() {
            Ok(Validity::AlphaOutsideFit { alpha: next.alpha })
        } else {
            Ok(Validity::Valid)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atmosphere::G0;
    use crate::trim::trim;
    use std::f64::consts::FRAC_PI_6;

    #[test]
    fn trim_is_an_equilibrium_of_the_plant() {
        let a = Aircraft::default_aircraft();
        let t = trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let mut p = Plant::at_trim(a, &t);
        let cmd =
            ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 0.0, aileron: 0.0, rudder: 0.0 };
        for _ in 0..6000 {
            assert_eq!(p.step(&cmd, &Disturbance::default(), 0.01), Ok(Validity::Valid));
        }
        assert!((p.state().airspeed - 40.0).abs() < 1e-6 && (p.state().altitude - 5000.0).abs() < 1e-5);
        assert!((p.state().downrange - 2400.0).abs() < 1e-3);
        assert!((p.state().north - 2400.0).abs() < 1e-3 && p.state().east.abs() < 1e-9, "north, wings level");
    }

    /// At the turn's trim, with a bank hold on the ailerons and a yaw damper on the
    /// rudder (the test's own, not the autopilot's), the rigid body holds the
    /// coordinated turn: heading rate g tan(phi) / V, little sideslip, altitude and
    /// airspeed near the trim's.
    #[test]
    fn a_turn_trim_holds_a_coordinated_turn() {
        let a = Aircraft::default_aircraft();
        let phi = 30f64.to_radians();
        let t = crate::trim::trim_in_turn(&a, 40.0, 5000.0, 1.0, 0.0, phi).unwrap();
        let mut p = Plant::at_trim(a, &t);
        let (mut worst_rate, mut widest_slip): (f64, f64) = (0.0, 0.0);
        for k in 0..6000 {
            let (s, l) = (*p.state(), p.lateral());
            let aileron = 2.0 * (phi - s.bank) - 0.5 * l.roll_rate_radps;
            let rudder = 3.0 * (l.yaw_rate_radps - G0 * s.bank.sin() / s.airspeed);
            let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 1.0, aileron, rudder };
            let before = s.heading;
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
            if k > 1000 {
                let rate = crate::lateral::wrap_pi(p.state().heading - before) / 0.01;
                worst_rate = worst_rate.max((rate / (G0 * phi.tan() / 40.0) - 1.0).abs());
                widest_slip = widest_slip.max(p.lateral().sideslip_rad.abs());
            }
        }
        assert!(worst_rate < 0.05, "heading rate within {worst_rate} of g tan(phi) / V");
        assert!(widest_slip < 1f64.to_radians(), "coordinated: sideslip {} deg", widest_slip.to_degrees());
        assert!((p.state().altitude - 5000.0).abs() < 30.0 && (p.state().airspeed - 40.0).abs() < 2.0, "{:?}", p.state());
    }

    /// With thrust and drag removed (zero throttle, drag polynomials zeroed),
    /// lift does no work and V^2/2 + g h is conserved up to RK4's truncation error.
    #[test]
    fn energy_is_conserved_without_thrust_and_drag() {
        let mut a = Aircraft::default_aircraft();
        a.aero.cd0 = crate::poly::Poly::constant(0.0);
        a.aero.cd_alpha_per_rad = crate::poly::Poly::constant(0.0);
        a.aero.cd_alpha2_per_rad2 = crate::poly::Poly::constant(0.0);
        let t = trim(&Aircraft::default_aircraft(), 40.0, 5000.0, 0.5, 0.0).unwrap();
        // Start 5 m/s fast (the phugoid trades speed for height) and banked 30 deg
        // with the surfaces neutral: lift does no work in the spiral that follows either.
        let start = State { airspeed: 45.0, bank: FRAC_PI_6, ..t.state };
        let actuators = Actuators { controls: Controls { throttle: 0.0, ..t.controls }, xi: 0.5 };
        let mut p = Plant::new(a, start, actuators);
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: 0.0, xi: 0.5, aileron: 0.0, rudder: 0.0 };
        let energy = |s: &State| 0.5 * s.airspeed * s.airspeed + G0 * s.altitude;
        let e0 = energy(p.state());
        let (mut worst, mut moved): (f64, f64) = (0.0, 0.0);
        for _ in 0..6000 {
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
            worst = worst.max((energy(p.state()) - e0).abs());
            moved = moved.max((p.state().altitude - 5000.0).abs());
        }
        // The specific energy is ~4.98e4 J/kg; the stated tolerance is 1e-6 J/kg.
        assert!(worst < 1e-6, "energy drift {worst} J/kg over 60 s");
        assert!(moved > 5.0, "the aircraft did manoeuvre (the phugoid and the spiral)");
    }

    #[test]
    fn leaving_validity_is_an_outcome_not_a_panic() {
        let a = Aircraft::default_aircraft();
        let t = trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let mut p = Plant::at_trim(a, &t);
        let before = *p.state();
        assert!(matches!(
            p.step(&ActuatorCommand::default(), &Disturbance::default(), f64::NAN),
            Err(PlantError::InvalidStep(_))
        ));
        assert_eq!(*p.state(), before);
        // A large nose-up moment pitches the aircraft out of the fitted range, through
        // the stall and past 90 deg, where the model ends.
        let shove = Disturbance { lift: 0.0, drag: 0.0, pitch_moment: 5000.0 };
        let mut saw_outside_fit = false;
        let mut error = None;
        for _ in 0..100_000 {
            let last_good = *p.state();
            match p.step(&ActuatorCommand::default(), &shove, 0.01) {
                Ok(Validity::AlphaOutsideFit { .. }) => saw_outside_fit = true,
                Ok(Validity::Valid) => {}
                Err(e) => {
                    assert_eq!(*p.state(), last_good, "a failed step leaves the state as it was");
                    error = Some(e);
                    break;
                }
            }
        }
        assert!(saw_outside_fit);
        assert!(matches!(error, Some(PlantError::AlphaBeyondModel { .. })), "the run ends with a typed error: {error:?}");
        assert!(p.state().is_finite());
    }

    /// Held nose-up moment at the short wing: alpha passes the stall angle, the lift
    /// breaks and the monitor reports the stall once, after its dwell; the plant flies
    /// on through the post-stall range without leaving the model.
    #[test]
    fn a_held_pull_stalls_the_short_wing_and_the_monitor_reports_it() {
        use crate::events::{EventSettings, FlightEvent, FlightEventMonitor};
        let a = Aircraft::default_aircraft();
        let t = trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let mut p = Plant::at_trim(a.clone(), &t);
        let mut monitor = FlightEventMonitor::new(&a, EventSettings::default()).unwrap();
        let cmd =
            ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 0.0, aileron: 0.0, rudder: 0.0 };
        let pull = Disturbance { lift: 0.0, drag: 0.0, pitch_moment: 300.0 };
        let (mut stalls, mut highest): (Vec<FlightEvent>, f64) = (Vec::new(), 0.0);
        for _ in 0..300 {
            p.step(&cmd, &pull, 0.01).unwrap();
            highest = highest.max(p.state().alpha);
            let rho = crate::dynamics::density(&a, p.state().altitude);
            stalls
                .extend(monitor.observe(p.state(), p.xi(), rho, 0.01).filter(|e| matches!(e, FlightEvent::StallStarted { .. })));
        }
        let stall = crate::stall::stall_alpha(&a, 0.0);
        assert!(highest > stall + 1f64.to_radians(), "{}", highest.to_degrees());
        assert_eq!(stalls.len(), 1, "{stalls:?}");
        let lift = crate::dynamics::coefficients(&a, 0.0, 40.0, highest, 0.0, 0.0).lift;
        assert!(lift < a.aero.cl_max - 0.05, "past the stall the lift has broken: {lift} at {} deg", highest.to_degrees());
    }
}
