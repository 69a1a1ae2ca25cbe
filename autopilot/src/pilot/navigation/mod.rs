//! Lateral navigation: home, the mission, and where each mode flies (the L1
//! guidance target and the bank limit).

pub mod l1;
pub mod loiter;
pub mod mission;
pub(in crate::pilot) mod over_ground;

use missions::mission::RADIUS_MAX_M;

use super::*;
use crate::vehicle::{GuidedPoint, GuidedTarget, GUIDED_DISTANCE_MAX_M};

/// Where the modes that fly somewhere are going: the mission, the mode anchors, GUIDED's point, the last guidance step.
pub(in crate::pilot) struct Navigation {
    pub(in crate::pilot) mission: MissionExecutor,
    /// Where LOITER circles, or RTL's leg starts; set on mode entry.
    pub(in crate::pilot) mode_anchor: Ne,
    /// RTL has reached home and circles it.
    pub(in crate::pilot) rtl_home_reached: bool,
    /// The point GUIDED flies to and circles.
    pub(in crate::pilot) guided: GuidedCircle,
    /// What AUTO does after the last item.
    pub(in crate::pilot) mission_end: MissionEnd,
    /// The last guidance step (None when flying wings level).
    pub(in crate::pilot) guidance: Option<GuidanceOutput>,
    /// Position and velocity at the last step.
    pub(in crate::pilot) last_nav: NavState,
    /// The measured airspeed low-passed ([`over_ground`]), m/s: what the bank limit is judged on.
    pub(in crate::pilot) airspeed_filtered_mps: f64,
    /// AUTO's NAV_TAKEOFF levelled off: the item completes at this altitude, m AMSL.
    pub(in crate::pilot) takeoff_item_altitude_m: Option<f64>,
    /// Mission items refused while flown, for the driver (bounded like the notices).
    pub(in crate::pilot) refused_items: VecDeque<RefusedItem>,
}

/// The point GUIDED circles and how.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct GuidedCircle {
    pub(super) center: Ne,
    pub(super) lat_deg: f64,
    pub(super) lon_deg: f64,
    /// Signed radius (negative counter-clockwise); None: `WP_LOITER_RAD`.
    pub(super) loiter_radius_m: Option<f64>,
}

impl GuidedCircle {
    /// Circling the point where GUIDED was entered, at `WP_LOITER_RAD`.
    pub(super) fn at_entry(center: Ne, home: &Home) -> Self {
        let (lat_deg, lon_deg) = home.position_ne(center.north, center.east);
        Self { center, lat_deg, lon_deg, loiter_radius_m: None }
    }
}

/// How far past its demand the roll loop holds a steady turn at `bank_rad`, rad:
/// `tconst_s` x the turn's body roll rate g tan(phi) sin(theta) / V (theta taken as
/// alpha, a level turn's pitch; 1 to 2 deg at 45 deg of bank).
pub fn overbank_rad(tconst_s: f64, airspeed_mps: f64, bank_rad: f64, alpha_rad: f64) -> f64 {
    tconst_s * sim::atmosphere::G0 * bank_rad.tan() * alpha_rad.sin().abs() / airspeed_mps.max(1.0)
}

impl Autopilot {
    /// Flies to `target` in GUIDED (see the module docs): checked whole first, so a
    /// refusal changes nothing.
    pub(super) fn fly_to(&mut self, target: &GuidedTarget, obs: &Observation) -> CommandOutcome {
        if self.mode != FlightMode::Guided && !target.enter_guided {
            return CommandOutcome::failed(format!("Fly-to refused: {} is not GUIDED", self.mode));
        }
        let (lat, lon) = (target.lat_deg, target.lon_deg);
        if !(lat.is_finite() && lon.is_finite() && (-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon)) {
            return CommandOutcome::denied(format!("Fly-to refused: no such point {lat}, {lon}"));
        }
        let (north, east) = self.home.tangent_plane().to_local(lat, lon);
        let center = Ne::new(north, east);
        let from_home = center.distance(Ne::default());
        if from_home > GUIDED_DISTANCE_MAX_M {
            return CommandOutcome::denied(format!(
                "Fly-to refused: {:.0} km from home, at most {:.0}",
                from_home / 1000.0,
                GUIDED_DISTANCE_MAX_M / 1000.0
            ));
        }
        if let Some(r) = target.loiter_radius_m {
            if !(r.is_finite() && r.abs() <= RADIUS_MAX_M) {
                return CommandOutcome::denied(format!("Fly-to refused: loiter radius {r} m, at most {RADIUS_MAX_M}"));
            }
        }
        if let Some(altitude) = target.altitude_amsl_m {
            let limits = self.setpoints.settings();
            if !altitude.is_finite() {
                return CommandOutcome::denied("Fly-to refused: altitude is not a number");
            }
            let airspeed = self.setpoints.target_airspeed();
            let (lo, hi) = (obs.xi.min(self.xi_command), obs.xi.max(self.xi_command));
            if let Err(e) = self.setpoints.check(&self.aircraft, altitude, airspeed, lo, hi) {
                return CommandOutcome::denied(format!(
                    "Fly-to refused: altitude {altitude:.0} m ({:.0}..{:.0}): {}",
                    limits.altitude_min_m,
                    limits.altitude_max_m,
                    super::commands::altitude_refusal(altitude, &e)
                ));
            }
        }
        if let Some(fences) = self.fly_to_outside_fence(center, target.altitude_amsl_m) {
            // ArduPlane DENIES a destination outside an enabled fence.
            return CommandOutcome::denied(format!("Fly-to refused: outside the {fences}"));
        }
        if self.mode != FlightMode::Guided {
            // Cannot be refused: GUIDED has no precondition.
            let _ = self.set_mode(FlightMode::Guided, obs);
        }
        if let Some(altitude) = target.altitude_amsl_m {
            // Checked above at the same airspeed and shapes.
            let _ = self.setpoints.set_altitude(&self.aircraft, altitude, obs.xi, self.xi_command);
        }
        self.nav.guided = GuidedCircle { center, lat_deg: lat, lon_deg: lon, loiter_radius_m: target.loiter_radius_m };
        CommandOutcome::Accepted
    }

    /// What AUTO does after the last item from now on.
    pub fn set_mission_end(&mut self, end: MissionEnd) {
        self.nav.mission_end = end;
    }

    /// The mission has been flown to its end (until AUTO or a new mission restarts it).
    pub fn mission_complete(&self) -> bool {
        self.nav.mission.is_complete()
    }

    /// The point GUIDED flies to (None in the other modes).
    pub fn guided_target(&self) -> Option<GuidedPoint> {
        (self.mode == FlightMode::Guided).then(|| GuidedPoint {
            lat_deg: self.nav.guided.lat_deg,
            lon_deg: self.nav.guided.lon_deg,
            altitude_amsl_m: self.setpoints.target_altitude(),
        })
    }

    /// Home: the origin of the north-east plane positions live on, and where RTL flies.
    pub fn home(&self) -> &Home {
        &self.home
    }

    /// Moves home (the plant's north/east must be relative to the same point).
    pub fn set_home(&mut self, home: Home) {
        self.home = home;
        // The home field is the lowest altitude target.
        if let Ok(s) = setpoint_settings(&self.params, self.altitude_range_m()) {
            let _ = self.setpoints.set_settings(s);
        }
        self.nav.mission.set_home(home.tangent_plane());
        self.relocate_geofence();
    }

    /// Loads `mission` after checking it against the setpoint limits. In AUTO the new
    /// mission starts at item 0 at the next step; otherwise it waits for AUTO.
    pub fn set_mission(&mut self, mission: Mission) -> CommandOutcome {
        let limits = self.setpoint_limits().mission_limits();
        if let Err(e) = mission.validate(&limits) {
            return CommandOutcome::denied(format!("Mission refused: {e}"));
        }
        self.nav.mission.set_mission(mission);
        if self.mode == FlightMode::Auto {
            // Restart from here; an empty mission loiters here.
            let nav = self.nav.last_nav;
            self.nav.mission.start(&nav);
        }
        CommandOutcome::Accepted
    }

    /// Makes item `seq` current (MISSION_SET_CURRENT); in AUTO it is flown at once.
    pub fn set_current_item(&mut self, seq: u16) -> CommandOutcome {
        if self.nav.mission.set_current_item(seq) {
            CommandOutcome::Accepted
        } else {
            CommandOutcome::denied(format!("no mission item {seq} ({} items)", self.nav.mission.mission().items.len()))
        }
    }

    pub fn mission(&self) -> &Mission {
        self.nav.mission.mission()
    }

    /// The current mission item (MISSION_CURRENT), 0 without a mission.
    pub fn current_item(&self) -> u16 {
        self.nav.mission.current_item()
    }

    /// The next mission item refused while flown, oldest first.
    pub fn poll_refused_item(&mut self) -> Option<RefusedItem> {
        self.nav.refused_items.pop_front()
    }

    /// Says why the current item is not flown as written, to the operator and the driver.
    fn refuse_item(&mut self, text: String) {
        if self.nav.refused_items.len() >= REFUSED_ITEMS_MAX {
            self.nav.refused_items.pop_front();
        }
        self.nav.refused_items.push_back(RefusedItem { seq: self.nav.mission.current_item(), reason: text.clone() });
        self.notify(Severity::Warning, text);
    }

    /// The next "mission item reached" event (MISSION_ITEM_REACHED), oldest first.
    pub fn poll_reached(&mut self) -> Option<u16> {
        self.nav.mission.poll_reached()
    }

    /// The last guidance output (None when flying wings level).
    pub fn guidance(&self) -> Option<&GuidanceOutput> {
        self.nav.guidance.as_ref()
    }

    /// Bank limit now, rad: `ROLL_LIMIT_DEG`, the airframe's limit and the stall
    /// margin's load factor at the reference (or the filtered airspeed when slower),
    /// for the shortest wing in play.
    pub fn bank_limit(&self, obs: &Observation) -> f64 {
        self.bank_limit_at(obs, self.setpoints.reference().airspeed.min(self.nav.airspeed_filtered_mps))
    }

    /// [`Self::bank_limit`] at `airspeed`, m/s.
    pub(in crate::pilot) fn bank_limit_at(&self, obs: &Observation, airspeed: f64) -> f64 {
        self.bank_limit_for_xi(airspeed, obs.xi.min(self.xi_command))
    }

    /// [`Self::bank_limit`] at `airspeed`, m/s, on the span `xi`.
    pub(in crate::pilot) fn bank_limit_for_xi(&self, airspeed: f64, xi: f64) -> f64 {
        let roll_limit = self.params.read(names::ROLL_LIMIT_DEG).to_radians();
        let r = self.setpoints.reference();
        let xi = xi.clamp(0.0, 1.0);
        let airspeed = airspeed.max(1.0);
        let margin = self.setpoints.settings().stall_margin;
        let stall_bank = sim::stall::stall_limited_bank_rad(&self.aircraft, airspeed, r.altitude, xi, margin);
        roll_limit.min(self.aircraft.bank_max()).min(stall_bank).min(self.controller_bank_limit(airspeed, r.altitude, xi))
    }

    /// The bank whose level turn the controller can fly inside its own angle-of-attack
    /// bound (the stall angle less `CTRL_STALL_MRG`, with the aircraft's limits), less
    /// the roll loop's overbank: its rate loop sees the steady turn's body roll rate
    /// -psi' sin(theta) as a roll and holds the bank `RLL2SRV_TCONST` times it past
    /// the demand, as ArduPlane's does ([`overbank_rad`]).
    fn controller_bank_limit(&self, airspeed: f64, altitude: f64, xi: f64) -> f64 {
        if self.params.read(names::CTRL_LIMITS) != 0.0 {
            return f64::INFINITY;
        }
        let alpha_max = sim::stall::stall_alpha(&self.aircraft, xi) - self.params.read(names::CTRL_STALL_MRG).to_radians();
        let bank = sim::stall::alpha_limited_bank_rad(&self.aircraft, airspeed, altitude, xi, alpha_max);
        (bank - overbank_rad(self.params.read(names::RLL2SRV_TCONST), airspeed, bank, alpha_max)).max(0.0)
    }

    pub(super) fn guidance_settings(&self, obs: &Observation) -> GuidanceSettings {
        GuidanceSettings {
            period_s: self.params.read(names::NAVL1_PERIOD),
            damping: self.params.read(names::NAVL1_DAMPING),
            bank_limit_rad: self.bank_limit(obs),
        }
    }

    /// Where the mode wants to fly (None: wings level), applying mission actions.
    pub(super) fn nav_target(&mut self, obs: &Observation) -> Option<NavTarget> {
        let (scaling, min_radius) = self.loiter_plan(obs);
        let widen = |r: f64| loiter::signed_loiter_radius(r, &scaling);
        let loiter_radius = widen(self.params.read(names::WP_LOITER_RAD));
        let nav = nav_state(obs);
        match self.mode {
            FlightMode::Manual | FlightMode::Stabilize | FlightMode::Fbwa => None,
            // Wings level during the climb-out; then circle where it ended.
            FlightMode::Takeoff if self.takeoff.is_some() => None,
            FlightMode::Takeoff | FlightMode::Loiter => Some(NavTarget::circle(self.nav.mode_anchor, loiter_radius, min_radius)),
            FlightMode::Guided => {
                let radius = self.nav.guided.loiter_radius_m.map_or(loiter_radius, widen);
                Some(NavTarget::circle(self.nav.guided.center, radius, min_radius))
            }
            FlightMode::Rtl => {
                let home = self.fence.rtl.point;
                let radius = self.params.read(names::WP_RADIUS);
                if let (Some(glide), false) = (self.fence.rtl.glide, self.nav.rtl_home_reached) {
                    // Checked at entry: every altitude of the slope lies between two legal ones.
                    let altitude = glide.altitude_at(nav.position.distance(home));
                    let _ = self.setpoints.set_altitude(&self.aircraft, altitude, obs.xi, self.xi_command);
                }
                if !self.nav.rtl_home_reached
                    && crate::pilot::navigation::mission::passed(self.nav.mode_anchor, home, nav.position, radius)
                {
                    self.nav.rtl_home_reached = true;
                    if let Some(glide) = self.fence.rtl.glide.take() {
                        let _ = self.setpoints.set_altitude(&self.aircraft, glide.to_m, obs.xi, self.xi_command);
                    }
                    let text = match self.fence.rtl.rally {
                        Some(i) => format!("RTL: rally point {i} reached, loitering"),
                        None => "RTL: home reached, loitering".into(),
                    };
                    self.notify(Severity::Info, text);
                    self.rtl_autoland_at_home(obs);
                }
                let rtl_radius = self.params.get(names::RTL_RADIUS).filter(|r| *r != 0.0).map_or(loiter_radius, widen);
                Some(if self.nav.rtl_home_reached {
                    NavTarget::circle(home, rtl_radius, min_radius)
                } else {
                    NavTarget::Leg { from: self.nav.mode_anchor, to: home }
                })
            }
            FlightMode::Auto => {
                let settings = ExecSettings {
                    acceptance_radius_m: self.params.read(names::WP_RADIUS),
                    loiter_radius_m: loiter_radius,
                    min_radius_m: min_radius,
                    loiter: scaling,
                    capture_margin_m: crate::pilot::navigation::mission::LOITER_CAPTURE_MARGIN_M,
                };
                let was_complete = self.nav.mission.is_complete();
                self.watch_takeoff_item(obs);
                let step = self.nav.mission.step(&nav, obs.time_s, &settings);
                // ArduPlane's texts, numbered as ArduPlane numbers items (home is 0).
                while let Some(news) = self.nav.mission.poll_news() {
                    let text = match news {
                        ExecNews::Started { seq, name } => format!("Mission: {} {name}", seq + 1),
                        ExecNews::WaypointReached { seq, distance_m } => {
                            format!("Reached waypoint #{} dist {distance_m:.0}m", seq + 1)
                        }
                    };
                    self.notify(Severity::Info, text);
                }
                if let Some(altitude) = step.altitude_m {
                    if let Err(e) = self.setpoints.set_altitude(&self.aircraft, altitude, obs.xi, self.xi_command) {
                        self.refuse_item(format!("Item {} altitude refused: {e}", self.nav.mission.current_item()));
                    }
                }
                if let Some(action) = step.action {
                    self.apply_action(action, obs);
                }
                if self.nav.mission.is_complete() && !was_complete {
                    match self.nav.mission_end {
                        MissionEnd::Loiter => self.notify(Severity::Info, "Mission complete: loitering".into()),
                        MissionEnd::Rtl => {
                            self.notify(Severity::Info, "Mission complete, changing mode to RTL".into());
                            // Refused only outside the envelope at cruise speed: circle here instead.
                            if let Some(reason) = self.set_mode(FlightMode::Rtl, obs).reason().map(str::to_owned) {
                                self.notify(Severity::Warning, reason);
                            }
                        }
                    }
                }
                Some(step.target)
            }
            FlightMode::Land => Some(self.autoland_target(obs)),
            FlightMode::Fbwb | FlightMode::Cruise => None,
        }
    }

    pub(super) fn apply_action(&mut self, action: DoAction, obs: &Observation) {
        let refused = match action {
            DoAction::ChangeSpeed { airspeed_mps } => {
                match self.setpoints.set_airspeed(&self.aircraft, airspeed_mps, obs.xi, self.xi_command) {
                    Ok(()) => self.notify(Severity::Info, format!("Set airspeed {airspeed_mps:.0} m/s")),
                    // As ArduPlane's do_change_speed: the item is done, the speed unchanged.
                    Err(e) => self.notify(Severity::Warning, format!("Change speed ignored: {e}")),
                }
                None
            }
            DoAction::ChangeAltitude { altitude_m } => {
                self.setpoints.set_altitude(&self.aircraft, altitude_m, obs.xi, self.xi_command).err().map(|e| e.to_string())
            }
            DoAction::SetMorph { xi } => self.set_xi(xi, obs).reason().map(str::to_owned),
            // The item's takeoff started on the runway ([`Self::auto_on_ground`]) is under way.
            DoAction::Takeoff { .. } if self.takeoff.is_some() => None,
            DoAction::Takeoff { pitch_deg, altitude_m } => self
                .start_takeoff(Some(altitude_m), (pitch_deg > 0.0).then_some(pitch_deg), None, obs)
                .reason()
                .map(str::to_owned),
            DoAction::Land { from, to, altitude_m } => self.start_landing(from, to, altitude_m, obs).reason().map(str::to_owned),
            DoAction::SkipPayload { command } => {
                let name = missions::item::payload_name(command).unwrap_or("payload item");
                self.notify(Severity::Info, format!("{name} skipped: no payload"));
                None
            }
        };
        if let Some(why) = refused {
            self.refuse_item(format!("Mission action refused: {why}"));
        }
    }
}
