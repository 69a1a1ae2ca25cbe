//! Wheels on a level runway: the aircraft's ground contact.
//!
//! On the ground the flight path is the runway (gamma = 0, so alpha = theta),
//! and the landing gear carries what the wing does not:
//!
//! ```text
//! N      = max(0, m g - L - T sin(theta))          normal force on the wheels
//! F      = mu N                                    rolling (mu_roll) or braking (mu_brake)
//! V'     = (T cos(theta) - D - F sign(V)) / m      V >= 0; static while |T cos - D| <= F at rest
//! theta' = q,   q' = M / I_y                       between the rest and tail-strike pitch
//! h = runway elevation,  bank = 0,  heading held (nose wheel steering)
//! in wind: the wing meets the ground velocity less the wind (at WING_HEIGHT_M)
//! ```
//!
//! The main wheels are taken to stand under the centre of gravity, so the
//! normal force makes no pitching moment: the aircraft rotates when the
//! elevator's moment overcomes the wing's, and its pitch is held between
//! [`GroundSettings::rest_pitch_deg`] (the nose wheel) and
//! [`GroundSettings::tail_strike_pitch_deg`] (the tail). It lifts off when the
//! wing and thrust carry the weight (N = 0) at a speed where the flight model
//! holds ([`crate::plant::MIN_VALID_AIRSPEED_MPS`]); it touches down when the
//! flight path reaches the runway, and the sink rate at that instant is its
//! hardness. The vertical speed is absorbed by the gear; the horizontal speed
//! rolls on.
//!
//! The constants are a documented default (the paper has no landing gear):
//! - rolling friction 0.04, braking 0.4: Raymer, *Aircraft Design: A Conceptual
//!   Approach*, table 17.1 (dry concrete or asphalt: 0.03-0.05 rolling,
//!   0.3-0.5 brakes on);
//! - tail strike at 10 deg pitch, rest at 0 deg: an assumption, a tricycle gear
//!   standing level, its tail clearing the runway up to just below the stall angle
//!   (10.4 deg at xi = 1, 10.8 at xi = 0), so the aircraft cannot stall on its wheels;
//! - hard touchdown above 3.05 m/s sink: the 10 ft/s upper bound of the limit
//!   descent velocity light aircraft gear is designed for, 14 CFR 23.473(d).

use thiserror::Error;

use crate::air::AirMotion;
use crate::aircraft::Aircraft;
use crate::atmosphere::{CEILING_M, FLOOR_M, G0};
use crate::dynamics::{self, idx, DisturbanceVector, InputVector, StateVector};

/// Below this airspeed the aerodynamic rate terms (which divide by V) are
/// evaluated at it; the forces there are below a millinewton, m/s.
pub(crate) const AERO_MIN_AIRSPEED_MPS: f64 = 1e-3;
/// Height of the wing above the runway with the aircraft on its wheels, m: where
/// the wind of the shear profile is taken on the ground roll (and, above it, the
/// wing's height is the altitude above the runway plus this). An assumption of the
/// default gear.
pub const WING_HEIGHT_M: f64 = 1.0;
/// Slower than this the aircraft is at rest and held by static friction, m/s.
const AT_REST_MPS: f64 = 0.05;
/// A contact counts as a landing (a touchdown event) after this long in the air, s;
/// a shorter hop during the takeoff roll is the same ground roll.
pub const AIRBORNE_MIN_S: f64 = 1.0;

/// The landing gear and runway; see the module docs for the sources.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GroundSettings {
    /// Rolling friction coefficient of the wheels, brakes off.
    pub rolling_friction: f64,
    /// Friction coefficient with the brakes on.
    pub braking_friction: f64,
    /// Pitch the aircraft stands at on all its wheels, deg.
    pub rest_pitch_deg: f64,
    /// Pitch at which the tail touches the runway, deg.
    pub tail_strike_pitch_deg: f64,
    /// Sink rate above which a touchdown is hard, m/s.
    pub hard_touchdown_sink_mps: f64,
}

impl Default for GroundSettings {
    fn default() -> Self {
        Self {
            rolling_friction: 0.04,
            braking_friction: 0.4,
            rest_pitch_deg: 0.0,
            tail_strike_pitch_deg: 10.0,
            hard_touchdown_sink_mps: 3.05,
        }
    }
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum GroundError {
    #[error("ground: field `{field}` {reason}")]
    Invalid { field: &'static str, reason: String },
}

impl GroundSettings {
    pub fn validate(&self) -> Result<(), GroundError> {
        let check = |field: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(GroundError::Invalid { field, reason: format!("must be in [{lo}, {hi}], got {v}") })
            }
        };
        check("rolling_friction", self.rolling_friction, 0.0, 1.0)?;
        check("braking_friction", self.braking_friction, self.rolling_friction, 1.5)?;
        check("rest_pitch_deg", self.rest_pitch_deg, -10.0, 20.0)?;
        check("tail_strike_pitch_deg", self.tail_strike_pitch_deg, self.rest_pitch_deg, 30.0)?;
        check("hard_touchdown_sink_mps", self.hard_touchdown_sink_mps, 0.1, 20.0)
    }

    pub fn rest_pitch(&self) -> f64 {
        self.rest_pitch_deg.to_radians()
    }

    pub fn tail_strike_pitch(&self) -> f64 {
        self.tail_strike_pitch_deg.to_radians()
    }
}

/// A change of contact with the runway, found by the plant's step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ContactEvent {
    /// The wheels left the runway after rolling `ground_roll_m` from rest (or
    /// from the last touchdown).
    Liftoff { airspeed_mps: f64, ground_roll_m: f64 },
    /// The wheels met the runway after at least [`AIRBORNE_MIN_S`] in the air.
    Touchdown { sink_rate_mps: f64, airspeed_mps: f64, pitch_rad: f64, hard: bool },
}

/// The runway under the aircraft and whether the wheels are on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    settings: GroundSettings,
    /// Runway elevation above mean sea level, m.
    elevation_m: f64,
    on_ground: bool,
    brakes: bool,
    /// Distance flown when the current ground roll began, m.
    roll_start_m: f64,
    /// Time in the air since the last liftoff, s.
    airborne_s: f64,
}

impl Ground {
    /// A runway at `elevation_m` (inside the atmosphere model), the aircraft in the air.
    pub fn new(settings: GroundSettings, elevation_m: f64) -> Result<Self, GroundError> {
        settings.validate()?;
        if !(elevation_m.is_finite() && (FLOOR_M..CEILING_M).contains(&elevation_m)) {
            return Err(GroundError::Invalid {
                field: "elevation_m",
                reason: format!("must be in [{FLOOR_M}, {CEILING_M}), got {elevation_m}"),
            });
        }
        Ok(Self { settings, elevation_m, on_ground: false, brakes: false, roll_start_m: 0.0, airborne_s: 0.0 })
    }

    pub fn settings(&self) -> &GroundSettings {
        &self.settings
    }

    pub fn elevation_m(&self) -> f64 {
        self.elevation_m
    }

    pub fn on_ground(&self) -> bool {
        self.on_ground
    }

    pub fn brakes(&self) -> bool {
        self.brakes
    }

    pub fn set_brakes(&mut self, on: bool) {
        self.brakes = on;
    }

    fn friction(&self) -> f64 {
        if self.brakes {
            self.settings.braking_friction
        } else {
            self.settings.rolling_friction
        }
    }

    /// x' on the runway (see the module docs); position and pitch kinematics as in
    /// flight, with the flight path held on the runway; still air.
    pub fn derivative(
        &self,
        aircraft: &Aircraft,
        xi: f64,
        x: &StateVector,
        u: &InputVector,
        w: &DisturbanceVector,
    ) -> StateVector {
        self.derivative_in_air(aircraft, xi, x, u, w, &AirMotion::default())
    }

    /// [`Ground::derivative`] in wind: `air` is the air's velocity over the runway
    /// in the nose's frame (a tailwind along, a crosswind to the right): the wing
    /// meets the ground velocity less it. The crosswind's side force is the tyres'
    /// (they hold the roll along the nose), and the nose wheel steering holds the
    /// heading against the weathercock moment.
    pub fn derivative_in_air(
        &self,
        aircraft: &Aircraft,
        xi: f64,
        x: &StateVector,
        u: &InputVector,
        w: &DisturbanceVector,
        air: &AirMotion,
    ) -> StateVector {
        let (v, theta, q, heading) = (x[idx::AIRSPEED], x[idx::THETA], x[idx::PITCH_RATE], x[idx::HEADING]);
        let mut aero_x = *x;
        aero_x[idx::AIRSPEED] = v.max(AERO_MIN_AIRSPEED_MPS);
        aero_x[idx::ALPHA] = theta;
        let f = dynamics::forces_in_air(aircraft, xi, &aero_x, u, w, air);
        let m = aircraft.mass_kg;
        let normal = normal_force(aircraft, theta, f.lift, f.thrust);
        let drive = (f.thrust * theta.cos() - f.drag) / m;
        let friction = self.friction() * normal / m;
        // Forward only (no reverse thrust, level runway): friction opposes the roll.
        let v_dot = if v <= 0.0 && drive <= friction { 0.0 } else { drive - friction };
        let pitch_accel = f.pitch_moment / aircraft.pitch_inertia_kg_m2;
        let held = (theta <= self.settings.rest_pitch() && pitch_accel < 0.0 && q <= 0.0)
            || (theta >= self.settings.tail_strike_pitch() && pitch_accel > 0.0 && q >= 0.0);
        let (spsi, cpsi) = heading.sin_cos();
        let mut xd = StateVector::zeros();
        xd[idx::AIRSPEED] = v_dot;
        xd[idx::ALPHA] = if held { 0.0 } else { q };
        xd[idx::THETA] = if held { 0.0 } else { q };
        xd[idx::PITCH_RATE] = if held { 0.0 } else { pitch_accel };
        xd[idx::DOWNRANGE] = v;
        xd[idx::NORTH] = v * cpsi;
        xd[idx::EAST] = v * spsi;
        xd
    }

    /// The state after a step on the runway, with its constraints applied: no
    /// rolling backwards, pitch within its stops, on the runway, wings level.
    pub fn constrain(&self, x: &mut StateVector) {
        x[idx::AIRSPEED] = x[idx::AIRSPEED].max(0.0);
        let (lo, hi) = (self.settings.rest_pitch(), self.settings.tail_strike_pitch());
        let theta = x[idx::THETA];
        if theta <= lo || theta >= hi {
            x[idx::THETA] = theta.clamp(lo, hi);
            let q = x[idx::PITCH_RATE];
            if (theta <= lo && q < 0.0) || (theta >= hi && q > 0.0) {
                x[idx::PITCH_RATE] = 0.0;
            }
        }
        x[idx::ALPHA] = x[idx::THETA];
        x[idx::ALTITUDE] = self.elevation_m;
        x[idx::BANK] = 0.0;
    }

    /// After a step on the runway: lifts off when the wing and thrust carry the
    /// weight at a speed the flight model covers.
    pub fn check_liftoff(
        &mut self,
        aircraft: &Aircraft,
        xi: f64,
        x: &StateVector,
        u: &InputVector,
        w: &DisturbanceVector,
    ) -> Option<ContactEvent> {
        self.check_liftoff_in_air(aircraft, xi, x, u, w, &AirMotion::default())
    }

    /// [`Ground::check_liftoff`] in wind (`air` as in [`Ground::derivative_in_air`]);
    /// the liftoff's airspeed is the wing's.
    pub fn check_liftoff_in_air(
        &mut self,
        aircraft: &Aircraft,
        xi: f64,
        x: &StateVector,
        u: &InputVector,
        w: &DisturbanceVector,
        air: &AirMotion,
    ) -> Option<ContactEvent> {
        let v = x[idx::AIRSPEED];
        if v <= AT_REST_MPS {
            self.roll_start_m = x[idx::DOWNRANGE];
        }
        if v < crate::plant::MIN_VALID_AIRSPEED_MPS {
            return None;
        }
        let f = dynamics::forces_in_air(aircraft, xi, x, u, w, air);
        if normal_force(aircraft, x[idx::THETA], f.lift, f.thrust) > 0.0 {
            return None;
        }
        self.on_ground = false;
        self.airborne_s = 0.0;
        let airspeed_mps = crate::air::aero_velocity(v, air).airspeed_mps;
        Some(ContactEvent::Liftoff { airspeed_mps, ground_roll_m: x[idx::DOWNRANGE] - self.roll_start_m })
    }

    /// After a step in the air ending at `x`: a flight path that reached the runway
    /// is put on it (vertical speed absorbed, horizontal speed kept, pitch at its
    /// stops) and the touchdown reported with its sink rate.
    pub fn check_touchdown(&mut self, x: &mut StateVector, dt: f64) -> Option<ContactEvent> {
        self.airborne_s += dt;
        if x[idx::ALTITUDE] > self.elevation_m {
            return None;
        }
        let (v, gamma) = (x[idx::AIRSPEED], x[idx::THETA] - x[idx::ALPHA]);
        let (sink_rate_mps, pitch_rad) = (-v * gamma.sin(), x[idx::THETA]);
        x[idx::AIRSPEED] = v * gamma.cos();
        self.on_ground = true;
        self.constrain(x);
        self.roll_start_m = x[idx::DOWNRANGE];
        let hard = sink_rate_mps > self.settings.hard_touchdown_sink_mps;
        (self.airborne_s >= AIRBORNE_MIN_S || hard).then_some(ContactEvent::Touchdown {
            sink_rate_mps,
            airspeed_mps: v,
            pitch_rad,
            hard,
        })
    }

    /// Puts the aircraft on the runway, at rest (a ground start).
    pub(crate) fn set_on_ground(&mut self, downrange_m: f64) {
        self.on_ground = true;
        self.roll_start_m = downrange_m;
    }

    /// The aircraft put back in the air (a reset of the airframe).
    pub(crate) fn set_airborne(&mut self) {
        self.on_ground = false;
        self.airborne_s = 0.0;
    }
}

/// The wheels' share of the weight, N: what lift and the thrust's vertical part
/// leave of it, never pulling.
pub fn normal_force(aircraft: &Aircraft, theta: f64, lift_n: f64, thrust_n: f64) -> f64 {
    (aircraft.mass_kg * G0 - lift_n - thrust_n * theta.sin()).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::State;

    fn runway() -> Ground {
        let mut g = Ground::new(GroundSettings::default(), 400.0).unwrap();
        g.set_on_ground(0.0);
        g
    }

    fn at(v: f64, theta: f64) -> StateVector {
        State { airspeed: v, alpha: theta, theta, altitude: 400.0, ..State::default() }.to_vector()
    }

    /// At rest, idle, brakes on: nothing moves; a run-up against the brakes to just
    /// below what they hold (T < mu_brake m g) does not move it either.
    #[test]
    fn brakes_hold_the_aircraft() {
        let a = Aircraft::default_aircraft();
        let mut g = runway();
        g.set_brakes(true);
        let w = DisturbanceVector::zeros();
        let held = 0.99 * GroundSettings::default().braking_friction * a.mass_kg * G0 / a.available_thrust_n(0.0, 400.0);
        for throttle in [0.0, held.min(1.0)] {
            let xd = g.derivative(&a, 0.0, &at(0.0, 0.0), &InputVector::new(0.0, throttle), &w);
            assert_eq!(xd, StateVector::zeros(), "throttle {throttle}: {xd:?}");
        }
    }

    /// Brakes off at full throttle from rest: the acceleration is (T - mu m g) / m.
    #[test]
    fn rolling_friction_takes_its_share_of_the_thrust() {
        let a = Aircraft::default_aircraft();
        let g = runway();
        let xd = g.derivative(&a, 0.0, &at(0.0, 0.0), &InputVector::new(0.0, 1.0), &DisturbanceVector::zeros());
        let expected = (a.available_thrust_n(AERO_MIN_AIRSPEED_MPS, 400.0) - 0.04 * a.mass_kg * G0) / a.mass_kg;
        assert!((xd[idx::AIRSPEED] - expected).abs() < 1e-6, "{} vs {expected}", xd[idx::AIRSPEED]);
        assert_eq!(xd[idx::ALTITUDE], 0.0);
    }

    /// Rolling at 20 m/s, idle, brakes on: the deceleration is at least mu_brake g
    /// less the lift's relief, and a run stops the aircraft, never backwards.
    #[test]
    fn braking_stops_the_roll() {
        let a = Aircraft::default_aircraft();
        let mut g = runway();
        g.set_brakes(true);
        let (u, w) = (InputVector::new(0.0, 0.0), DisturbanceVector::zeros());
        let mut x = at(20.0, 0.0);
        let mut steps = 0;
        while x[idx::AIRSPEED] > 0.0 && steps < 10_000 {
            x = crate::integrator::rk4_step(|s| g.derivative(&a, 0.0, s, &u, &w), &x, 0.01);
            g.constrain(&mut x);
            steps += 1;
        }
        // mu g = 3.9 m/s^2 less the lift's relief: stopped within 20^2 / (2 * 3) = 67 m.
        assert!(x[idx::AIRSPEED] == 0.0 && x[idx::DOWNRANGE] < 67.0, "{:?}", State::from_vector(&x));
        assert!(x[idx::DOWNRANGE] > 20.0f64.powi(2) / (2.0 * 0.4 * G0), "no faster than the friction alone allows");
    }

    /// Full up elevator at speed pitches the aircraft up to the tail-strike stop
    /// and holds it there.
    #[test]
    fn the_tail_stops_the_rotation() {
        let a = Aircraft::default_aircraft();
        let g = runway();
        let (u, w) = (InputVector::new(-0.5, 0.0), DisturbanceVector::zeros());
        let mut x = at(25.0, 0.0);
        for _ in 0..300 {
            x = crate::integrator::rk4_step(|s| g.derivative(&a, 0.0, s, &u, &w), &x, 0.01);
            g.constrain(&mut x);
        }
        assert_eq!(x[idx::THETA], 10f64.to_radians());
        assert_eq!(x[idx::ALPHA], x[idx::THETA]);
        assert_eq!(x[idx::PITCH_RATE], 0.0);
    }

    /// The touchdown's sink rate is V sin(-gamma); above 3.05 m/s it is hard. The
    /// state is put on the runway with the horizontal speed kept.
    #[test]
    fn touchdown_measures_the_sink_rate() {
        let mut g = Ground::new(GroundSettings::default(), 400.0).unwrap();
        for (gamma_deg, hard) in [(-3.0, false), (-10.0, true)] {
            let gamma = f64::to_radians(gamma_deg);
            let mut x = State { airspeed: 30.0, alpha: 0.1, theta: 0.1 + gamma, altitude: 399.9, ..State::default() }.to_vector();
            g.on_ground = false;
            g.airborne_s = 5.0;
            let Some(ContactEvent::Touchdown { sink_rate_mps, hard: h, .. }) = g.check_touchdown(&mut x, 0.01) else { panic!() };
            assert!((sink_rate_mps - 30.0 * (-gamma).sin()).abs() < 1e-12);
            assert_eq!(h, hard, "{gamma_deg} deg: {sink_rate_mps} m/s");
            assert!(g.on_ground());
            assert!((x[idx::AIRSPEED] - 30.0 * gamma.cos()).abs() < 1e-12 && x[idx::ALTITUDE] == 400.0);
        }
    }

    /// A hop shorter than [`AIRBORNE_MIN_S`] is no landing, unless it is hard.
    #[test]
    fn a_short_hop_is_no_touchdown() {
        let mut g = Ground::new(GroundSettings::default(), 400.0).unwrap();
        let mut x = State { airspeed: 30.0, alpha: 0.1, theta: 0.09, altitude: 399.99, ..State::default() }.to_vector();
        assert_eq!(g.check_touchdown(&mut x, 0.3), None);
        assert!(g.on_ground());
    }

    #[test]
    fn bad_settings_are_named() {
        let s = GroundSettings { tail_strike_pitch_deg: -5.0, ..GroundSettings::default() };
        assert!(Ground::new(s, 0.0).unwrap_err().to_string().contains("tail_strike_pitch_deg"));
        assert!(Ground::new(GroundSettings::default(), FLOOR_M - 1.0).unwrap_err().to_string().contains("elevation_m"));
        assert!(Ground::new(GroundSettings::default(), -400.0).is_ok(), "a runway below sea level");
    }
}
