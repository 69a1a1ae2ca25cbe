//! AUTOLAND, as ArduPlane's `ModeAutoLand`: a final approach fix behind home on the
//! runway heading, reached through a circle on the base leg so the aircraft leaves it
//! lined up with the runway, then the glide path from the fix to home.
//!
//! ArduPlane centres a loiter on the base leg, 90 deg off the landing line at the fix
//! (`land_start`), on the side the aircraft is on, turning so that the circle's tangent
//! at the fix points down the runway; it leaves the circle once the heading is lined
//! up with the fix and home (`ModeLoiter::isHeadingLinedUp`), and lands with cross-track
//! from the fix. The circle's radius is the smaller of `WP_LOITER_RAD` and a third of
//! the fix's distance, widened at altitude as every loiter is
//! ([`crate::pilot::navigation::loiter`]). Flying straight to the fix instead would
//! start the glide wherever the fix is passed, in whatever heading: lined up only
//! when it happens to be approached from behind.
//!
//! ArduPlane's circle is a loiter to the fix's altitude (AUTOLAND_WP_ALT, 55 m above
//! home), left lined up once the altitude is reached; here too, so a land command
//! given low in the climb-out climbs to a final it can fly instead of gliding at
//! whatever slope the aircraft's height and a fix behind it give. Unlike ArduPlane's
//! fix (55 m at AUTOLAND_WP_DIST 400 m, a 7.8 deg path for a 1 m foam model) the fix
//! lies on a [`AUTOLAND_SLOPE_RAD`] path, which this aircraft's approach can fly, from
//! the height flown at entry or 55 m, whichever is higher.

use super::*;
use crate::pilot::landing::law::AUTOLAND_SLOPE_RAD;
use crate::pilot::navigation::loiter;

/// The course is lined up with the runway within this, rad (ArduPlane's
/// `isHeadingLinedUp` uses 10 deg).
const LINED_UP_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// ArduPlane's base-leg circle: at most this share of the fix's distance.
const BASE_RADIUS_SHARE: f64 = 1.0 / 3.0;
/// Lined up only near the fix: within this many radii of it.
const NEAR_FIX_RADII: f64 = 0.5;
/// The lowest final approach fix, m above home (ArduPlane's AUTOLAND_WP_ALT default).
const FIX_HEIGHT_MIN_M: f64 = 55.0;
/// The circle is left at the fix's altitude within this, m.
const FIX_ALTITUDE_TOLERANCE_M: f64 = 5.0;

/// Where AUTOLAND is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::pilot) struct AutolandPlan {
    /// The final approach fix (north, east of home, m) and its altitude, m AMSL.
    pub fix: Ne,
    pub fix_altitude_m: f64,
    /// The base-leg circle, until the aircraft leaves it lined up (None: on final).
    pub base: Option<BaseLeg>,
}

/// The circle on the base leg whose tangent at the fix runs down the runway.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(in crate::pilot) struct BaseLeg {
    pub center: Ne,
    pub radius_m: f64,
    pub clockwise: bool,
}

impl BaseLeg {
    /// The circle for a fix at `fix` on a runway of heading `runway_heading_rad` (rad
    /// clockwise from north), radius `radius_m`, on the side of `here`.
    pub fn toward(fix: Ne, runway_heading_rad: f64, radius_m: f64, here: Ne) -> Self {
        let (sh, ch) = runway_heading_rad.sin_cos();
        // The runway's right, looking down it.
        let (rn, re) = (-sh, ch);
        let side = (here.north - fix.north) * rn + (here.east - fix.east) * re;
        let s = if side >= 0.0 { 1.0 } else { -1.0 };
        let center = Ne::new(fix.north + s * radius_m * rn, fix.east + s * radius_m * re);
        // Centred to the right of the fix, the circle runs down the runway there turning right.
        Self { center, radius_m, clockwise: s > 0.0 }
    }

    /// On the circle near the fix, the ground course down the runway.
    pub fn lined_up(&self, fix: Ne, runway_heading_rad: f64, nav: &NavState) -> bool {
        let (vn, ve) = (nav.velocity.north, nav.velocity.east);
        if vn.hypot(ve) < 1.0 {
            return false;
        }
        let course = ve.atan2(vn);
        let off = sim::lateral::wrap_pi(course - runway_heading_rad).abs();
        off < LINED_UP_RAD && nav.position.distance(fix) < NEAR_FIX_RADII * self.radius_m
    }
}

impl Autopilot {
    /// AUTOLAND: the fix behind home on the runway heading at the altitude flown
    /// now, through the base leg (module docs).
    pub(in crate::pilot) fn enter_land(&mut self, obs: &Observation) -> CommandOutcome {
        if obs.on_ground {
            return CommandOutcome::denied("AUTOLAND refused: on the ground");
        }
        let height = (obs.state.altitude - self.home.altitude_amsl_m).max(FIX_HEIGHT_MIN_M);
        let fix_altitude_m = self.home.altitude_amsl_m + height;
        let distance = height / AUTOLAND_SLOPE_RAD.tan();
        let heading = self.home.heading_rad;
        let (sh, ch) = heading.sin_cos();
        let fix = Ne::new(-distance * ch, -distance * sh);
        let (scaling, min_radius_m) = self.loiter_plan(obs);
        let asked = self.params.read(names::WP_LOITER_RAD).abs().min(BASE_RADIUS_SHARE * distance);
        let radius_m = loiter::loiter_radius(asked.max(1.0), &scaling).max(min_radius_m);
        let here = Ne::new(obs.state.north, obs.state.east);
        let base = BaseLeg::toward(fix, heading, radius_m, here);
        self.autoland = Some(AutolandPlan { fix, fix_altitude_m, base: Some(base) });
        // The fix's altitude on the way to it, where it is a legal target.
        let _ = self.setpoints.set_altitude(&self.aircraft, fix_altitude_m, obs.xi, self.xi_command);
        self.mode = FlightMode::Land;
        self.notify(Severity::Info, format!("AUTOLAND: final approach from {:.0}m before home", distance));
        CommandOutcome::Accepted
    }

    /// AUTOLAND's course: the base-leg circle until lined up, then the landing on the
    /// line from the fix to home.
    pub(in crate::pilot) fn autoland_target(&mut self, obs: &Observation) -> NavTarget {
        if let Some(l) = self.landing {
            return NavTarget::Leg { from: l.from, to: l.aim };
        }
        let Some(mut plan) = self.autoland else {
            return NavTarget::Leg { from: self.nav.mode_anchor, to: Ne::default() };
        };
        let heading = self.home.heading_rad;
        if let Some(base) = plan.base {
            let at_altitude = (obs.state.altitude - plan.fix_altitude_m).abs() < FIX_ALTITUDE_TOLERANCE_M;
            if !(at_altitude && base.lined_up(plan.fix, heading, &nav_state(obs))) {
                return NavTarget::Loiter { center: base.center, radius_m: base.radius_m, clockwise: base.clockwise };
            }
            plan.base = None;
            self.autoland = Some(plan);
        }
        let outcome = self.start_landing(plan.fix, Ne::default(), self.home.altitude_amsl_m, obs);
        if let Some(why) = outcome.reason() {
            self.notify(Severity::Warning, why.to_owned());
        }
        NavTarget::Leg { from: plan.fix, to: Ne::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nav(n: f64, e: f64, vn: f64, ve: f64) -> NavState {
        NavState { position: Ne::new(n, e), velocity: Ne::new(vn, ve) }
    }

    #[test]
    fn the_base_leg_is_on_the_aircrafts_side_turning_onto_the_runway() {
        let fix = Ne::new(-1500.0, 0.0);
        // Runway heading north; the aircraft east of the centreline: the circle east, right turns.
        let b = BaseLeg::toward(fix, 0.0, 400.0, Ne::new(0.0, 800.0));
        assert_eq!((b.center, b.clockwise), (Ne::new(-1500.0, 400.0), true));
        let b = BaseLeg::toward(fix, 0.0, 400.0, Ne::new(0.0, -800.0));
        assert_eq!((b.center, b.clockwise), (Ne::new(-1500.0, -400.0), false));
        // At the fix on the circle, going north: lined up; going south or far off: not.
        assert!(b.lined_up(fix, 0.0, &nav(-1500.0, 0.0, 35.0, 0.0)));
        assert!(!b.lined_up(fix, 0.0, &nav(-1500.0, 0.0, -35.0, 0.0)));
        assert!(!b.lined_up(fix, 0.0, &nav(-1500.0, -800.0, 35.0, 0.0)));
    }
}
