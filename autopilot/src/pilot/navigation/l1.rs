//! Lateral guidance: the L1 nonlinear guidance law of Park, Deyst and How,
//! "A New Nonlinear Guidance Logic for Trajectory Tracking", AIAA Guidance,
//! Navigation and Control Conference, 2004 (AIAA 2004-4900), for straight legs
//! and loiter circles, in the form ArduPilot flies it (`libraries/AP_L1_Control`:
//! L1 distance from a period and a damping ratio, and a capture/PD circle
//! controller for loiters). Output: a lateral acceleration and the bank angle
//! of the coordinated turn that makes it.
//!
//! ```text
//! L1    = zeta T V / pi                    (look-ahead distance from period T and damping zeta)
//! a_cmd = K V^2 / L1 sin(eta),  K = 4 zeta^2    (Park et al.: K = 2 for zeta = 1/sqrt 2)
//! phi   = atan(a_cmd / g), saturated at the bank limit
//! ```
//! On a leg, eta = eta1 + eta2: eta2 the angle of the velocity to the leg, eta1 =
//! asin(cross-track / L1) (at most 45 deg, so a far-off aircraft intercepts at 45 deg).
//! A leg is the whole line through its two points: past its end it keeps the
//! line (the mission executor decides when the leg is done). On a circle the
//! capture law above steers toward the centre until the circle's own PD law on
//! radial error and radial speed, plus the centripetal term V_t^2 / r, asks for
//! more turn; then that one flies.
//!
//! Frame: north-east local tangent plane, m; angles rad, heading clockwise from
//! north; lateral acceleration and bank positive to the right. Pure functions,
//! no allocation.

use sim::lateral;

/// A point on the local tangent plane, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ne {
    pub north: f64,
    pub east: f64,
}

impl Ne {
    pub fn new(north: f64, east: f64) -> Self {
        Self { north, east }
    }

    fn sub(self, o: Ne) -> Ne {
        Ne::new(self.north - o.north, self.east - o.east)
    }

    fn dot(self, o: Ne) -> f64 {
        self.north * o.north + self.east * o.east
    }

    /// 2-D cross product north x east - east x north (ArduPilot's `%`): positive when
    /// `o` points to the left of `self`.
    fn cross(self, o: Ne) -> f64 {
        self.north * o.east - self.east * o.north
    }

    fn norm(self) -> f64 {
        self.north.hypot(self.east)
    }

    fn scale(self, k: f64) -> Ne {
        Ne::new(self.north * k, self.east * k)
    }

    /// Distance to `o`, m.
    pub fn distance(self, o: Ne) -> f64 {
        o.sub(self).norm()
    }

    /// Bearing from here to `o`, rad clockwise from north in [0, 2 pi).
    pub fn bearing_to(self, o: Ne) -> f64 {
        let d = o.sub(self);
        d.east.atan2(d.north).rem_euclid(std::f64::consts::TAU)
    }
}

/// Tuning of the L1 law. Defaults are ArduPlane's NAVL1_PERIOD and NAVL1_DAMPING.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidanceSettings {
    /// L1 period T, s: larger is gentler.
    pub period_s: f64,
    /// L1 damping ratio zeta.
    pub damping: f64,
    /// Bank limit, rad (the smaller of the roll limit and the stall-margin bank).
    pub bank_limit_rad: f64,
}

impl Default for GuidanceSettings {
    /// The parameters' defaults (NAVL1_PERIOD, NAVL1_DAMPING, ROLL_LIMIT_DEG).
    fn default() -> Self {
        use interface::{names, ParamTable};
        Self {
            period_s: ParamTable::default_of(names::NAVL1_PERIOD),
            damping: ParamTable::default_of(names::NAVL1_DAMPING),
            bank_limit_rad: ParamTable::default_of(names::ROLL_LIMIT_DEG).to_radians(),
        }
    }
}

/// Where to fly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NavTarget {
    /// The line from `from` through `to`.
    Leg { from: Ne, to: Ne },
    /// A circle; `clockwise` seen from above (right turns).
    Loiter { center: Ne, radius_m: f64, clockwise: bool },
}

impl NavTarget {
    /// The circle round `center` of radius `|radius_m|`, clockwise unless `radius_m` is
    /// negative (ArduPilot's convention), never tighter than `min_radius_m`.
    pub fn circle(center: Ne, radius_m: f64, min_radius_m: f64) -> Self {
        NavTarget::Loiter { center, radius_m: radius_m.abs().max(min_radius_m), clockwise: radius_m >= 0.0 }
    }
}

/// What the guidance knows: position and ground velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavState {
    pub position: Ne,
    /// Ground velocity (north, east), m/s.
    pub velocity: Ne,
}

/// One guidance step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidanceOutput {
    /// Lateral acceleration demanded, m/s^2, positive right (before the bank limit).
    pub lateral_acceleration: f64,
    /// Bank command, rad, inside the bank limit.
    pub bank_command: f64,
    /// Cross-track error, m: right of the leg positive; outside the circle positive.
    pub cross_track_m: f64,
    /// Distance to the leg's end point or to the circle's centre, m.
    pub distance_m: f64,
    /// Bearing to the leg's end point or the circle's centre, rad.
    pub target_bearing_rad: f64,
}

/// Smallest ground speed used in the law, m/s (keeps L1 and directions defined).
const MIN_SPEED_MPS: f64 = 1.0;

/// Radius of the tightest level turn at `airspeed` within `bank_limit_rad`, m.
pub fn min_turn_radius(airspeed: f64, bank_limit_rad: f64) -> f64 {
    lateral::turn_radius(airspeed, bank_limit_rad.max(1e-3))
}

/// The L1 law for `target` at `nav`.
pub fn guide(settings: &GuidanceSettings, nav: &NavState, target: &NavTarget) -> GuidanceOutput {
    let speed = nav.velocity.norm().max(MIN_SPEED_MPS);
    let vel = if nav.velocity.norm() < MIN_SPEED_MPS { Ne::new(speed, 0.0) } else { nav.velocity };
    let l1 = (settings.damping * settings.period_s * speed / std::f64::consts::PI).max(1.0);
    let k_l1 = 4.0 * settings.damping * settings.damping;
    let l1_acceleration =
        |eta: f64| k_l1 * speed * speed / l1 * eta.clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2).sin();
    let (accel, cross_track_m, aim) = match *target {
        NavTarget::Leg { from, to } => {
            let ab = to.sub(from);
            // A degenerate leg is the line from here to its point.
            let ab = if ab.norm() < 1e-3 { to.sub(nav.position) } else { ab };
            let ab_unit = if ab.norm() < 1e-3 { vel.scale(1.0 / speed) } else { ab.scale(1.0 / ab.norm()) };
            let a_air = nav.position.sub(from);
            let eta = if a_air.norm() > l1 && a_air.dot(ab_unit) / a_air.norm() < -std::f64::consts::FRAC_1_SQRT_2 {
                // Far behind the leg's start: fly to the start first (ArduPilot does the same).
                let to_a = a_air.scale(-1.0 / a_air.norm());
                vel.cross(to_a).atan2(vel.dot(to_a))
            } else {
                let eta2 = vel.cross(ab_unit).atan2(vel.dot(ab_unit));
                let eta1 =
                    (a_air.cross(ab_unit) / l1).clamp(-std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2).asin();
                eta1 + eta2
            };
            // Right of the leg (positive) is where a_air x ab is negative.
            (l1_acceleration(eta), -a_air.cross(ab_unit), to)
        }
        NavTarget::Loiter { center, radius_m, clockwise } => {
            let dir = if clockwise { 1.0 } else { -1.0 };
            let radius = radius_m.abs().max(1.0);
            let omega = std::f64::consts::TAU / settings.period_s;
            let (kx, kv) = (omega * omega, 2.0 * settings.damping * omega);
            let a_air = nav.position.sub(center);
            let dist = a_air.norm();
            let a_unit = if dist > 0.1 { a_air.scale(1.0 / dist) } else { vel.scale(1.0 / speed) };
            let xtrack_vel_cap = a_unit.cross(vel);
            let ltrack_vel_cap = -vel.dot(a_unit);
            let capture = l1_acceleration(xtrack_vel_cap.atan2(ltrack_vel_cap));
            let xtrack_err = dist - radius;
            let mut pd = xtrack_err * kx - ltrack_vel_cap * kv;
            let vel_tangent = xtrack_vel_cap * dir;
            // Moving away from the centre while turning the wrong way: do not let the
            // PD term fight the turn round.
            if ltrack_vel_cap < 0.0 && vel_tangent < 0.0 {
                pd = pd.max(0.0);
            }
            let centripetal = vel_tangent * vel_tangent / (0.5 * radius).max(radius + xtrack_err);
            let circle = dir * (pd + centripetal);
            let accel = if xtrack_err > 0.0 && dir * capture < dir * circle { capture } else { circle };
            (accel, xtrack_err, center)
        }
    };
    let limit = settings.bank_limit_rad.abs().min(lateral::BANK_ABS_MAX_RAD);
    let accel = if accel.is_finite() { accel } else { 0.0 };
    let bank_command = lateral::bank_for_lateral_acceleration(accel).clamp(-limit, limit);
    GuidanceOutput {
        lateral_acceleration: accel,
        bank_command,
        cross_track_m,
        distance_m: nav.position.distance(aim),
        target_bearing_rad: nav.position.bearing_to(aim),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point-mass aircraft at constant speed with the plant's first-order roll loop
    /// (tau 1 s) and coordinated turns, flown by the guidance at 10 Hz for `seconds`.
    /// Returns the trajectory's (time, position, heading) at each step.
    fn fly(start: Ne, heading: f64, speed: f64, target: NavTarget, seconds: f64, mut each: impl FnMut(f64, Ne, f64)) {
        let settings = GuidanceSettings { bank_limit_rad: 30f64.to_radians(), ..GuidanceSettings::default() };
        let (mut p, mut psi, mut phi, mut cmd) = (start, heading, 0.0f64, 0.0);
        let dt = 0.01;
        for k in 0..(seconds / dt) as usize {
            if k % 10 == 0 {
                let nav = NavState { position: p, velocity: Ne::new(speed * psi.cos(), speed * psi.sin()) };
                cmd = guide(&settings, &nav, &target).bank_command;
            }
            phi += (cmd - phi) / 1.0 * dt;
            psi += lateral::turn_rate(speed, phi) * dt;
            p = Ne::new(p.north + speed * psi.cos() * dt, p.east + speed * psi.sin() * dt);
            each(k as f64 * dt, p, psi);
        }
    }

    /// From 300 m right of a northbound line, heading east (away from it), at 40 m/s:
    /// the aircraft turns back and settles on the line within 5 m after 90 s and stays.
    #[test]
    fn converges_onto_a_line() {
        let target = NavTarget::Leg { from: Ne::new(0.0, 0.0), to: Ne::new(10_000.0, 0.0) };
        let mut worst_after = 0.0f64;
        let mut overshoot = 0.0f64;
        fly(Ne::new(0.0, 300.0), std::f64::consts::FRAC_PI_2, 40.0, target, 180.0, |t, p, _| {
            overshoot = overshoot.max(-p.east);
            if t > 90.0 {
                worst_after = worst_after.max(p.east.abs());
            }
        });
        assert!(worst_after < 5.0, "cross-track after 90 s: {worst_after} m");
        assert!(overshoot < 60.0, "overshoot {overshoot} m");
    }

    /// Loiters both ways, from outside (1.5 km from the centre) and from the centre:
    /// on the 400 m circle within 10 m after 150 s, turning the asked way.
    #[test]
    fn converges_onto_a_circle_both_ways() {
        for clockwise in [true, false] {
            for (start, heading) in [(Ne::new(-1500.0, 0.0), 0.5), (Ne::new(0.0, 0.0), 0.0)] {
                let target = NavTarget::Loiter { center: Ne::new(0.0, 0.0), radius_m: 400.0, clockwise };
                let (mut worst, mut last_psi, mut turned) = (0.0f64, heading, 0.0f64);
                fly(start, heading, 40.0, target, 300.0, |t, p, psi| {
                    if t > 150.0 {
                        worst = worst.max((p.north.hypot(p.east) - 400.0).abs());
                        turned += lateral::wrap_pi(psi - last_psi);
                    }
                    last_psi = psi;
                });
                assert!(worst < 10.0, "cw {clockwise} from {start:?}: radial error {worst} m");
                // 150 s at 40 m/s on a 400 m circle is 2.39 turns (15.0 rad).
                assert!((turned.abs() - 15.0).abs() < 0.3 && (turned > 0.0) == clockwise, "cw {clockwise}: turned {turned} rad");
            }
        }
    }

    #[test]
    fn bank_is_limited_and_degenerate_input_is_finite() {
        let settings = GuidanceSettings { bank_limit_rad: 0.2, ..GuidanceSettings::default() };
        let nav = NavState { position: Ne::new(0.0, 0.0), velocity: Ne::new(0.0, 40.0) };
        let out = guide(&settings, &nav, &NavTarget::Leg { from: Ne::new(0.0, 0.0), to: Ne::new(1000.0, 0.0) });
        assert!(out.lateral_acceleration < 0.0 && out.bank_command == -0.2, "{out:?}");
        let still = NavState { position: Ne::new(5.0, 5.0), velocity: Ne::new(0.0, 0.0) };
        for target in [
            NavTarget::Leg { from: Ne::new(5.0, 5.0), to: Ne::new(5.0, 5.0) },
            NavTarget::Loiter { center: Ne::new(5.0, 5.0), radius_m: 0.0, clockwise: false },
        ] {
            let out = guide(&settings, &still, &target);
            assert!(out.bank_command.is_finite() && out.bank_command.abs() <= 0.2, "{out:?}");
        }
        assert!((min_turn_radius(40.0, 30f64.to_radians()) - 282.59).abs() < 0.01);
    }
}
