//! The takeoff, as ArduPlane flies it: a ground roll at the takeoff throttle with
//! the nose held down, rotation at the rotation airspeed, and from the liftoff a
//! climb-out at the takeoff throttle and the climb pitch to the takeoff altitude.
//!
//! On the wheels the aircraft is flown by a pitch-hold law (the controllers' model
//! is free flight, which the runway is not):
//!
//! ```text
//! roll:    theta_cmd = rest pitch                            until V >= V_rotate
//! rotate:  theta_cmd = theta_climb - k_v max(0, V_min - V)   until the wheels leave
//! elevator = de_trim(alpha) + k_theta (theta - theta_cmd) + k_q q
//! ```
//! `de_trim(alpha)` zeroes the pitching moment at the measured alpha
//! ([`sim::stall::moment_trim_elevator`]); the proportional-derivative terms put
//! the pitch where it is asked (positive elevator pitches the nose down). V_min is
//! [`CLIMB_STALL_FACTOR`] times the 1 g stall speed at the current shape.
//!
//! In the air the longitudinal controller flies the climb-out, regulating to the
//! steady climb of [`TakeoffPlan::climb_trim`], which the pilot re-solves at the
//! reference's altitude every controller sample: at the takeoff throttle, the
//! airspeed whose steady climb has the climb pitch (ArduPlane's TECS in takeoff
//! likewise holds the throttle and flies the pitch), never below V_min. Where the
//! thrust cannot give that pitch even at V_min, the climb is flown at V_min at a
//! lower pitch: the airspeed comes before the pitch. Pure and allocation-free.

use sim::glide::trim_at_throttle;
use sim::stall::{moment_trim_elevator, stall_speed_1g};
use sim::{Aircraft, State, Trim, TrimError};

/// Pitch-hold gain, rad of elevator per rad of pitch error.
const K_THETA: f64 = 1.5;
/// Pitch-rate damping, rad of elevator per rad/s.
const K_Q: f64 = 0.6;
/// Pitch given up per m/s below the climb's minimum airspeed, rad s/m (2 deg per m/s).
const K_AIRSPEED_RAD_S_PER_M: f64 = 0.035;
/// The climb-out is flown at no less than this times the 1 g stall speed
/// (a 1.2 V_s climb speed is the usual light-aircraft minimum, 14 CFR 23.65).
pub const CLIMB_STALL_FACTOR: f64 = 1.2;
/// Default rotation airspeed over the 1 g stall speed (`TKOFF_ROTATE_SPD` = 0).
pub const ROTATE_STALL_FACTOR: f64 = 1.1;
/// The climb-out ends at least this far below the takeoff altitude, m (the controller levels off).
pub const LEVEL_OFF_MARGIN_M: f64 = 5.0;
/// Vertical deceleration the level-off is planned for, m/s^2 (0.1 g: a gentle
/// push-over; ArduPilot's TECS allows `TECS_VERT_ACC`, 7 m/s^2).
pub const LEVEL_OFF_ACCELERATION_MPS2: f64 = 1.0;
/// Time in which the climb-out reference asks to make up an airspeed shortfall, s.
pub const CLIMB_ACCELERATION_TIME_S: f64 = 2.0;
/// Largest acceleration the climb-out reference asks for, m/s^2 (0.15 g).
pub const CLIMB_ACCELERATION_MAX_MPS2: f64 = 1.5;
/// The climb airspeed is solved to this pitch, rad (about 1 mm/s of airspeed).
const CLIMB_PITCH_TOLERANCE_RAD: f64 = 1e-5;
/// First step of the climb-airspeed search from its guess, m/s.
const CLIMB_PROBE_STEP_MPS: f64 = 0.5;
/// Iterations of the climb-airspeed search (bisection halves 35 m/s below 1e-4 m/s in 30).
const CLIMB_SEARCH_ITERATIONS: usize = 40;

/// One takeoff's numbers, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TakeoffPlan {
    /// Throttle of the roll and climb, fraction 0..1.
    pub throttle: f64,
    /// Rotation airspeed, m/s (0: [`ROTATE_STALL_FACTOR`] times the stall speed).
    pub rotate_speed_mps: f64,
    /// Climb-out pitch, rad.
    pub climb_pitch_rad: f64,
    /// Where the climb ends, m above mean sea level.
    pub target_altitude_amsl_m: f64,
    /// Pitch of the aircraft standing on its wheels, rad.
    pub rest_pitch_rad: f64,
    /// Fastest climb airspeed, m/s (the airspeed limit).
    pub airspeed_max_mps: f64,
}

/// Where the takeoff is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TakeoffPhase {
    /// On the runway, accelerating with the nose down.
    Roll,
    /// Rotated: pitching up to the climb pitch on the wheels, until they leave the runway.
    Rotate,
    /// In the air: the controller climbs out on [`TakeoffPlan::climb_trim`].
    Climb,
    /// Where the level-off begins ([`TakeoffPlan::level_off_altitude`]): the
    /// controller flies to the takeoff altitude.
    Complete,
}

/// What the takeoff law commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TakeoffOutput {
    pub elevator: f64,
    pub throttle: f64,
    pub pitch_command_rad: f64,
}

impl TakeoffPlan {
    /// The rotation airspeed at shape xi and altitude, m/s.
    pub fn rotate_speed(&self, aircraft: &Aircraft, xi: f64, altitude_m: f64) -> f64 {
        if self.rotate_speed_mps > 0.0 {
            self.rotate_speed_mps
        } else {
            ROTATE_STALL_FACTOR * stall_speed_1g(aircraft, altitude_m, xi)
        }
    }

    /// Where the climb-out hands over to the level-off, m AMSL: far enough below
    /// the takeoff altitude for an aircraft climbing at `climb_rate_mps` to level
    /// at [`LEVEL_OFF_ACCELERATION_MPS2`] (v^2 / 2a), and at least [`LEVEL_OFF_MARGIN_M`].
    pub fn level_off_altitude(&self, climb_rate_mps: f64) -> f64 {
        let braking = climb_rate_mps.max(0.0).powi(2) / (2.0 * LEVEL_OFF_ACCELERATION_MPS2);
        self.target_altitude_amsl_m - braking.max(LEVEL_OFF_MARGIN_M)
    }

    /// The next phase after observing `state` in `phase` (`on_ground`: weight on the
    /// wheels); the climb ends at `level_off_altitude_m`.
    pub fn advance(
        &self,
        aircraft: &Aircraft,
        xi: f64,
        state: &State,
        on_ground: bool,
        level_off_altitude_m: f64,
        phase: TakeoffPhase,
    ) -> TakeoffPhase {
        match phase {
            TakeoffPhase::Roll if state.airspeed >= self.rotate_speed(aircraft, xi, state.altitude) => TakeoffPhase::Rotate,
            TakeoffPhase::Rotate if !on_ground => TakeoffPhase::Climb,
            TakeoffPhase::Climb if state.altitude >= level_off_altitude_m => TakeoffPhase::Complete,
            p => p,
        }
    }

    /// The steady climb-out at `altitude_m` and shape xi, wings level: at the
    /// takeoff throttle, at the airspeed whose steady climb has the climb pitch,
    /// within [V_min, `airspeed_max_mps`] (V_min = [`CLIMB_STALL_FACTOR`] x the 1 g
    /// stall speed). Pitch falls as the airspeed rises on a fixed throttle (less
    /// excess thrust, less alpha), so the search brackets a single root; at V_min
    /// the pitch may be below the climb pitch (thrust too weak for it), at the
    /// fastest above it (ArduPlane's takeoff pitch is a minimum). `airspeed_guess_mps`
    /// (the last sample's) starts the search.
    pub fn climb_trim(&self, aircraft: &Aircraft, altitude_m: f64, xi: f64, airspeed_guess_mps: f64) -> Result<Trim, TrimError> {
        let throttle = self.throttle.clamp(0.0, 1.0);
        let trim_at = |v: f64| trim_at_throttle(aircraft, v, altitude_m, xi, 0.0, throttle);
        let v_lo = CLIMB_STALL_FACTOR * stall_speed_1g(aircraft, altitude_m, xi);
        let v_hi = self.airspeed_max_mps.max(v_lo);
        let slow = trim_at(v_lo)?;
        if slow.state.theta <= self.climb_pitch_rad {
            return Ok(slow);
        }
        let excess = |t: &Trim| t.state.theta - self.climb_pitch_rad;
        // Secant from the guess, kept inside the bracket; bisection where it strays.
        let (mut lo, mut hi) = (v_lo, v_hi);
        let fast = trim_at(hi)?;
        if excess(&fast) >= 0.0 {
            return Ok(fast);
        }
        let mut v = if airspeed_guess_mps.is_finite() { airspeed_guess_mps.clamp(lo, hi) } else { 0.5 * (lo + hi) };
        let mut previous: Option<(f64, f64)> = None;
        for _ in 0..CLIMB_SEARCH_ITERATIONS {
            let t = trim_at(v)?;
            let f = excess(&t);
            if f.abs() < CLIMB_PITCH_TOLERANCE_RAD {
                return Ok(t);
            }
            if f > 0.0 {
                lo = v;
            } else {
                hi = v;
            }
            // The first step probes half a metre per second toward the root (faster if the pitch is too high).
            let next = previous.map_or(v + CLIMB_PROBE_STEP_MPS.copysign(f), |(v0, f0)| v - f * (v - v0) / (f - f0));
            let secant = Some(next).filter(|s| s.is_finite() && *s > lo && *s < hi);
            previous = Some((v, f));
            v = secant.unwrap_or(0.5 * (lo + hi));
        }
        Err(TrimError::NoConvergence { residual: (hi - lo).abs() })
    }

    /// The climb-out reference while the airspeed is short of the climb trim's:
    /// the trim's path lowered by the flight-path angle that the acceleration
    /// `shortfall / CLIMB_ACCELERATION_TIME_S` (at most [`CLIMB_ACCELERATION_MAX_MPS2`])
    /// costs on the same thrust, `a / g` (the along-path equation `V' = (T - D)/m -
    /// g sin(gamma)`), pitch lowered with it, alpha kept. On the trim's own path
    /// the controller weighs the pitch it would give up against the airspeed it
    /// lacks and makes the airspeed up at a fraction of this; TECS likewise
    /// trades height rate for speed rate. At or above the trim airspeed, the trim.
    pub fn accelerating_climb(trim: &Trim, airspeed_mps: f64) -> Trim {
        let shortfall = trim.state.airspeed - airspeed_mps;
        if shortfall.is_nan() || shortfall <= 0.0 {
            return *trim;
        }
        let a = (shortfall / CLIMB_ACCELERATION_TIME_S).min(CLIMB_ACCELERATION_MAX_MPS2);
        let dgamma = (a / sim::atmosphere::G0).min(trim.flight_path_angle.max(0.0));
        let mut t = *trim;
        t.flight_path_angle -= dgamma;
        t.state.theta -= dgamma;
        t
    }

    /// Elevator and throttle on the wheels, for `phase` at `state`, shape xi.
    pub fn command(&self, aircraft: &Aircraft, xi: f64, state: &State, phase: TakeoffPhase) -> TakeoffOutput {
        let pitch_command_rad = match phase {
            TakeoffPhase::Roll => self.rest_pitch_rad,
            TakeoffPhase::Rotate | TakeoffPhase::Climb | TakeoffPhase::Complete => {
                let v_min = CLIMB_STALL_FACTOR * stall_speed_1g(aircraft, state.altitude, xi);
                let slow = (v_min - state.airspeed).max(0.0);
                (self.climb_pitch_rad - K_AIRSPEED_RAD_S_PER_M * slow).max(self.rest_pitch_rad)
            }
        };
        let elevator = pitch_hold_elevator(aircraft, xi, state, pitch_command_rad);
        TakeoffOutput { elevator, throttle: self.throttle.clamp(0.0, 1.0), pitch_command_rad }
    }
}

/// The elevator that holds `pitch_command_rad`: the moment trim at the measured
/// alpha plus the proportional-derivative pitch terms, inside the elevator's travel
/// (the takeoff's, the landing's and FBWA's pitch loop).
pub fn pitch_hold_elevator(aircraft: &Aircraft, xi: f64, state: &State, pitch_command_rad: f64) -> f64 {
    let trim = moment_trim_elevator(aircraft, xi, state.alpha);
    (trim + K_THETA * (state.theta - pitch_command_rad) + K_Q * state.pitch_rate)
        .clamp(aircraft.elevator_min(), aircraft.elevator_max())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::events::FlightEvent;
    use sim::ground::GroundSettings;
    use sim::{ActuatorCommand, Runway, World};

    fn plan(target: f64) -> TakeoffPlan {
        TakeoffPlan {
            throttle: 1.0,
            rotate_speed_mps: 0.0,
            climb_pitch_rad: 12f64.to_radians(),
            target_altitude_amsl_m: target,
            rest_pitch_rad: 0.0,
            airspeed_max_mps: 60.0,
        }
    }

    /// The law on the wheels against the world: roll, rotation at 1.1 V_s, liftoff
    /// with no stall and no touchdown, where the controller's climb-out begins.
    /// Returns the liftoff airspeed and ground roll.
    fn takeoff(xi: f64) -> (f64, f64) {
        let a = Aircraft::default_aircraft();
        let runway = Runway { elevation_m: 488.0, heading_rad: 0.5, ground: GroundSettings::default() };
        let mut w = World::on_runway(a.clone(), &runway, xi, 0.01, &[], 1).unwrap();
        w.set_brakes(false);
        let p = plan(538.0);
        let mut phase = TakeoffPhase::Roll;
        let mut liftoff = None;
        for _ in 0..12_000 {
            let s = w.truth();
            phase = p.advance(&a, xi, &s, w.on_ground(), p.level_off_altitude(0.0), phase);
            if phase == TakeoffPhase::Climb {
                let (v, roll) = liftoff.expect("the wheels left with a liftoff event");
                assert!(v >= 0.95 * p.rotate_speed(&a, xi, 488.0), "{v}");
                assert!(s.pitch_rate > 0.0 && s.theta > 0.0, "rotated: {s:?}");
                return (v, roll);
            }
            let out = p.command(&a, xi, &s, phase);
            w.step(&ActuatorCommand { elevator: out.elevator, throttle: out.throttle, xi, aileron: 0.0, rudder: 0.0 }).unwrap();
            for e in w.events() {
                match e {
                    FlightEvent::Liftoff { airspeed_mps, ground_roll_m, .. } => liftoff = Some((airspeed_mps, ground_roll_m)),
                    FlightEvent::StallStarted { .. } | FlightEvent::DepartureStarted { .. } | FlightEvent::Touchdown { .. } => {
                        panic!("xi {xi}: {e} at {s:?}")
                    }
                    _ => {}
                }
            }
        }
        panic!("xi {xi}: no takeoff: {:?} in {phase:?}", w.truth());
    }

    /// The climb-out trim has the climb pitch at the takeoff throttle, is re-solved
    /// (not held) as the climb goes up, starts from any guess, and keeps V_min where
    /// the thrust cannot give the pitch.
    #[test]
    fn the_climb_trim_flies_the_pitch_on_the_takeoff_throttle() {
        let a = Aircraft::default_aircraft();
        let p = plan(1000.0);
        for xi in [0.0, 0.5, 1.0] {
            let low = p.climb_trim(&a, 488.0, xi, f64::NAN).unwrap();
            let v_min = CLIMB_STALL_FACTOR * stall_speed_1g(&a, 488.0, xi);
            println!(
                "xi {xi}: climb at {:.1} m/s ({:.2} V_s), pitch {:.2} deg, gamma {:.1} deg, {:.1} m/s up",
                low.state.airspeed,
                low.state.airspeed / stall_speed_1g(&a, 488.0, xi),
                low.state.theta.to_degrees(),
                low.flight_path_angle.to_degrees(),
                low.state.airspeed * low.flight_path_angle.sin(),
            );
            assert_eq!(low.controls.throttle, 1.0);
            assert!(low.state.airspeed >= v_min && low.flight_path_angle > 0.0, "xi {xi}: {low:?}");
            if low.state.airspeed == v_min {
                // The short wing at 488 m: full throttle cannot give 12 deg at V_min.
                assert!(low.state.theta < p.climb_pitch_rad, "xi {xi}: {low:?}");
                continue;
            }
            assert!((low.state.theta - p.climb_pitch_rad).abs() < CLIMB_PITCH_TOLERANCE_RAD, "xi {xi}: {low:?}");
            for guess in [v_min, 59.0, low.state.airspeed + 0.1] {
                let again = p.climb_trim(&a, 488.0, xi, guess).unwrap();
                assert!((again.state.airspeed - low.state.airspeed).abs() < 0.01, "xi {xi} from {guess}: {again:?}");
            }
            // 1 km higher the air is thinner: another trim, the same pitch.
            let high = p.climb_trim(&a, 1488.0, xi, low.state.airspeed).unwrap();
            assert!((high.state.theta - p.climb_pitch_rad).abs() < CLIMB_PITCH_TOLERANCE_RAD);
            assert!((high.state.airspeed - low.state.airspeed).abs() > 0.05, "xi {xi}: {low:?} {high:?}");
            println!("  at 1488 m: {:.1} m/s", high.state.airspeed);
        }
        // A pitch the thrust cannot hold at V_min: V_min, at a lower pitch.
        let steep = TakeoffPlan { climb_pitch_rad: 40f64.to_radians(), ..p };
        let t = steep.climb_trim(&a, 488.0, 0.0, 30.0).unwrap();
        assert!((t.state.airspeed - CLIMB_STALL_FACTOR * stall_speed_1g(&a, 488.0, 0.0)).abs() < 1e-9);
        assert!(t.state.theta < steep.climb_pitch_rad);
    }

    #[test]
    fn the_level_off_leaves_room_to_brake_the_climb() {
        let p = plan(538.0);
        assert_eq!(p.level_off_altitude(1.0), 538.0 - LEVEL_OFF_MARGIN_M);
        assert!((p.level_off_altitude(5.0) - (538.0 - 12.5)).abs() < 1e-9);
    }

    /// The long span lifts off slower and after a shorter roll: the morph as a takeoff aid.
    #[test]
    fn the_law_takes_off_and_the_long_span_rolls_shorter() {
        let (v0, roll0) = takeoff(0.0);
        let (v1, roll1) = takeoff(1.0);
        println!("liftoff xi 0: {v0:.1} m/s after {roll0:.0} m; xi 1: {v1:.1} m/s after {roll1:.0} m");
        assert!(v1 < v0 - 5.0 && roll1 < 0.7 * roll0, "xi 0: {v0:.1} m/s, {roll0:.0} m; xi 1: {v1:.1} m/s, {roll1:.0} m");
    }
}
