//! Navigation over the ground, as ArduPlane's L1: the guidance is fed the GPS
//! position and ground velocity (air velocity plus wind), so legs and circles
//! are tracked over the ground in wind; and loiter circles are widened at
//! altitude and bounded by the bank as [`super::loiter`] (ArduPlane's
//! `AP_L1_Control::loiter_radius`), with the bank the stall margin leaves at
//! the reference airspeed as the loiter bank limit (or `NAVL1_LIM_BANK` when
//! smaller). Everything a circle's radius depends on is the reference's or a
//! parameter, not a measurement, so a circle keeps its size in gusts and its
//! centre stays put; the bank limit is judged on the low-passed airspeed.

use super::loiter::{self, LoiterScaling};
use super::*;

/// A circle is never tighter than this many times the turn at the bank limit:
/// the bank command keeps room to correct.
pub(in crate::pilot) const TURN_RADIUS_MARGIN: f64 = 1.1;
/// Least bank a circle is planned with, rad: a circle is flown even where the
/// stall margin leaves almost no bank.
const LOITER_BANK_MIN_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Time constant of the airspeed the bank limit is judged on, s: the stall
/// margin's bank is steep in airspeed near the stall, so an unfiltered, noisy
/// airspeed would cut the bank in and out and a circle would wander.
const AIRSPEED_FILTER_S: f64 = 1.0;

impl Autopilot {
    /// Low-passes the measured airspeed (first order, [`AIRSPEED_FILTER_S`]).
    pub(in crate::pilot) fn filter_airspeed(&mut self, obs: &Observation, dt: f64) {
        let v = obs.state.airspeed;
        if !v.is_finite() {
            return;
        }
        let k = (dt / AIRSPEED_FILTER_S).clamp(0.0, 1.0);
        self.nav.airspeed_filtered_mps += k * (v - self.nav.airspeed_filtered_mps);
    }

    /// How loiter radii widen now, and the tightest circle, m.
    pub(in crate::pilot) fn loiter_plan(&self, obs: &Observation) -> (LoiterScaling, f64) {
        let airspeed = self.setpoints.reference().airspeed;
        // The span schedule morphs to the span a circle needs: circles are planned for it.
        let bank = self.bank_limit_for_xi(airspeed, self.circle_planning_xi(obs)).max(LOITER_BANK_MIN_RAD);
        let min_radius_m = TURN_RADIUS_MARGIN * l1::min_turn_radius(airspeed, bank);
        // The bank whose turn is the margin's wider one.
        let stall_bank = (bank.tan() / TURN_RADIUS_MARGIN).atan();
        let lim_bank = self.params.get(names::NAVL1_LIM_BANK).unwrap_or(0.0).to_radians();
        let bank_limit_rad = if lim_bank > 0.0 { lim_bank.min(stall_bank) } else { stall_bank };
        let eas2tas = loiter::eas2tas(obs.air_density_kgpm3);
        (LoiterScaling { eas2tas, target_airspeed_eas_mps: airspeed / eas2tas, bank_limit_rad }, min_radius_m)
    }
}

/// Position and ground velocity for the guidance.
pub(in crate::pilot) fn nav_state(obs: &Observation) -> NavState {
    let (vn, ve) = obs.ground_velocity_ne_mps;
    NavState { position: Ne::new(obs.state.north, obs.state.east), velocity: Ne::new(vn, ve) }
}

/// Position and velocity of a state in still air (a trim, before any measurement).
pub(in crate::pilot) fn still_air_nav_state(state: &State) -> NavState {
    let (vn, ve) = state.velocity_ne();
    NavState { position: Ne::new(state.north, state.east), velocity: Ne::new(vn, ve) }
}
