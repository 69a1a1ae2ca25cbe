//! The geofence and rally points in flight, as ArduPlane handles them (its
//! `Plane::fence_check` and `AP_Rally`):
//!
//! - Every step the fence ([`crate::pilot::fence::check`]) is checked. A new breach while armed
//!   and in the air is told ("Polygon fence breached", NOTICE) and handled by
//!   `FENCE_ACTION`: 0 report only, 1 RTL, 6 GUIDED to the fence's return point. The
//!   aircraft is then in fence recovery: further breaches are not acted on until a
//!   mode change by anything else ends it. Back inside outside a recovery: "Fence
//!   breach cleared".
//! - `FENCE_ENABLE` switches the fence when written; DO_FENCE_ENABLE switches it
//!   without writing the parameter (1 with no fence present fails, as on ArduPilot).
//! - RTL flies to the nearest rally point, unless every one is farther than
//!   `RALLY_LIMIT_KM` (0: no limit) or `RALLY_INCL_HOME` is 1 and home is nearer; then
//!   home. At a rally point it takes the point's altitude (above home) when the
//!   envelope allows it, else keeps the altitude flown.

pub mod check;

use missions::{Fence, RallyPoint};

use super::*;
use crate::pilot::fence::check::{fence_action, fence_names, FenceMonitor, FenceSettings, LocalFence};
use crate::vehicle::{FenceEnable, FenceStatus};

/// The geofence, the rally points and where RTL flies.
pub(in crate::pilot) struct FenceRoom {
    /// The geofence and rally points.
    pub(in crate::pilot) geofence: fence::GeofenceState,
    /// Where RTL flies (home or a rally point); set on mode entry.
    pub(in crate::pilot) rtl: fence::RtlTarget,
}

/// The fence and rally points loaded, in both coordinates, and the fence's state.
#[derive(Clone, Debug, Default)]
pub(super) struct GeofenceState {
    /// As uploaded (kept to move with home).
    fence: Fence,
    local: LocalFence,
    monitor: FenceMonitor,
    /// `FENCE_ENABLE` when last seen (None before the first step).
    enable_param: Option<f64>,
    /// A breach's action is being flown: further breaches are not acted on.
    pub(super) recovery: bool,
    rally: Vec<RallyPoint>,
    /// The rally points in north-east metres around home, and their altitudes AMSL.
    rally_local: Vec<(Ne, f64)>,
}

/// Where RTL flies.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct RtlTarget {
    pub(super) point: Ne,
    /// The rally point's number, None for home.
    pub(super) rally: Option<usize>,
    /// A descent flown on a slope to the point, as ArduPlane's glide slope.
    pub(super) glide: Option<RtlGlide>,
}

/// RTL's descent on a straight slope from where it began to its altitude over the point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RtlGlide {
    /// Altitude at the start and over the point, m AMSL.
    pub(super) from_m: f64,
    pub(super) to_m: f64,
    /// Distance from the start to the point, m.
    pub(super) distance_m: f64,
}

impl RtlGlide {
    /// The slope's altitude `to_go_m` from the point, m AMSL.
    pub(super) fn altitude_at(&self, to_go_m: f64) -> f64 {
        self.to_m + (self.from_m - self.to_m) * (to_go_m / self.distance_m).clamp(0.0, 1.0)
    }
}

impl Autopilot {
    fn fence_settings(&self) -> FenceSettings {
        let get = |name| self.params.read(name);
        FenceSettings {
            types: get(names::FENCE_TYPE) as u8,
            alt_max_m: get(names::FENCE_ALT_MAX),
            alt_min_m: get(names::FENCE_ALT_MIN),
            radius_m: get(names::FENCE_RADIUS),
            margin_m: get(names::FENCE_MARGIN),
        }
    }

    fn fence_action(&self) -> u8 {
        self.params.read(names::FENCE_ACTION) as u8
    }

    /// Loads the fence's zones (an empty fence removes them).
    pub(super) fn set_fence(&mut self, fence: Fence) -> CommandOutcome {
        self.fence.geofence.local = LocalFence::new(&fence, &self.home.tangent_plane());
        self.fence.geofence.fence = fence;
        CommandOutcome::Accepted
    }

    /// Loads the rally points (none removes them).
    pub(super) fn set_rally(&mut self, points: Vec<RallyPoint>) -> CommandOutcome {
        self.fence.geofence.rally = points;
        self.relocate_geofence();
        CommandOutcome::Accepted
    }

    pub fn fence(&self) -> &Fence {
        &self.fence.geofence.fence
    }

    pub fn rally_points(&self) -> &[RallyPoint] {
        &self.fence.geofence.rally
    }

    /// Recomputes the local coordinates after home moved.
    pub(super) fn relocate_geofence(&mut self) {
        let plane = self.home.tangent_plane();
        self.fence.geofence.local = LocalFence::new(&self.fence.geofence.fence, &plane);
        let home_alt = self.home.altitude_amsl_m;
        self.fence.geofence.rally_local = self
            .fence
            .geofence
            .rally
            .iter()
            .map(|r| {
                let (n, e) = plane.to_local(r.position.lat_deg, r.position.lon_deg);
                (Ne::new(n, e), home_alt + r.altitude_rel_m)
            })
            .collect();
    }

    /// MAV_CMD_DO_FENCE_ENABLE.
    pub(super) fn fence_enable(&mut self, what: FenceEnable) -> CommandOutcome {
        let settings = self.fence_settings();
        match what {
            FenceEnable::Disable => self.fence.geofence.monitor.enable(false, &settings),
            FenceEnable::Enable => {
                if FenceMonitor::present(&settings, self.fence.geofence.local.has_zones()) == 0 {
                    return CommandOutcome::failed("Fence enable refused: no fence present (FENCE_TYPE, uploaded zones)");
                }
                self.fence.geofence.monitor.enable(true, &settings);
            }
            FenceEnable::DisableFloor => self.fence.geofence.monitor.disable_floor(),
        }
        if what != FenceEnable::Enable {
            self.fence.geofence.recovery = false;
        }
        CommandOutcome::Accepted
    }

    /// The geofence for telemetry.
    pub fn fence_status(&self) -> FenceStatus {
        let m = &self.fence.geofence.monitor;
        let present = FenceMonitor::present(&self.fence_settings(), self.fence.geofence.local.has_zones()) != 0;
        FenceStatus {
            present,
            enabled: m.enabled(),
            acting: present && m.enabled() && self.fence_action() != fence_action::REPORT_ONLY,
            breaches: m.breaches(),
            breach_count: m.breach_count(),
            breach_time_s: m.breach_time_s(),
        }
    }

    /// Switches the fence when `FENCE_ENABLE` has been written since it was last seen.
    fn follow_fence_enable(&mut self, settings: &FenceSettings) {
        let enable_param = self.params.read(names::FENCE_ENABLE);
        if self.fence.geofence.enable_param != Some(enable_param) {
            self.fence.geofence.enable_param = Some(enable_param);
            self.fence.geofence.monitor.enable(enable_param != 0.0, settings);
        }
    }

    /// Checks the fence and carries out the breach action (module docs).
    pub(super) fn watch_fence(&mut self, obs: &Observation) {
        let settings = self.fence_settings();
        self.follow_fence_enable(&settings);
        let had = self.fence.geofence.monitor.breaches();
        let position = Ne::new(obs.state.north, obs.state.east);
        let alt_rel_m = obs.state.altitude - self.home.altitude_amsl_m;
        let check = self.fence.geofence.monitor.check(&settings, &self.fence.geofence.local, position, alt_rel_m, obs.time_s);
        if check.floor_enabled {
            self.notify(Severity::Notice, "Min Alt fence enabled (auto enable)".into());
        }
        if !self.armed || obs.on_ground || self.fence.geofence.recovery {
            return;
        }
        if check.new_breaches != 0 {
            self.notify(Severity::Notice, format!("{} breached", fence_names(check.new_breaches)));
            let outcome = match self.fence_action() {
                fence_action::RTL => self.set_mode(FlightMode::Rtl, obs),
                fence_action::GUIDED => self.fence_guided(obs),
                _ => return,
            };
            match outcome.reason() {
                None => self.fence.geofence.recovery = true,
                Some(why) => {
                    let text = format!("Fence action refused: {why}");
                    self.notify(Severity::Critical, text);
                }
            }
        } else if had != 0 && self.fence.geofence.monitor.breaches() == 0 {
            self.notify(Severity::Notice, "Fence breach cleared".into());
        }
    }

    /// The enabled fences a fly-to point at `point`, `altitude_amsl_m` (None: the
    /// altitude flown is kept), lies outside of, named (None: inside them all).
    pub(super) fn fly_to_outside_fence(&mut self, point: Ne, altitude_amsl_m: Option<f64>) -> Option<String> {
        let outside = self.outside_fences(point, altitude_amsl_m);
        (outside != 0).then(|| fence_names(outside))
    }

    /// The `FENCE_TYPE` bits of the enabled fences `point`, `altitude_amsl_m` lies
    /// outside of (0: inside them all).
    pub(super) fn outside_fences(&mut self, point: Ne, altitude_amsl_m: Option<f64>) -> u8 {
        let settings = self.fence_settings();
        self.follow_fence_enable(&settings);
        let alt_rel_m = altitude_amsl_m.map(|a| a - self.home.altitude_amsl_m);
        self.fence.geofence.monitor.outside(&settings, &self.fence.geofence.local, point, alt_rel_m)
    }

    /// FENCE_ACTION 6: GUIDED to the fence's return point (home without one), at the
    /// altitude flown.
    fn fence_guided(&mut self, obs: &Observation) -> CommandOutcome {
        let center = self.fence.geofence.local.return_point().unwrap_or_default();
        let outcome = self.set_mode(FlightMode::Guided, obs);
        if outcome == CommandOutcome::Accepted {
            self.nav.guided = GuidedCircle::at_entry(center, &self.home);
        }
        outcome
    }

    /// Where RTL from `position` flies: the rally point or home (module docs).
    pub(super) fn rtl_target(&self, position: Ne) -> RtlTarget {
        let home = RtlTarget::default();
        let nearest = self
            .fence
            .geofence
            .rally_local
            .iter()
            .enumerate()
            .map(|(i, (p, _))| (i, p.distance(position)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, distance_m)) = nearest else { return home };
        let limit_m = self.params.read(names::RALLY_LIMIT_KM) * 1000.0;
        if limit_m > 0.0 && distance_m > limit_m {
            return home;
        }
        let include_home = self.params.read(names::RALLY_INCL_HOME) != 0.0;
        if include_home && position.distance(Ne::default()) <= distance_m {
            return home;
        }
        RtlTarget { point: self.fence.geofence.rally_local[i].0, rally: Some(i), glide: None }
    }

    /// The altitude AMSL of rally point `i`.
    pub(super) fn rally_altitude(&self, i: usize) -> Option<f64> {
        self.fence.geofence.rally_local.get(i).map(|(_, alt)| *alt)
    }
}
