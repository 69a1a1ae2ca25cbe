//! The landing law, after ArduPlane's glide-slope landing (AP_Landing_Slope): an
//! approach on a straight glide path to the touchdown point, a flare that stops
//! the motor and rounds the sink rate off, then the rollout on the wheels with the
//! nose down and the brakes on.
//!
//! ```text
//! approach: h_path = h_land + max(0, d_to_go) tan(slope)
//!           gamma_cmd = -slope + clamp((h_path - h) / (V T_H), +-GAMMA_CORRECTION_MAX)
//!           throttle = throttle_trim(V_app, -slope) + K_V (V_app - V)
//! flare:    from h - h_land <= LAND_FLARE_ALT, or <= sink x LAND_FLARE_SEC
//!           sink_cmd = max(TECS_LAND_SINK, (h - h_land) / LAND_FLARE_SEC),  throttle 0
//!           gamma_cmd = -asin(sink_cmd / V)
//! both:     theta_cmd = theta + K_GAMMA (gamma_cmd - gamma), at least LAND_PITCH_DEG
//!           (flare), and no more than gamma + alpha_stall - ALPHA_MARGIN
//! rollout:  theta_cmd = rest pitch, throttle 0, brakes on
//! elevator = the takeoff's pitch hold ([`crate::pilot::takeoff::law::pitch_hold_elevator`])
//! ```
//! The approach airspeed V_app is [`APPROACH_STALL_FACTOR`] times the 1 g stall
//! speed at the current shape. The exponential flare (sink proportional to the
//! height, time constant LAND_FLARE_SEC) is TECS's flare height demand, floored at
//! TECS_LAND_SINK so the wheels meet the runway. The law commands; the plant's
//! ground model decides when and how hard the wheels meet the runway. Pure and
//! allocation-free.

use sim::stall::{stall_alpha, stall_speed_1g};
use sim::{Aircraft, State};

use crate::pilot::takeoff::law::pitch_hold_elevator;

/// Approach airspeed over the 1 g stall speed (1.3 V_s: the reference landing
/// approach speed of 14 CFR 23.73).
pub const APPROACH_STALL_FACTOR: f64 = 1.3;
/// AUTOLAND's glide path, rad: 3 deg, the standard ILS glide path (ICAO Annex 10).
pub const AUTOLAND_SLOPE_RAD: f64 = 3.0 * std::f64::consts::PI / 180.0;
/// Time constant of the return to the glide path, s.
const GLIDE_PATH_TIME_S: f64 = 4.0;
/// Largest flight-path correction toward the glide path, rad (3 deg).
const GAMMA_CORRECTION_MAX_RAD: f64 = 0.052;
/// Pitch asked per rad of flight-path error.
const K_GAMMA: f64 = 1.5;
/// Throttle per m/s of approach airspeed error.
const K_V_PER_MPS: f64 = 0.05;
/// The pitch command keeps alpha this far below the stall angle, rad (2 deg).
const ALPHA_MARGIN_RAD: f64 = 0.035;

/// One landing's numbers, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandingPlan {
    /// Elevation of the touchdown point, m AMSL.
    pub touchdown_altitude_m: f64,
    /// Glide-path angle below the horizon, rad (positive descending).
    pub slope_rad: f64,
    /// Approach airspeed, m/s.
    pub approach_airspeed_mps: f64,
    /// Throttle that holds the approach airspeed on the glide path (0 where even idle is too much).
    pub approach_throttle: f64,
    /// `LAND_FLARE_ALT`, m above the touchdown point.
    pub flare_altitude_m: f64,
    /// `LAND_FLARE_SEC`, s (0: flare on the altitude only).
    pub flare_time_s: f64,
    /// `TECS_LAND_SINK`: sink rate the flare ends on, m/s.
    pub flare_sink_mps: f64,
    /// `LAND_PITCH_DEG`: lowest pitch in the flare, rad.
    pub flare_pitch_min_rad: f64,
    /// Pitch of the aircraft on its wheels, rad (the rollout's nose-down pitch).
    pub rest_pitch_rad: f64,
}

/// Where the landing is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandingPhase {
    /// On the glide path, motor on.
    Approach,
    /// Motor stopped, rounding the sink rate off.
    Flare,
    /// On the wheels, braking (a bounce back into the air is flared again).
    Rollout,
}

/// What the landing law commands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandingOutput {
    pub elevator: f64,
    pub throttle: f64,
    pub pitch_command_rad: f64,
}

impl LandingPlan {
    /// The approach airspeed at shape xi and altitude, m/s.
    pub fn approach_airspeed(aircraft: &Aircraft, xi: f64, altitude_m: f64) -> f64 {
        APPROACH_STALL_FACTOR * stall_speed_1g(aircraft, altitude_m, xi)
    }

    /// The throttle that flies `airspeed_mps` down the slope (0 where no trim with
    /// thrust exists: the path is steeper than the idle glide).
    pub fn approach_throttle(aircraft: &Aircraft, xi: f64, altitude_m: f64, airspeed_mps: f64, slope_rad: f64) -> f64 {
        sim::trim(aircraft, airspeed_mps, altitude_m, xi, -slope_rad).map_or(0.0, |t| t.controls.throttle.clamp(0.0, 1.0))
    }

    /// Height above the touchdown point, m.
    pub fn height_m(&self, state: &State) -> f64 {
        state.altitude - self.touchdown_altitude_m
    }

    /// Sink rate now, m/s (positive descending).
    pub fn sink_rate(state: &State) -> f64 {
        -state.climb_rate_mps()
    }

    /// The next phase after observing `state` (on the wheels or not) in `phase`.
    pub fn advance(&self, state: &State, on_ground: bool, phase: LandingPhase) -> LandingPhase {
        if on_ground {
            return LandingPhase::Rollout;
        }
        if phase == LandingPhase::Rollout {
            // A bounce: back in the air, flared again.
            return LandingPhase::Flare;
        }
        let h = self.height_m(state);
        let by_time = self.flare_time_s > 0.0 && h <= Self::sink_rate(state) * self.flare_time_s;
        match phase {
            LandingPhase::Approach if h <= self.flare_altitude_m || by_time => LandingPhase::Flare,
            p => p,
        }
    }

    /// Elevator and throttle for `phase` at `state`, shape xi, `distance_to_go_m`
    /// along the approach to the touchdown point.
    pub fn command(
        &self,
        aircraft: &Aircraft,
        xi: f64,
        state: &State,
        distance_to_go_m: f64,
        phase: LandingPhase,
    ) -> LandingOutput {
        let v = state.airspeed.max(1.0);
        let gamma = state.flight_path_angle();
        let alpha_max = stall_alpha(aircraft, xi) - ALPHA_MARGIN_RAD;
        let (pitch_command_rad, throttle) = match phase {
            LandingPhase::Approach => {
                let h_path = self.touchdown_altitude_m + distance_to_go_m.max(0.0) * self.slope_rad.tan();
                let correction = ((h_path - state.altitude) / (v * GLIDE_PATH_TIME_S))
                    .clamp(-GAMMA_CORRECTION_MAX_RAD, GAMMA_CORRECTION_MAX_RAD);
                let gamma_cmd = -self.slope_rad + correction;
                let theta = (state.theta + K_GAMMA * (gamma_cmd - gamma)).min(gamma + alpha_max);
                let throttle = self.approach_throttle + K_V_PER_MPS * (self.approach_airspeed_mps - state.airspeed);
                (theta, throttle.clamp(0.0, 1.0))
            }
            LandingPhase::Flare => {
                let h = self.height_m(state).max(0.0);
                let sink = if self.flare_time_s > 0.0 { h / self.flare_time_s } else { 0.0 };
                let sink_cmd = sink.max(self.flare_sink_mps);
                let gamma_cmd = -(sink_cmd / v).clamp(-1.0, 1.0).asin();
                let theta = (state.theta + K_GAMMA * (gamma_cmd - gamma)).max(self.flare_pitch_min_rad).min(gamma + alpha_max);
                (theta, 0.0)
            }
            LandingPhase::Rollout => (self.rest_pitch_rad, 0.0),
        };
        LandingOutput { elevator: pitch_hold_elevator(aircraft, xi, state, pitch_command_rad), throttle, pitch_command_rad }
    }
}
