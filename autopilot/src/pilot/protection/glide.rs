//! The engine-out glide planner: where a glide without thrust goes and how it
//! ends, after the forced-landing drill (choose the shape and the speed, turn to
//! a field within reach, land ahead when low).
//!
//! - **Shape**: at the failure the morph is commanded to the shape of best glide,
//!   the largest trimmed L / D over xi ([`sim::stall::best_glide_shape`]).
//! - **Wings level first**: straight ahead along the track until the airspeed is
//!   within [`ESTABLISHED_MPS`] of the glide's (a turn at the stall margin would
//!   stall); then the turns below.
//! - **Reach**: the still-air glide range over flat ground at home's elevation is
//!   (h - h_home - h_approach) L/D [`REACH_FACTOR`], with L/D that of the best
//!   shape, h_approach the forced-landing approach height below. The target is
//!   the nearer of home and the rally point RTL would fly to. In reach the
//!   aircraft turns to it and circles it; out of reach lateral navigation carries
//!   on.
//! - **Speed**: the best-glide airspeed at the measured xi; when the target is in
//!   reach also at the minimum-sink glide's L/D, the minimum-sink airspeed
//!   ([`sim::stall::min_sink_glide`]), never below [`MIN_SINK_STALL_FACTOR`] x the
//!   1 g stall speed, so the circle over the target can still bank.
//! - **Forced landing**: below h_approach = [`FORCED_APPROACH_S`] x the glide's sink
//!   rate above home's elevation the landing law ([`crate::pilot::landing::law`])
//!   takes over, on a straight path ahead along the ground track [`STEEPEN`] times
//!   steeper than the glide at the airspeed flown (so the airspeed holds rather
//!   than bleeds), with its flare and its rollout on the brakes. A touchdown the
//!   planner did not fly to (`STALL_PREVENTION` 0) goes to the rollout at once.

use super::*;

use sim::stall::{best_glide_shape, min_sink_glide, stall_speed_1g, BestGlide};

/// Share of the still-air range the planner counts on (the turn to the target, the morph under way).
pub const REACH_FACTOR: f64 = 0.85;
/// The minimum-sink airspeed is at least this times the 1 g stall speed: the circle
/// over the target banks 45 deg at the stall, and a controller's alpha overshoot
/// in the turn stays below it.
pub const MIN_SINK_STALL_FACTOR: f64 = 1.2;
/// Seconds of glide sink that the forced-landing approach is flown from, s.
pub const FORCED_APPROACH_S: f64 = 20.0;
/// The approach path's slope over the glide's at the airspeed flown.
pub const STEEPEN: f64 = 1.15;
/// The glide is established (turns allowed) within this of its airspeed, m/s.
const ESTABLISHED_MPS: f64 = 1.0;
/// Length of the straight line flown until then, m (longer than any pushover).
const STRAIGHT_M: f64 = 10_000.0;
/// Within this many loiter radii of the target it circles it.
const ARRIVAL_RADII: f64 = 2.0;

/// How fast the glide flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GlideSpeed {
    BestGlide,
    MinSink,
}

/// Where the glide goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlidePlan {
    /// Shape of best glide.
    pub xi: f64,
    pub best: BestGlide,
    /// L/D of the minimum-sink glide at the best shape.
    pub min_sink_lift_to_drag: f64,
    /// The target: home (None) or the rally point's number.
    pub rally: Option<usize>,
    pub target: Ne,
    pub distance_m: f64,
    /// Range the glide counts on, m.
    pub range_m: f64,
    pub reachable: bool,
    pub speed: GlideSpeed,
}

/// The glide's state between steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(in crate::pilot) struct GlideState {
    pub plan: Option<GlidePlan>,
    /// Where the leg to the target started (set on the turn to it).
    pub leg_from: Option<Ne>,
    /// Over the target: circling it.
    pub arrived: bool,
    /// The landing under way is the planner's forced landing.
    pub forced_landing: bool,
    /// The morph command before the failure, restored with the engine.
    pub xi_before: Option<f64>,
    /// Straight ahead from the failure (from, to) until the glide is established.
    pub ahead: Option<(Ne, Ne)>,
    /// The airspeed has come to the glide's: turns are allowed.
    pub established: bool,
}

/// The forced-landing approach height above the ground for a glide sinking at `sink_mps`, m.
pub fn approach_height_m(sink_mps: f64) -> f64 {
    FORCED_APPROACH_S * sink_mps.max(0.0)
}

/// The glide's reach from `here` at `altitude_m` over ground at `ground_m` to the
/// nearest of `targets` (rally number or None for home, position), given the best
/// shape `xi`, its glide and its minimum-sink L/D.
pub fn plan(
    xi: f64,
    best: BestGlide,
    min_sink_lift_to_drag: f64,
    altitude_m: f64,
    ground_m: f64,
    here: Ne,
    targets: &[(Option<usize>, Ne)],
) -> GlidePlan {
    let (rally, target) =
        targets.iter().copied().min_by(|a, b| a.1.distance(here).total_cmp(&b.1.distance(here))).unwrap_or((None, Ne::default()));
    let distance_m = target.distance(here);
    let height = (altitude_m - ground_m - approach_height_m(best.sink_rate_mps)).max(0.0);
    let range_m = height * best.lift_to_drag * REACH_FACTOR;
    let slow_range_m = height * min_sink_lift_to_drag * REACH_FACTOR;
    GlidePlan {
        xi,
        best,
        min_sink_lift_to_drag,
        rally,
        target,
        distance_m,
        range_m,
        reachable: distance_m <= range_m,
        speed: if distance_m <= slow_range_m { GlideSpeed::MinSink } else { GlideSpeed::BestGlide },
    }
}

/// The minimum-sink airspeed at `altitude_m` and xi, m/s (see the module docs).
pub fn min_sink_airspeed(aircraft: &Aircraft, altitude_m: f64, xi: f64) -> f64 {
    min_sink_glide(aircraft, altitude_m, xi).airspeed_mps.max(MIN_SINK_STALL_FACTOR * stall_speed_1g(aircraft, altitude_m, xi))
}

/// The glide's airspeed at `altitude_m` and shape xi, m/s: the best-glide airspeed
/// or the minimum-sink one (never faster than the best glide), both at least
/// `stall_margin` x the 1 g stall speed.
pub fn airspeed_for(aircraft: &Aircraft, altitude_m: f64, xi: f64, stall_margin: f64, speed: GlideSpeed) -> f64 {
    let best = crate::pilot::protection::energy::glide_airspeed(aircraft, altitude_m, xi, stall_margin);
    match speed {
        GlideSpeed::BestGlide => best,
        GlideSpeed::MinSink => {
            min_sink_airspeed(aircraft, altitude_m, xi).min(best).max(stall_margin * stall_speed_1g(aircraft, altitude_m, xi))
        }
    }
}

/// Unit vector (north, east) of the ground track, or of the heading when hardly moving.
fn track_direction(obs: &Observation) -> (f64, f64) {
    let (vn, ve) = obs.ground_velocity_ne_mps;
    let track = vn.hypot(ve);
    if track > 1.0 {
        (vn / track, ve / track)
    } else {
        (obs.state.heading.cos(), obs.state.heading.sin())
    }
}

/// "long wing" or "short wing": the nearer end of the morph.
fn wing_name(xi: f64) -> &'static str {
    if xi >= 0.5 {
        "long wing"
    } else {
        "short wing"
    }
}

impl GlidePlan {
    /// The target's name: "home" or "rally 2".
    fn target_name(&self) -> String {
        self.rally.map_or_else(|| "home".to_owned(), |i| format!("rally {i}"))
    }

    /// The target's name and distance, e.g. "home 4.1 km" (fits a STATUSTEXT with the rest).
    fn target_text(&self) -> String {
        format!("{} {:.1} km", self.target_name(), self.distance_m / 1000.0)
    }
}

impl Autopilot {
    /// At an engine failure: the morph to the best-glide shape, the first plan and its notices.
    pub(in crate::pilot) fn begin_glide(&mut self, obs: &Observation) {
        let h = obs.state.altitude;
        let (xi, best) = best_glide_shape(&self.aircraft, h);
        let xi = if self.lpv.covers(xi) { xi } else { obs.xi };
        let v_slow = min_sink_airspeed(&self.aircraft, h, xi);
        let min_sink_ld = sim::glide::glide(&self.aircraft, v_slow, h, xi).map_or(best.lift_to_drag, |g| g.lift_to_drag);
        let here = Ne::new(obs.state.north, obs.state.east);
        let (dn, de) = track_direction(obs);
        let ahead = Some((here, Ne::new(here.north + STRAIGHT_M * dn, here.east + STRAIGHT_M * de)));
        self.protection.glide = GlideState { xi_before: Some(self.xi_command), ahead, ..GlideState::default() };
        let plan = self.replan_glide(obs, xi, best, min_sink_ld);
        if (self.xi_command - xi).abs() > MORPH_TOLERANCE {
            self.xi_command = xi;
            self.sync_xi_param();
        }
        // The speed of the shape it morphs to (the speed flown follows the measured xi).
        let v = self.glide_airspeed_at(obs.state.altitude, xi, plan.speed);
        let speed = if plan.speed == GlideSpeed::MinSink { "min sink" } else { "glide" };
        self.notify(Severity::Warning, format!("Altitude not held: {speed} {v:.0} m/s, {}", wing_name(xi)));
        self.announce_reach(&plan);
    }

    /// The engine back in the air: the morph command it had, the plan dropped
    /// (a forced landing under way goes on: it is committed).
    pub(in crate::pilot) fn end_glide(&mut self) {
        if self.landing.is_some() {
            return;
        }
        if let Some(xi) = self.protection.glide.xi_before {
            if (self.xi_command - xi).abs() > MORPH_TOLERANCE {
                self.xi_command = xi;
                self.sync_xi_param();
                self.notify(Severity::Notice, format!("Morphing back to xi {xi:.2}"));
            }
        }
        self.protection.glide = GlideState::default();
    }

    fn announce_reach(&mut self, plan: &GlidePlan) {
        let reach = if plan.reachable { "reachable".to_owned() } else { format!("reach {:.1} km", plan.range_m / 1000.0) };
        self.notify(Severity::Warning, format!("Glide L/D {:.1}: {} {reach}", plan.best.lift_to_drag, plan.target_text()));
    }

    /// The plan from where the aircraft is now (kept in the protection room).
    fn replan_glide(&mut self, obs: &Observation, xi: f64, best: BestGlide, min_sink_ld: f64) -> GlidePlan {
        let here = Ne::new(obs.state.north, obs.state.east);
        let rtl = self.rtl_target(here);
        let targets = [(None, Ne::default()), (rtl.rally, rtl.point)];
        let mut p = plan(xi, best, min_sink_ld, obs.state.altitude, self.home.altitude_amsl_m, here, &targets);
        let was = self.protection.glide.plan;
        if self.protection.glide.arrived {
            // Over the target it circles down to the forced landing's height.
            if let Some(w) = was {
                p = GlidePlan { distance_m: p.distance_m, ..w };
            }
        }
        self.protection.glide.plan = Some(p);
        if p.reachable && self.protection.glide.leg_from.is_none() {
            self.protection.glide.leg_from = Some(here);
            if was.is_some() {
                self.notify(Severity::Warning, format!("Glide: turning to {}", p.target_text()));
            }
        }
        if let Some(w) = was {
            if w.reachable && !p.reachable {
                self.protection.glide.leg_from = None;
                self.protection.glide.arrived = false;
                self.announce_reach(&p);
            }
        }
        p
    }

    /// The glide's airspeed at the measured xi and altitude, m/s.
    fn glide_airspeed_now(&self, obs: &Observation, speed: GlideSpeed) -> f64 {
        self.glide_airspeed_at(obs.state.altitude, obs.xi, speed)
    }

    /// The glide's airspeed at `h` m and shape xi, m/s.
    fn glide_airspeed_at(&self, h: f64, xi: f64, speed: GlideSpeed) -> f64 {
        airspeed_for(&self.aircraft, h, xi, self.setpoints.settings().stall_margin, speed)
    }

    /// One controller sample's glide airspeed: re-plans the reach, and below the
    /// approach height starts the forced landing (then None: the landing law flies).
    pub(in crate::pilot) fn glide_sample(&mut self, obs: &Observation) -> Option<f64> {
        let Some(p) = self.protection.glide.plan else {
            return Some(self.glide_airspeed_now(obs, GlideSpeed::BestGlide));
        };
        let p = self.replan_glide(obs, p.xi, p.best, p.min_sink_lift_to_drag);
        let v = self.glide_airspeed_now(obs, p.speed);
        if obs.state.airspeed >= v - ESTABLISHED_MPS {
            self.protection.glide.established = true;
        }
        let sink = sim::glide::glide(&self.aircraft, v, obs.state.altitude, obs.xi).map(|g| g.sink_rate_mps);
        let sink = sink.unwrap_or(p.best.sink_rate_mps);
        let height = obs.state.altitude - self.home.altitude_amsl_m;
        if self.landing.is_none() && height <= approach_height_m(sink) {
            self.start_forced_landing(obs, v, sink);
            return None;
        }
        Some(v)
    }

    /// The forced landing ahead along the ground track (see the module docs).
    fn start_forced_landing(&mut self, obs: &Observation, airspeed: f64, sink_mps: f64) {
        let here = Ne::new(obs.state.north, obs.state.east);
        let (dn, de) = track_direction(obs);
        let height = (obs.state.altitude - self.home.altitude_amsl_m).max(0.0);
        let tan_glide = sink_mps / (airspeed * airspeed - sink_mps * sink_mps).max(1.0).sqrt();
        let ahead_m = height / (STEEPEN * tan_glide).max(1e-3);
        let aim = Ne::new(here.north + ahead_m * dn, here.east + ahead_m * de);
        let ground = self.home.altitude_amsl_m;
        if let Some(why) = self.start_landing(here, aim, ground, obs).reason() {
            self.notify(Severity::Critical, why.to_owned());
            return;
        }
        self.protection.glide.forced_landing = true;
        self.notify(Severity::Critical, format!("Forced landing {ahead_m:.0} m ahead from {height:.0} m"));
    }

    /// Where the glide flies (None: the mode's own navigation): the forced landing's
    /// line, or, in reach, the leg to the target and then a circle over it.
    pub(in crate::pilot) fn glide_nav_target(&mut self, obs: &Observation) -> Option<NavTarget> {
        if !self.protection.engine.failed() || !self.stall_prevention() {
            return None;
        }
        if let (Some(l), true) = (self.landing, self.protection.glide.forced_landing) {
            return Some(NavTarget::Leg { from: l.from, to: l.aim });
        }
        if !self.protection.glide.established {
            // Wings level until the airspeed is the glide's: a turn at the stall margin would stall.
            return self.protection.glide.ahead.map(|(from, to)| NavTarget::Leg { from, to });
        }
        let p = self.protection.glide.plan.filter(|p| p.reachable)?;
        let from = self.protection.glide.leg_from?;
        let radius = self.params.read(names::WP_LOITER_RAD);
        let here = Ne::new(obs.state.north, obs.state.east);
        if !self.protection.glide.arrived && here.distance(p.target) <= ARRIVAL_RADII * radius.abs() {
            self.protection.glide.arrived = true;
            self.notify(Severity::Info, format!("Glide: over {}, circling down", p.target_name()));
        }
        if self.protection.glide.arrived {
            let (_, min_radius) = self.loiter_plan(obs);
            Some(NavTarget::circle(p.target, radius, min_radius))
        } else {
            Some(NavTarget::Leg { from, to: p.target })
        }
    }

    /// On the ground after a forced landing: the elevator neutral (the brakes are the rollout's).
    pub(in crate::pilot) fn forced_rollout(&mut self, obs: &Observation, mut out: PilotOutput) -> PilotOutput {
        if obs.on_ground && self.protection.glide.forced_landing {
            out.command.elevator = 0.0;
            self.held.elevator = 0.0;
        }
        out
    }

    /// A touchdown with the engine failed and no landing flown to it: the rollout, brakes on.
    pub(in crate::pilot) fn unplanned_touchdown(&mut self, obs: &Observation) {
        if obs.on_ground && self.protection.engine.failed() && self.landing.is_none() && self.takeoff.is_none() {
            self.begin_rollout(Ne::new(obs.state.north, obs.state.east), obs.state.altitude);
            self.protection.glide.forced_landing = true;
            self.notify(Severity::Critical, "Touchdown off the field: brakes on".into());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default aircraft's best glide is the long wing, about twice the short
    /// wing's L/D; the planner reaches a target inside its range and not one beyond.
    #[test]
    fn best_shape_and_reach() {
        let a = Aircraft::default_aircraft();
        let (xi, best) = best_glide_shape(&a, 1500.0);
        let short = sim::stall::best_glide(&a, 1500.0, 0.0);
        eprintln!("best xi {xi} {best:?}\nshort {short:?}\nmin sink {:?}", min_sink_glide(&a, 1500.0, xi));
        assert!(xi > 0.9 && best.lift_to_drag > 1.7 * short.lift_to_drag, "{xi} {best:?} {short:?}");
        let targets = [(None, Ne::default()), (Some(0), Ne::new(-10_000.0, 0.0))];
        let near = plan(xi, best, 0.6 * best.lift_to_drag, 1500.0, 488.0, Ne::new(10_000.0, 0.0), &targets);
        assert!(near.reachable && near.rally.is_none() && near.speed == GlideSpeed::BestGlide, "{near:?}");
        let far = plan(xi, best, 0.6 * best.lift_to_drag, 1500.0, 488.0, Ne::new(20_000.0, 0.0), &targets);
        assert!(!far.reachable && far.range_m < 20_000.0, "{far:?}");
        let close = plan(xi, best, 0.6 * best.lift_to_drag, 1500.0, 488.0, Ne::new(-7_000.0, 0.0), &targets);
        assert!(close.reachable && close.rally == Some(0) && close.speed == GlideSpeed::MinSink, "{close:?}");
    }
}
