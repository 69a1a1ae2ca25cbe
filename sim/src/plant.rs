//! The plant: actuators, disturbance and dynamics stepped together with RK4.
//! Plain data in (actuator command, disturbance, step), truth state out.
//! The roll loop (bank following its command, [`crate::lateral::bank_rate`])
//! is integrated with the airframe, so bank varies smoothly within a step.

use thiserror::Error;

use crate::actuators::{ActuatorCommand, ActuatorFaults, Actuators};
use crate::air::AirMotion;
use crate::aircraft::Aircraft;
use crate::atmosphere::{CEILING_M, FLOOR_M};
use crate::dynamics::{self, idx, Controls, Disturbance, State, StateVector};
use crate::ground::{ContactEvent, Ground, GroundError, GroundSettings};
use crate::integrator::rk4_step;
use crate::lateral;
use crate::poststall::ALPHA_LIMIT_RAD;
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
/// [`MIN_VALID_AIRSPEED_MPS`], altitude outside the atmosphere, or |alpha| beyond
/// [`ALPHA_LIMIT_RAD`] (flow from behind the wing, which no part of the model covers).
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
    #[error("invalid step length {0} s")]
    InvalidStep(f64),
}

#[derive(Clone, Debug)]
pub struct Plant {
    aircraft: Aircraft,
    state: State,
    actuators: Actuators,
    /// Injected actuator faults (healthy by default).
    faults: ActuatorFaults,
    /// Simulation time, s (the driver owns the tick; this is for messages).
    time_s: f64,
    /// The runway below: no flight below it, wheels on it.
    ground: Ground,
    /// Liftoff or touchdown in the last step.
    contact: Option<ContactEvent>,
    /// The nose's heading less the air-mass track the rudder holds, rad ([`ActuatorCommand::slip`]).
    slip_rad: f64,
}

impl Plant {
    /// The slip after `dt` toward `command` at the rudder's rate, inside its authority.
    fn next_slip(&self, command: f64, dt: f64) -> f64 {
        let lim = &self.aircraft.actuators;
        let max = lim.slip_max_deg.to_radians();
        let target = if command.is_finite() { command.clamp(-max, max) } else { self.slip_rad };
        let step = lim.slip_rate_max_dps.to_radians() * dt;
        self.slip_rad + (target - self.slip_rad).clamp(-step, step)
    }

    /// A plant at a trim point with its actuators at the trim positions.
    pub fn at_trim(aircraft: Aircraft, trim: &Trim) -> Self {
        let actuators = Actuators { controls: trim.controls, xi: trim.xi, bank_command: trim.state.bank };
        Self::new(aircraft, trim.state, actuators)
    }

    /// A plant in flight at `state`, over a runway at sea level until [`Plant::set_ground`].
    pub fn new(aircraft: Aircraft, state: State, actuators: Actuators) -> Self {
        let ground = Ground::new(GroundSettings::default(), 0.0).expect("the default runway is valid");
        Self { aircraft, state, actuators, faults: ActuatorFaults::default(), time_s: 0.0, ground, contact: None, slip_rad: 0.0 }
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
        let actuators = Actuators { controls: Controls::default(), xi: xi.clamp(0.0, 1.0), bank_command: 0.0 };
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

    /// The airframe put at `state` (in the air) with its actuators at `actuators`;
    /// runway, faults and time stay.
    pub(crate) fn put_at(&mut self, state: State, actuators: Actuators) {
        self.state = state;
        self.actuators = actuators;
        self.ground.set_airborne();
        self.contact = None;
        self.slip_rad = 0.0;
    }

    /// The slip held now, rad: the nose's heading less the air-mass track.
    pub fn slip_rad(&self) -> f64 {
        self.slip_rad
    }

    /// Where the nose points, rad clockwise from north: the track through the air
    /// mass turned by the slip (on the wheels, the heading they roll along).
    pub fn nose_heading(&self) -> f64 {
        (self.state.heading + self.slip_rad).rem_euclid(std::f64::consts::TAU)
    }

    /// The wheels have met the runway: the velocity over the ground (the air-mass
    /// velocity plus the steady wind `wind_ne_mps`) along the nose rolls on, the
    /// tyres' side force takes its part across the nose, and the roll is along the nose.
    pub(crate) fn onto_wheels(&mut self, wind_ne_mps: (f64, f64)) {
        if wind_ne_mps == (0.0, 0.0) && self.slip_rad == 0.0 {
            // Still air and no slip: the air-mass velocity is the ground's, along the nose.
            return;
        }
        let nose = self.nose_heading();
        let (st, ct) = self.state.heading.sin_cos();
        let (vn, ve) = (self.state.airspeed * ct + wind_ne_mps.0, self.state.airspeed * st + wind_ne_mps.1);
        let (sn, cn) = nose.sin_cos();
        self.state.airspeed = (vn * cn + ve * sn).max(0.0);
        self.state.heading = nose;
        self.slip_rad = 0.0;
    }

    /// The wheels have left the runway: the ground velocity along the nose less
    /// the steady wind is the air-mass velocity; the nose keeps its heading,
    /// slipping from the new track until the rudder (coordinated: no slip
    /// commanded) takes the slip out at its rate.
    pub(crate) fn off_wheels(&mut self, wind_ne_mps: (f64, f64)) {
        if wind_ne_mps == (0.0, 0.0) {
            return;
        }
        let nose = self.state.heading;
        let (sn, cn) = nose.sin_cos();
        let v = self.state.airspeed;
        let (vn, ve) = (v * cn - wind_ne_mps.0, v * sn - wind_ne_mps.1);
        let track = ve.atan2(vn);
        let max = self.aircraft.actuators.slip_max_deg.to_radians();
        self.state.airspeed = vn.hypot(ve);
        self.state.heading = track.rem_euclid(std::f64::consts::TAU);
        self.slip_rad = lateral::wrap_pi(nose - track).clamp(-max, max);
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

    /// The bank command the roll loop follows, rad.
    pub fn bank_command(&self) -> f64 {
        self.actuators.bank_command
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Advances by `dt` s: actuators move first (their positions are held over
    /// the step), then RK4 integrates eq. (5) with the disturbance held, or the
    /// ground roll ([`crate::ground`]) while the wheels are on the runway.
    pub fn step(&mut self, cmd: &ActuatorCommand, disturbance: &Disturbance, dt: f64) -> Result<Validity, PlantError> {
        self.step_in_air(cmd, disturbance, &AirMotion::default(), dt)
    }

    /// [`Plant::step`] with the local air's motion `air` held over the step
    /// ([`dynamics::forces_in_air`]).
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
        let mut actuators = self.actuators;
        actuators.step(&self.aircraft, cmd, &self.faults, dt);
        let (u, w, xi) = (actuators.controls.to_vector(), disturbance.to_vector(), actuators.xi);
        let aircraft = &self.aircraft;
        let mut ground = self.ground;
        let on_ground = ground.on_ground();
        let (bank_command, tau) = (actuators.bank_command, aircraft.actuators.bank_time_constant_s);
        let mut x = if on_ground {
            let f = |x: &StateVector| ground.derivative_in_air(aircraft, xi, x, &u, &w, air);
            let mut x = rk4_step(f, &self.state.to_vector(), dt);
            ground.constrain(&mut x);
            x
        } else {
            let f = |x: &StateVector| {
                let mut xd = dynamics::derivative_in_air(aircraft, xi, x, &u, &w, air);
                xd[idx::BANK] = lateral::bank_rate(x[idx::BANK], bank_command, tau);
                xd
            };
            rk4_step(f, &self.state.to_vector(), dt)
        };
        let time_s = self.time_s + dt;
        if !x.iter().all(|v| v.is_finite()) {
            return Err(PlantError::NonFinite { time_s });
        }
        let contact = if on_ground {
            ground.check_liftoff_in_air(aircraft, xi, &x, &u, &w, air)
        } else {
            ground.check_touchdown(&mut x, dt)
        };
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
        self.state = next;
        self.actuators = actuators;
        self.time_s = time_s;
        self.ground = ground;
        self.contact = contact;
        self.slip_rad = if on_ground { 0.0 } else { self.next_slip(cmd.slip, dt) };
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
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 0.0, bank: 0.0, slip: 0.0 };
        for _ in 0..6000 {
            assert_eq!(p.step(&cmd, &Disturbance::default(), 0.01), Ok(Validity::Valid));
        }
        assert!((p.state().airspeed - 40.0).abs() < 1e-6 && (p.state().altitude - 5000.0).abs() < 1e-5);
        assert!((p.state().downrange - 2400.0).abs() < 1e-3);
        assert!((p.state().north - 2400.0).abs() < 1e-3 && p.state().east.abs() < 1e-9, "north, wings level");
    }

    /// At the turn's trim the aircraft holds a steady coordinated turn: heading rate
    /// g tan(phi) / V, a circle of radius V^2 / (g tan(phi)), altitude and airspeed held.
    #[test]
    fn steady_coordinated_turn() {
        let a = Aircraft::default_aircraft();
        let phi = 30f64.to_radians();
        let t = crate::trim::trim_in_turn(&a, 40.0, 5000.0, 1.0, 0.0, phi).unwrap();
        let mut p = Plant::at_trim(a, &t);
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 1.0, bank: phi, slip: 0.0 };
        let radius = 40.0 * 40.0 / (G0 * phi.tan());
        // A right turn from heading north: the centre is `radius` to the east.
        let (mut worst_r, mut worst_rate): (f64, f64) = (0.0, 0.0);
        for _ in 0..6000 {
            let before = p.state().heading;
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
            let s = p.state();
            let rate = crate::lateral::wrap_pi(s.heading - before) / 0.01;
            worst_rate = worst_rate.max((rate - G0 * phi.tan() / 40.0).abs());
            worst_r = worst_r.max((s.north.hypot(s.east - radius) - radius).abs());
        }
        assert!((radius - 282.59).abs() < 0.01);
        assert!(worst_r < 0.01, "stays on the {radius:.1} m circle within {worst_r} m");
        assert!(worst_rate < 1e-9, "heading rate error {worst_rate} rad/s");
        assert!((p.state().altitude - 5000.0).abs() < 1e-4 && (p.state().airspeed - 40.0).abs() < 1e-6);
    }

    /// Banking 30 deg with the wings-level trim's controls: the lift's vertical share
    /// falls by 13 %, so the aircraft sinks (and the phugoid trades height for speed);
    /// total energy cannot rise, so it loses height or airspeed for good.
    #[test]
    fn bank_at_fixed_controls_costs_altitude() {
        let a = Aircraft::default_aircraft();
        let t = trim(&a, 40.0, 5000.0, 1.0, 0.0).unwrap();
        let mut p = Plant::at_trim(a, &t);
        let cmd =
            ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 1.0, bank: FRAC_PI_6, slip: 0.0 };
        let mut lowest = f64::INFINITY;
        for _ in 0..3000 {
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
            lowest = lowest.min(p.state().altitude);
        }
        let s = p.state();
        let energy = |v: f64, h: f64| 0.5 * v * v + G0 * h;
        assert!(lowest < 5000.0 - 20.0, "sinks: lowest {lowest} m");
        assert!(energy(s.airspeed, s.altitude) < energy(40.0, 5000.0) - 100.0, "loses energy: {s:?}");
        assert!((s.bank - FRAC_PI_6).abs() < 1e-6, "the bank settled on its command");
    }

    /// The roll loop is first order: 63 % of a step after one time constant, and the
    /// command saturates at the bank limit.
    #[test]
    fn bank_follows_its_command_first_order() {
        let a = Aircraft::default_aircraft();
        let tau = a.actuators.bank_time_constant_s;
        let t = trim(&a, 40.0, 5000.0, 1.0, 0.0).unwrap();
        let mut p = Plant::at_trim(a.clone(), &t);
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 1.0, bank: 0.2, slip: 0.0 };
        for _ in 0..(tau / 0.01).round() as usize {
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
        }
        assert!((p.state().bank - 0.2 * (1.0 - (-1.0f64).exp())).abs() < 1e-6, "{}", p.state().bank);
        let hard = ActuatorCommand { bank: -3.0, ..cmd };
        let mut deepest: f64 = 0.0;
        for _ in 0..1000 {
            p.step(&hard, &Disturbance::default(), 0.01).unwrap();
            deepest = deepest.min(p.state().bank);
        }
        assert!(deepest >= -a.bank_max() - 1e-12 && deepest < -a.bank_max() + 1e-3, "{deepest}");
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
        // Start 5 m/s fast (the phugoid trades speed for height) and banked 30 deg:
        // lift does no work in a turn either.
        let start = State { airspeed: 45.0, bank: FRAC_PI_6, ..t.state };
        let actuators = Actuators { controls: Controls { throttle: 0.0, ..t.controls }, xi: 0.5, bank_command: FRAC_PI_6 };
        let mut p = Plant::new(a, start, actuators);
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: 0.0, xi: 0.5, bank: FRAC_PI_6, slip: 0.0 };
        let energy = |s: &State| 0.5 * s.airspeed * s.airspeed + G0 * s.altitude;
        let e0 = energy(p.state());
        let (mut worst, mut climb): (f64, f64) = (0.0, 0.0);
        for _ in 0..6000 {
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
            worst = worst.max((energy(p.state()) - e0).abs());
            climb = climb.max(p.state().altitude - 5000.0);
        }
        // The specific energy is ~4.98e4 J/kg; the stated tolerance is 1e-6 J/kg.
        assert!(worst < 1e-6, "energy drift {worst} J/kg over 60 s");
        assert!(climb > 5.0, "the aircraft did manoeuvre (phugoid exchange)");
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
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 0.0, bank: 0.0, slip: 0.0 };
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
        let lift = dynamics::coefficients(&a, 0.0, 40.0, highest, 0.0, 0.0).lift;
        assert!(lift < a.aero.cl_max - 0.05, "past the stall the lift has broken: {lift} at {} deg", highest.to_degrees());
    }
}
