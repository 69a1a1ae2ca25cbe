//! The mission executor: walks a validated [`Mission`] in AUTO and says, each
//! step, where to fly ([`NavTarget`] for [`crate::pilot::navigation::l1`]), which altitude a
//! navigation item asks for, and which one-shot action (speed, altitude, morph)
//! to apply now. It owns no setpoints: the pilot applies actions through the
//! same envelope checks as commands from the link.
//!
//! Item semantics (ArduPlane's, where it has one):
//! - NAV_WAYPOINT: fly the leg from the previous waypoint (or from where the leg
//!   began) to the point; reached within the acceptance radius (0: the default
//!   `WP_RADIUS`) or on passing the line through the point perpendicular to the
//!   leg, so a waypoint missed by a wide turn does not send the aircraft back.
//!   Its altitude becomes the altitude target when the item starts.
//! - NAV_LOITER_UNLIM / _TIME / _TURNS: circle the point (radius sign: positive
//!   clockwise, negative counter-clockwise; 0: `WP_LOITER_RAD` and its sign; never tighter
//!   than the tightest turn the bank limit allows). Time and turns count from
//!   the moment the aircraft is on the circle (within [`ExecSettings::capture_margin_m`]).
//! - NAV_RETURN_TO_LAUNCH: fly to home, then loiter there; this ends the mission.
//! - DO_CHANGE_SPEED, DO_CHANGE_ALTITUDE, DO_SET_ACTUATOR / DO_SET_SERVO (morph):
//!   one action per step, done at once; the aircraft keeps its course meanwhile.
//! - CONDITION_DELAY: hold the next item back for the delay, keeping the course
//!   (the last leg, extended past its waypoint, or the loiter being flown).
//! - NAV_LAND: the pilot lands on the glide path from where the item starts (the
//!   previous waypoint, as ArduPlane) to the item's point ([`DoAction::Land`]); the
//!   leg is kept through the rollout and the item never completes, as in ArduPlane.
//! - DO_LAND_START: a marker of the landing sequence
//!   ([`MissionExecutor::landing_sequence`]); flown, it completes at once.
//! - DO_JUMP: go to the target item, `repeat` times in all; then carry on. The
//!   counts restart when the mission is loaded or restarted.
//! - End of the mission: loiter at the position where it ended (`WP_LOITER_RAD`,
//!   clockwise), at the altitude target then in force. AUTO entered again
//!   restarts the mission from item 0.
//!
//! Every item that completes is reported once (MISSION_ITEM_REACHED), a jump
//! taken is not (its item completes when its count is spent). Each item started
//! (a jump aside, as ArduPilot's) and each waypoint reached is news for the
//! operator's texts ([`ExecNews`]).

use std::collections::VecDeque;

use missions::{Mission, MissionCommand};
use sim::lateral::{self, LocalTangentPlane};

use crate::pilot::navigation::l1::{NavState, NavTarget, Ne};
use crate::pilot::navigation::loiter::{signed_loiter_radius, LoiterScaling};

/// Defaults for items that leave a value to the vehicle. Units in the names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecSettings {
    /// Acceptance radius of waypoints that give 0, m (ArduPlane WP_RADIUS).
    pub acceptance_radius_m: f64,
    /// Loiter radius of loiters that give 0, and of the end-of-mission loiter, m (WP_LOITER_RAD).
    pub loiter_radius_m: f64,
    /// Tightest radius the aircraft can fly now, m (from the bank limit).
    pub min_radius_m: f64,
    /// How the items' loiter radii widen at altitude ([`crate::pilot::navigation::loiter`]);
    /// the `loiter_radius_m` above is already widened.
    pub loiter: LoiterScaling,
    /// A loiter counts time and turns once the aircraft is this close to its circle, m.
    pub capture_margin_m: f64,
}

/// A loiter counts time and turns once the aircraft is this close to its circle, m.
pub const LOITER_CAPTURE_MARGIN_M: f64 = 30.0;

impl Default for ExecSettings {
    /// The parameters' defaults (WP_RADIUS, WP_LOITER_RAD), no radius limit.
    fn default() -> Self {
        use interface::{names, ParamTable};
        Self {
            acceptance_radius_m: ParamTable::default_of(names::WP_RADIUS),
            loiter_radius_m: ParamTable::default_of(names::WP_LOITER_RAD),
            min_radius_m: 0.0,
            capture_margin_m: LOITER_CAPTURE_MARGIN_M,
            loiter: LoiterScaling::default(),
        }
    }
}

/// A one-shot action of a DO item, in domain units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DoAction {
    /// New airspeed target, m/s.
    ChangeSpeed { airspeed_mps: f64 },
    /// New altitude target, m AMSL.
    ChangeAltitude { altitude_m: f64 },
    /// New morphing-ratio command.
    SetMorph { xi: f64 },
    /// Take off (or, in the air, climb) to `altitude_m` AMSL at `pitch_deg` (0: the
    /// default); the item completes when the pilot calls [`MissionExecutor::takeoff_complete`].
    Takeoff { pitch_deg: f64, altitude_m: f64 },
    /// Land on the glide path from `from` to the touchdown point `to`, whose
    /// elevation is `altitude_m` AMSL; the item never completes.
    Land { from: Ne, to: Ne, altitude_m: f64 },
    /// A payload item (camera, gimbal, ROI) reached and skipped: MAV_CMD number.
    SkipPayload { command: u16 },
}

/// What the executor asks for this step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExecStep {
    pub target: NavTarget,
    /// Altitude target, m AMSL: set on the step a navigation item starts.
    pub altitude_m: Option<f64>,
    pub action: Option<DoAction>,
}

/// Progress for the operator's texts (ArduPlane's "Mission: N WP" and "Reached
/// waypoint #N dist Nm"); `seq` is the mission's own index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExecNews {
    /// Item `seq` started; `name` is ArduPilot's name of its command.
    Started { seq: u16, name: &'static str },
    /// Waypoint `seq` reached `distance_m` from its point.
    WaypointReached { seq: u16, distance_m: f64 },
}

/// ArduPilot's name of an item's command (`AP_Mission::Mission_Command::type`); None
/// for a jump, which ArduPilot takes without starting it.
fn ardupilot_name(cmd: &MissionCommand) -> Option<&'static str> {
    Some(match cmd {
        MissionCommand::Waypoint { .. } => "WP",
        MissionCommand::LoiterUnlimited { .. } => "LoitUnlim",
        MissionCommand::LoiterTime { .. } => "LoitTime",
        MissionCommand::LoiterTurns { .. } => "LoitTurns",
        MissionCommand::ReturnToLaunch => "RTL",
        MissionCommand::Takeoff { .. } => "Takeoff",
        MissionCommand::Land { .. } => "Land",
        MissionCommand::LandStart => "LandStart",
        MissionCommand::ChangeSpeed { .. } => "ChangeSpeed",
        MissionCommand::ChangeAltitude { .. } => "ChangeAlt",
        MissionCommand::SetMorph { .. } => "SetServo",
        MissionCommand::Delay { .. } => "CondDelay",
        MissionCommand::Payload { command, .. } => missions::item::payload_name(*command).unwrap_or("Payload"),
        MissionCommand::Jump { .. } => return None,
    })
}

/// Most items handled in one step (a jump loop without navigation items is
/// walked a few items per step instead of hanging the loop).
const ITEMS_PER_STEP: usize = 8;
/// Bound of the reached-events queue (older events are dropped if nobody polls).
const REACHED_QUEUE: usize = 64;

/// Progress through the current item.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ItemState {
    started_s: f64,
    /// Loiters: when the circle was captured.
    on_circle_s: Option<f64>,
    /// Loiters: heading turned since capture, rad (in the loiter's direction).
    turned_rad: f64,
    last_heading: f64,
}

#[derive(Clone, Debug)]
pub struct MissionExecutor {
    mission: Mission,
    ltp: LocalTangentPlane,
    current: usize,
    item: Option<ItemState>,
    /// Start of the leg to the current waypoint.
    leg_from: Ne,
    /// The course kept while DO and CONDITION items run.
    hold: NavTarget,
    jumps_done: Vec<u16>,
    complete: bool,
    reached: VecDeque<u16>,
    news: VecDeque<ExecNews>,
    /// The item whose start was told (not told again when it restarts its step).
    announced: Option<usize>,
    last_position: Ne,
    /// A NAV_LAND or DO_LAND_START has started and no NAV_TAKEOFF since
    /// (ArduPilot's `AP_Mission` in_landing_sequence flag).
    in_landing_sequence: bool,
}

impl MissionExecutor {
    /// An executor with an empty mission, positions relative to `home`.
    pub fn new(home: LocalTangentPlane) -> Self {
        Self {
            mission: Mission::default(),
            ltp: home,
            current: 0,
            item: None,
            leg_from: Ne::default(),
            hold: NavTarget::Loiter { center: Ne::default(), radius_m: 0.0, clockwise: true },
            jumps_done: Vec::new(),
            complete: false,
            reached: VecDeque::with_capacity(REACHED_QUEUE),
            news: VecDeque::with_capacity(REACHED_QUEUE),
            announced: None,
            last_position: Ne::default(),
            in_landing_sequence: false,
        }
    }

    /// Replaces the mission (already validated) and rewinds to item 0.
    pub fn set_mission(&mut self, mission: Mission) {
        self.jumps_done = vec![0; mission.items.len()];
        self.mission = mission;
        self.current = 0;
        self.item = None;
        self.complete = false;
        self.reached.clear();
        self.news.clear();
        self.announced = None;
    }

    /// Moves the home the mission's positions are relative to.
    pub fn set_home(&mut self, home: LocalTangentPlane) {
        self.ltp = home;
    }

    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Index of the current item (the last one once the mission is complete).
    pub fn current_item(&self) -> u16 {
        self.current.min(self.mission.items.len().saturating_sub(1)) as u16
    }

    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// Makes `seq` the current item; false (and nothing changed) if there is no such item.
    pub fn set_current_item(&mut self, seq: u16) -> bool {
        if usize::from(seq) >= self.mission.items.len() {
            return false;
        }
        self.current = usize::from(seq);
        self.item = None;
        self.complete = false;
        self.announced = None;
        self.leg_from = self.last_position;
        true
    }

    /// Starts (or resumes) flying from `nav`: a finished mission restarts at item 0
    /// with fresh jump counts; an unfinished one resumes its current item with a new
    /// leg from here. Until an item gives a course, the current one is kept.
    pub fn start(&mut self, nav: &NavState) {
        if self.complete {
            self.current = 0;
            self.complete = false;
            self.jumps_done.iter_mut().for_each(|n| *n = 0);
            self.in_landing_sequence = false;
        }
        self.item = None;
        self.announced = None;
        self.leg_from = nav.position;
        self.last_position = nav.position;
        self.hold = straight_on(nav);
    }

    /// Takes the oldest news of the mission's progress.
    pub fn poll_news(&mut self) -> Option<ExecNews> {
        self.news.pop_front()
    }

    fn tell(&mut self, news: ExecNews) {
        if self.news.len() >= REACHED_QUEUE {
            self.news.pop_front();
        }
        self.news.push_back(news);
    }

    /// Takes the oldest "item reached" event.
    pub fn poll_reached(&mut self) -> Option<u16> {
        self.reached.pop_front()
    }

    fn emit_reached(&mut self, seq: usize) {
        if self.reached.len() >= REACHED_QUEUE {
            self.reached.pop_front();
        }
        self.reached.push_back(seq as u16);
    }

    fn local(&self, lat_deg: f64, lon_deg: f64) -> Ne {
        let (n, e) = self.ltp.to_local(lat_deg, lon_deg);
        Ne::new(n, e)
    }

    /// The takeoff the current NAV_TAKEOFF asked for is done: on to the next item.
    pub fn takeoff_complete(&mut self, nav: &NavState) {
        if matches!(self.mission.items.get(self.current), Some(MissionCommand::Takeoff { .. })) {
            self.leg_from = nav.position;
            self.advance();
        }
    }

    /// Arming would go on landing (ArduPlane's "In landing sequence" check): the
    /// mission is in its landing sequence and the next navigation item from the
    /// current one is not a NAV_TAKEOFF (DO and CONDITION items passed over, jumps
    /// followed, at most 16 items looked at as `AP_Mission::is_takeoff_next` does).
    pub fn in_landing_sequence_without_takeoff(&self) -> bool {
        if !self.in_landing_sequence {
            return false;
        }
        let mut at = self.current;
        for _ in 0..16 {
            match self.mission.items.get(at) {
                Some(MissionCommand::Takeoff { .. }) => return false,
                Some(MissionCommand::Jump { target, .. }) => at = usize::from(*target),
                Some(
                    MissionCommand::LandStart
                    | MissionCommand::ChangeSpeed { .. }
                    | MissionCommand::ChangeAltitude { .. }
                    | MissionCommand::SetMorph { .. }
                    | MissionCommand::Delay { .. }
                    | MissionCommand::Payload { .. },
                ) => at += 1,
                _ => return true,
            }
        }
        true
    }

    /// The first DO_LAND_START item, where the landing sequence begins.
    pub fn landing_sequence(&self) -> Option<u16> {
        self.mission.items.iter().position(|c| matches!(c, MissionCommand::LandStart)).map(|i| i as u16)
    }

    /// Completes the current item and moves to the next.
    fn advance(&mut self) {
        self.emit_reached(self.current);
        self.current += 1;
        self.item = None;
    }

    fn finish(&mut self, nav: &NavState, settings: &ExecSettings) {
        self.complete = true;
        self.current = self.mission.items.len().saturating_sub(1);
        self.hold = NavTarget::circle(nav.position, settings.loiter_radius_m, settings.min_radius_m);
    }

    fn loiter_target(&self, lat: f64, lon: f64, radius_m: f64, settings: &ExecSettings) -> NavTarget {
        let r = if radius_m == 0.0 { settings.loiter_radius_m } else { signed_loiter_radius(radius_m, &settings.loiter) };
        NavTarget::circle(self.local(lat, lon), r, settings.min_radius_m)
    }

    /// One step at simulation time `time_s` (s).
    pub fn step(&mut self, nav: &NavState, time_s: f64, settings: &ExecSettings) -> ExecStep {
        self.last_position = nav.position;
        let mut out = ExecStep { target: self.hold, altitude_m: None, action: None };
        for _ in 0..ITEMS_PER_STEP {
            if self.complete {
                out.target = self.hold;
                return out;
            }
            let Some(&cmd) = self.mission.items.get(self.current) else {
                self.finish(nav, settings);
                continue;
            };
            let heading = nav.velocity.east.atan2(nav.velocity.north);
            let starting = self.item.is_none();
            if starting {
                match cmd {
                    MissionCommand::Land { .. } | MissionCommand::LandStart => self.in_landing_sequence = true,
                    MissionCommand::Takeoff { .. } => self.in_landing_sequence = false,
                    _ => {}
                }
            }
            if starting && self.announced != Some(self.current) {
                self.announced = Some(self.current);
                if let Some(name) = ardupilot_name(&cmd) {
                    self.tell(ExecNews::Started { seq: self.current as u16, name });
                }
            }
            let item = *self.item.get_or_insert(ItemState {
                started_s: time_s,
                on_circle_s: None,
                turned_rad: 0.0,
                last_heading: heading,
            });
            match cmd {
                MissionCommand::Waypoint { lat_deg, lon_deg, altitude_m, acceptance_radius_m } => {
                    let to = self.local(lat_deg, lon_deg);
                    if starting {
                        out.altitude_m = Some(altitude_m);
                    }
                    let leg = NavTarget::Leg { from: self.leg_from, to };
                    self.hold = leg;
                    out.target = leg;
                    let radius = if acceptance_radius_m > 0.0 { acceptance_radius_m } else { settings.acceptance_radius_m };
                    if passed(self.leg_from, to, nav.position, radius) {
                        let distance_m = nav.position.distance(to);
                        self.tell(ExecNews::WaypointReached { seq: self.current as u16, distance_m });
                        self.leg_from = to;
                        self.advance();
                        continue;
                    }
                    return out;
                }
                MissionCommand::LoiterUnlimited { lat_deg, lon_deg, altitude_m, radius_m }
                | MissionCommand::LoiterTime { lat_deg, lon_deg, altitude_m, radius_m, .. }
                | MissionCommand::LoiterTurns { lat_deg, lon_deg, altitude_m, radius_m, .. } => {
                    if starting {
                        out.altitude_m = Some(altitude_m);
                    }
                    let target = self.loiter_target(lat_deg, lon_deg, radius_m, settings);
                    self.hold = target;
                    out.target = target;
                    let NavTarget::Loiter { center, radius_m: r, clockwise } = target else { return out };
                    let mut state = item;
                    if state.on_circle_s.is_none() && (nav.position.distance(center) - r).abs() <= settings.capture_margin_m {
                        state.on_circle_s = Some(time_s);
                        state.last_heading = heading;
                    }
                    if state.on_circle_s.is_some() {
                        let dir = if clockwise { 1.0 } else { -1.0 };
                        state.turned_rad += dir * lateral::wrap_pi(heading - state.last_heading);
                        state.last_heading = heading;
                    }
                    self.item = Some(state);
                    let done = match (cmd, state.on_circle_s) {
                        (MissionCommand::LoiterTime { time_s: hold_s, .. }, Some(t0)) => time_s - t0 >= hold_s,
                        (MissionCommand::LoiterTurns { turns, .. }, Some(_)) => state.turned_rad >= turns * std::f64::consts::TAU,
                        _ => false,
                    };
                    if done {
                        // The next leg starts where the loiter is left.
                        self.leg_from = nav.position;
                        self.advance();
                        continue;
                    }
                    return out;
                }
                MissionCommand::ReturnToLaunch => {
                    let home = Ne::default();
                    let leg = NavTarget::Leg { from: self.leg_from, to: home };
                    self.hold = leg;
                    out.target = leg;
                    if passed(self.leg_from, home, nav.position, settings.acceptance_radius_m) {
                        self.emit_reached(self.current);
                        self.complete = true;
                        let radius = settings.loiter_radius_m.max(settings.min_radius_m);
                        self.hold = NavTarget::Loiter { center: home, radius_m: radius, clockwise: true };
                        out.target = self.hold;
                    }
                    return out;
                }
                MissionCommand::Takeoff { pitch_deg, altitude_m } => {
                    // Straight on while the pilot flies the takeoff; it says when done.
                    if starting {
                        if out.action.is_some() {
                            self.item = None;
                            return out;
                        }
                        out.action = Some(DoAction::Takeoff { pitch_deg, altitude_m });
                        self.hold = straight_on(nav);
                    }
                    out.target = self.hold;
                    return out;
                }
                MissionCommand::Land { lat_deg, lon_deg, altitude_m } => {
                    let to = self.local(lat_deg, lon_deg);
                    if starting {
                        if out.action.is_some() {
                            self.item = None;
                            return out;
                        }
                        out.action = Some(DoAction::Land { from: self.leg_from, to, altitude_m });
                    }
                    // The whole line through the touchdown point: kept past it in the rollout.
                    let leg = NavTarget::Leg { from: self.leg_from, to };
                    self.hold = leg;
                    out.target = leg;
                    return out;
                }
                MissionCommand::LandStart => self.advance(),
                MissionCommand::ChangeSpeed { airspeed_mps } => {
                    if out.action.is_some() {
                        return out;
                    }
                    out.action = Some(DoAction::ChangeSpeed { airspeed_mps });
                    self.advance();
                }
                MissionCommand::ChangeAltitude { altitude_m } => {
                    if out.action.is_some() {
                        return out;
                    }
                    out.action = Some(DoAction::ChangeAltitude { altitude_m });
                    self.advance();
                }
                MissionCommand::SetMorph { xi } => {
                    if out.action.is_some() {
                        return out;
                    }
                    out.action = Some(DoAction::SetMorph { xi });
                    self.advance();
                }
                MissionCommand::Payload { command, .. } => {
                    if out.action.is_some() {
                        return out;
                    }
                    out.action = Some(DoAction::SkipPayload { command });
                    self.advance();
                }
                MissionCommand::Delay { delay_s } => {
                    if time_s - item.started_s >= delay_s {
                        self.advance();
                        continue;
                    }
                    return out;
                }
                MissionCommand::Jump { target, repeat } => {
                    let done = self.jumps_done.get(self.current).copied().unwrap_or(u16::MAX);
                    if done < repeat && usize::from(target) < self.mission.items.len() {
                        if let Some(n) = self.jumps_done.get_mut(self.current) {
                            *n += 1;
                        }
                        self.current = usize::from(target);
                        self.item = None;
                    } else {
                        self.advance();
                    }
                }
            }
        }
        out
    }
}

/// Keep flying the current course: a line ahead along the velocity.
fn straight_on(nav: &NavState) -> NavTarget {
    let speed = nav.velocity.north.hypot(nav.velocity.east);
    let dir = if speed > 0.1 { (nav.velocity.north / speed, nav.velocity.east / speed) } else { (1.0, 0.0) };
    let to = Ne::new(nav.position.north + 10_000.0 * dir.0, nav.position.east + 10_000.0 * dir.1);
    NavTarget::Leg { from: nav.position, to }
}

/// Whether the waypoint `to` of the leg from `from` is reached at `p`: within
/// `radius`, or past the line through `to` perpendicular to the leg.
pub(crate) fn passed(from: Ne, to: Ne, p: Ne, radius: f64) -> bool {
    if p.distance(to) <= radius {
        return true;
    }
    let (ab_n, ab_e) = (to.north - from.north, to.east - from.east);
    ab_n.hypot(ab_e) > 1.0 && ab_n * (p.north - to.north) + ab_e * (p.east - to.east) >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ltp() -> LocalTangentPlane {
        LocalTangentPlane::new(47.0, 8.0)
    }

    fn wp(north: f64, east: f64) -> MissionCommand {
        let (lat_deg, lon_deg) = ltp().to_geodetic(north, east);
        MissionCommand::Waypoint { lat_deg, lon_deg, altitude_m: 5000.0, acceptance_radius_m: 50.0 }
    }

    fn at(north: f64, east: f64, vn: f64, ve: f64) -> NavState {
        NavState { position: Ne::new(north, east), velocity: Ne::new(vn, ve) }
    }

    fn drain(x: &mut MissionExecutor) -> Vec<u16> {
        std::iter::from_fn(|| x.poll_reached()).collect()
    }

    /// ArduPilot's in_landing_sequence: set when DO_LAND_START (or NAV_LAND) starts,
    /// kept when another mission is uploaded; what blocks arming is that flag with
    /// no NAV_TAKEOFF next from the current item (DO items and jumps passed over).
    #[test]
    fn the_landing_sequence_blocks_arming_until_a_takeoff_is_next() {
        let mut x = MissionExecutor::new(ltp());
        x.set_mission(Mission { items: vec![MissionCommand::LandStart, wp(1000.0, 0.0)] });
        let s = ExecSettings::default();
        assert!(!x.in_landing_sequence_without_takeoff(), "nothing flown yet");
        x.start(&at(0.0, 0.0, 40.0, 0.0));
        x.step(&at(0.0, 0.0, 40.0, 0.0), 0.0, &s);
        assert!(x.in_landing_sequence_without_takeoff());
        let takeoff = MissionCommand::Takeoff { pitch_deg: 0.0, altitude_m: 100.0 };
        x.set_mission(Mission { items: vec![MissionCommand::ChangeSpeed { airspeed_mps: 30.0 }, takeoff, wp(0.0, 1000.0)] });
        assert!(!x.in_landing_sequence_without_takeoff(), "a takeoff after a DO item is next");
        assert!(x.set_current_item(2));
        assert!(x.in_landing_sequence_without_takeoff(), "the flag outlives the upload");
        x.set_mission(Mission { items: vec![wp(0.0, 1000.0), MissionCommand::Jump { target: 0, repeat: 1 }] });
        assert!(x.in_landing_sequence_without_takeoff());
    }

    #[test]
    fn waypoints_actions_jump_and_end_loiter() {
        let mut x = MissionExecutor::new(ltp());
        x.set_mission(Mission {
            items: vec![
                wp(1000.0, 0.0),
                MissionCommand::ChangeSpeed { airspeed_mps: 45.0 },
                MissionCommand::SetMorph { xi: 1.0 },
                wp(1000.0, 1000.0),
                MissionCommand::Jump { target: 0, repeat: 1 },
            ],
        });
        let s = ExecSettings::default();
        x.start(&at(0.0, 0.0, 40.0, 0.0));
        let first = x.step(&at(0.0, 0.0, 40.0, 0.0), 0.0, &s);
        assert_eq!(first.altitude_m, Some(5000.0));
        let NavTarget::Leg { to, .. } = first.target else { panic!("{first:?}") };
        assert!((to.north - 1000.0).abs() < 1e-6 && to.east.abs() < 1e-6);
        // Passing abeam the waypoint 200 m off (outside the acceptance radius) reaches it.
        let next = x.step(&at(1001.0, 200.0, 40.0, 0.0), 1.0, &s);
        assert_eq!(next.action, Some(DoAction::ChangeSpeed { airspeed_mps: 45.0 }), "one action per step");
        assert_eq!(x.step(&at(1002.0, 200.0, 40.0, 0.0), 1.01, &s).action, Some(DoAction::SetMorph { xi: 1.0 }));
        assert_eq!(x.current_item(), 3);
        assert_eq!(drain(&mut x), vec![0, 1, 2]);
        let news: Vec<ExecNews> = std::iter::from_fn(|| x.poll_news()).collect();
        assert_eq!(news[0], ExecNews::Started { seq: 0, name: "WP" });
        assert!(matches!(news[1], ExecNews::WaypointReached { seq: 0, distance_m } if (distance_m - 200.0).abs() < 1.0));
        assert_eq!(
            news[2..],
            [
                ExecNews::Started { seq: 1, name: "ChangeSpeed" },
                ExecNews::Started { seq: 2, name: "SetServo" },
                ExecNews::Started { seq: 3, name: "WP" }
            ]
        );
        // The second waypoint, then the jump back to 0 (once), then the circuit again.
        x.step(&at(1000.0, 990.0, 0.0, 40.0), 2.0, &s);
        assert_eq!(x.current_item(), 0, "jumped");
        assert_eq!(drain(&mut x), vec![3]);
        x.step(&at(1000.0, 0.0, 40.0, 0.0), 3.0, &s);
        x.step(&at(1000.0, 0.0, 40.0, 0.0), 3.01, &s);
        x.step(&at(1000.0, 0.0, 40.0, 0.0), 3.02, &s);
        let end = x.step(&at(1000.0, 1000.0, 0.0, 40.0), 4.0, &s);
        assert_eq!(drain(&mut x), vec![0, 1, 2, 3, 4], "the jump completes when its count is spent");
        assert!(x.is_complete());
        assert_eq!(x.current_item(), 4);
        assert!(matches!(end.target, NavTarget::Loiter { radius_m, clockwise: true, .. } if radius_m == 400.0), "{end:?}");
        // AUTO again restarts from item 0.
        x.start(&at(1000.0, 1000.0, 0.0, 40.0));
        assert!(!x.is_complete() && x.current_item() == 0);
    }

    #[test]
    fn loiter_turns_count_from_capture_and_delay_holds_the_course() {
        let mut x = MissionExecutor::new(ltp());
        let (lat_deg, lon_deg) = ltp().to_geodetic(0.0, 0.0);
        x.set_mission(Mission {
            items: vec![
                MissionCommand::Delay { delay_s: 5.0 },
                MissionCommand::LoiterTurns { lat_deg, lon_deg, altitude_m: 5100.0, radius_m: -300.0, turns: 1.0 },
                MissionCommand::ReturnToLaunch,
            ],
        });
        let s = ExecSettings { min_radius_m: 350.0, ..ExecSettings::default() };
        x.start(&at(500.0, 0.0, 40.0, 0.0));
        let held = x.step(&at(500.0, 0.0, 40.0, 0.0), 0.0, &s);
        assert!(matches!(held.target, NavTarget::Leg { .. }) && x.current_item() == 0, "the delay keeps the course");
        x.step(&at(700.0, 0.0, 40.0, 0.0), 4.9, &s);
        assert_eq!(x.current_item(), 0);
        let loiter = x.step(&at(700.0, 0.0, 40.0, 0.0), 5.0, &s);
        assert_eq!(loiter.altitude_m, Some(5100.0));
        let NavTarget::Loiter { radius_m, clockwise, .. } = loiter.target else { panic!("{loiter:?}") };
        assert!(radius_m == 350.0 && !clockwise, "radius raised to the tightest turn; negative is counter-clockwise");
        // Fly a counter-clockwise circle of 350 m: one turn completes the item.
        let mut t = 6.0;
        for k in 0..=400 {
            let a = -(k as f64) * std::f64::consts::TAU / 380.0;
            let (s_a, c_a) = a.sin_cos();
            x.step(&at(350.0 * c_a, 350.0 * s_a, 40.0 * s_a, -40.0 * c_a), t, &s);
            t += 0.1;
            if x.current_item() == 2 {
                assert!(k >= 380, "one full turn first ({k})");
                break;
            }
        }
        assert_eq!(x.current_item(), 2);
        let home = x.step(&at(350.0, 0.0, 40.0, 0.0), t, &s);
        assert!(matches!(home.target, NavTarget::Leg { to, .. } if to == Ne::default()));
        x.step(&at(20.0, 0.0, -40.0, 0.0), t + 1.0, &s);
        assert!(x.is_complete());
        assert_eq!(drain(&mut x), vec![0, 1, 2]);
    }

    #[test]
    fn jump_loops_without_navigation_do_not_hang() {
        let mut x = MissionExecutor::new(ltp());
        x.set_mission(Mission { items: vec![MissionCommand::Jump { target: 0, repeat: u16::MAX }] });
        x.start(&at(0.0, 0.0, 40.0, 0.0));
        // 65535 jumps at 8 items per step take 8192 steps; 1000 steps are still jumping.
        for k in 0..1000 {
            x.step(&at(0.0, 0.0, 40.0, 0.0), k as f64 * 0.01, &ExecSettings::default());
        }
        assert!(!x.is_complete());
        assert!(!x.set_current_item(1) && x.set_current_item(0));
    }
}
