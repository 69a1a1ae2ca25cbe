//! The takeoff law, as ArduPlane flies it: a ground roll at the takeoff throttle
//! with the nose held down, rotation at the rotation airspeed, then a climb-out
//! at the climb pitch with the wings level until the takeoff altitude, where the
//! normal controller takes over.
//!
//! ```text
//! roll:    theta_cmd = rest pitch                     until V >= V_rotate
//! climb:   theta_cmd = theta_climb - k_v max(0, V_min - V)   (never slower than V_min)
//! elevator = de_trim(alpha) + k_theta (theta - theta_cmd) + k_q q
//! ```
//! `de_trim(alpha)` zeroes the pitching moment at the measured alpha
//! ([`sim::stall::moment_trim_elevator`]); the proportional-derivative terms put
//! the pitch where it is asked (positive elevator pitches the nose down). V_min is
//! [`CLIMB_STALL_FACTOR`] times the 1 g stall speed at the current shape. Pure
//! and allocation-free: the pilot calls it each step of the takeoff.

use sim::stall::{moment_trim_elevator, stall_speed_1g};
use sim::{Aircraft, State};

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
/// The climb-out ends this far below the takeoff altitude, m (the controller levels off).
pub const LEVEL_OFF_MARGIN_M: f64 = 5.0;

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
}

/// Where the takeoff is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TakeoffPhase {
    /// On the runway, accelerating with the nose down.
    Roll,
    /// Rotated: pitching up to the climb pitch, on the wheels or in the air.
    Climb,
    /// At the takeoff altitude (less [`LEVEL_OFF_MARGIN_M`]): the normal controller flies.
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

    /// The next phase after observing `state` in `phase`.
    pub fn advance(&self, aircraft: &Aircraft, xi: f64, state: &State, phase: TakeoffPhase) -> TakeoffPhase {
        match phase {
            TakeoffPhase::Roll if state.airspeed >= self.rotate_speed(aircraft, xi, state.altitude) => TakeoffPhase::Climb,
            TakeoffPhase::Climb if state.altitude >= self.target_altitude_amsl_m - LEVEL_OFF_MARGIN_M => TakeoffPhase::Complete,
            p => p,
        }
    }

    /// Elevator and throttle for `phase` at `state`, shape xi.
    pub fn command(&self, aircraft: &Aircraft, xi: f64, state: &State, phase: TakeoffPhase) -> TakeoffOutput {
        let pitch_command_rad = match phase {
            TakeoffPhase::Roll => self.rest_pitch_rad,
            TakeoffPhase::Climb | TakeoffPhase::Complete => {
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
        }
    }

    /// The whole takeoff against the world: roll, rotation at 1.1 V_s, liftoff, a
    /// climb never slower than the law's minimum, to the takeoff altitude, with no
    /// stall. Returns the liftoff airspeed and ground roll.
    fn takeoff(xi: f64) -> (f64, f64) {
        let a = Aircraft::default_aircraft();
        let runway = Runway { elevation_m: 488.0, heading_rad: 0.5, ground: GroundSettings::default() };
        let mut w = World::on_runway(a.clone(), &runway, xi, 0.01, &[], 1).unwrap();
        w.set_brakes(false);
        let p = plan(538.0);
        let mut phase = TakeoffPhase::Roll;
        let mut liftoff = None;
        let v_min = CLIMB_STALL_FACTOR * stall_speed_1g(&a, 488.0, xi);
        for _ in 0..12_000 {
            let s = w.truth();
            phase = p.advance(&a, xi, &s, phase);
            if phase == TakeoffPhase::Complete {
                let (v, roll) = liftoff.expect("lifted off before reaching the altitude");
                assert!(v >= 0.95 * p.rotate_speed(&a, xi, 488.0), "{v}");
                return (v, roll);
            }
            let out = p.command(&a, xi, &s, phase);
            w.step(&ActuatorCommand { elevator: out.elevator, throttle: out.throttle, xi, bank: 0.0 }).unwrap();
            for e in w.events() {
                match e {
                    FlightEvent::Liftoff { airspeed_mps, ground_roll_m, .. } => liftoff = Some((airspeed_mps, ground_roll_m)),
                    FlightEvent::StallStarted { .. } | FlightEvent::DepartureStarted { .. } | FlightEvent::Touchdown { .. } => {
                        panic!("xi {xi}: {e} at {s:?}")
                    }
                    _ => {}
                }
            }
            if liftoff.is_some() && w.truth().altitude > 495.0 {
                assert!(w.truth().airspeed > 0.93 * v_min, "xi {xi}: {:?}", w.truth());
            }
        }
        panic!("xi {xi}: no takeoff: {:?} in {phase:?}", w.truth());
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
