//! What a flight amounted to: deviations, LPV agreement, solver statistics and
//! the verdict of the scenario's pass criteria, in user units (m/s, deg,
//! deg/s, m), shaped for `summary.json`.

use std::collections::BTreeMap;

use missions::scenario::{PassCriteria, StateBounds, WaypointsReached};
use missions::MissionCommand;
use missions::Scenario;
use serde::Serialize;
use sim::dynamics::LonVector;

use sim::events::FlightEvent;

use crate::flight::{Ending, FlightRecord, NoticeLog, ReachedItem, RefusedItem};
use crate::record::Range;

/// The summary's key for each state, and the factor from SI to its unit.
pub const STATE_KEYS: [(&str, f64); 5] = [
    ("airspeed_mps", 1.0),
    ("alpha_deg", 180.0 / std::f64::consts::PI),
    ("theta_deg", 180.0 / std::f64::consts::PI),
    ("pitch_rate_dps", 180.0 / std::f64::consts::PI),
    ("altitude_m", 1.0),
];

/// Per-state numbers keyed like [`STATE_KEYS`].
pub type PerState = BTreeMap<&'static str, f64>;

#[derive(Clone, Debug, Serialize)]
pub struct SolverSummary {
    pub solves: u64,
    pub failures: u64,
    pub fallbacks: u64,
    /// Share of the QP controller's steps answered by the exact fast path.
    pub fast_path_share: f64,
    pub median_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    /// Wall-time budget of a control step in real time: the sample time, us.
    pub deadline_us: f64,
    /// Control steps whose computation took longer than `deadline_us`.
    pub deadline_misses: u64,
    /// Mission runs: the autopilot declared the controller emergency (switched to LQR).
    pub emergency: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct Difference {
    pub max_abs: PerState,
    pub rms: PerState,
}

#[derive(Clone, Debug, Serialize)]
pub struct LpvDifference {
    pub whole_run: Difference,
    /// Over t < `window_s`.
    pub window_s: f64,
    pub before_window: Difference,
}

#[derive(Clone, Debug, Serialize)]
pub struct CriterionResult {
    pub name: String,
    pub passed: bool,
    pub detail: String,
}

/// How hard the controller worked: actuator positions against the trim input.
#[derive(Clone, Debug, Serialize)]
pub struct InputUse {
    pub elevator_max_abs_dev_deg: f64,
    pub elevator_rms_dev_deg: f64,
    pub throttle_max_abs_dev_pct: f64,
    pub throttle_rms_dev_pct: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct ControllerSummary {
    pub max_abs_dev: PerState,
    pub rms_dev: PerState,
    pub input_use: InputUse,
    /// Integration steps with a state outside the paper's state box.
    pub constraint_violations: u64,
    pub steps_outside_alpha_fit: u64,
    pub solver: SolverSummary,
    /// Building the controller (terminal sets, schedules), s.
    pub setup_s: f64,
    /// Flying the scenario, s (realtime_factor = simulated_s / wall_s).
    pub wall_s: f64,
    pub realtime_factor: f64,
    pub ending: String,
    pub simulated_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lpv_difference: Option<LpvDifference>,
    /// Liftoffs and touchdowns, in time order (none for a flight that stays in the air).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ground_contacts: Vec<GroundContact>,
    /// Takeoffs from the runway: the rotation (the liftoff is in `ground_contacts`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation: Option<Rotation>,
    /// Takeoffs: the controller's climb-out, from the liftoff to the level-off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub climb_out: Option<ClimbOut>,
    pub energy: EnergySummary,
    /// The autopilot's landings: each touchdown's sink rate and distance from the aim point.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub landings: Vec<crate::vehicle::LandingReport>,
    /// Mission items the vehicle refused while flying them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub refused_items: Vec<RefusedItem>,
    /// Every STATUSTEXT the vehicle sent, with its simulated time and severity.
    pub statustext: NoticeLog,
    pub criteria: Vec<CriterionResult>,
    pub passed: bool,
}

/// Where a takeoff rotated: the end of the roll with the nose down.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Rotation {
    pub time_s: f64,
    /// True airspeed at rotation, m/s.
    pub airspeed_mps: f64,
    /// Ground roll from rest to rotation, m.
    pub ground_roll_m: f64,
    pub xi: f64,
}

/// The climb-out a takeoff flew from the liftoff to the level-off, averaged over
/// its steps (the transient after the liftoff included).
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct ClimbOut {
    pub duration_s: f64,
    /// Mean true airspeed, m/s.
    pub airspeed_mps: f64,
    /// Mean pitch, deg.
    pub pitch_deg: f64,
    /// Mean vertical speed, m/s.
    pub climb_rate_mps: f64,
    /// Height gained, m.
    pub height_m: f64,
    #[serde(skip)]
    steps: u64,
}

impl ClimbOut {
    /// Adds one step of `dt_s` ending at `state`, `climbed_m` since the last.
    pub fn add(&mut self, state: &sim::State, dt_s: f64, climbed_m: f64) {
        let n = self.steps as f64;
        self.airspeed_mps = (self.airspeed_mps * n + state.airspeed) / (n + 1.0);
        self.pitch_deg = (self.pitch_deg * n + state.theta.to_degrees()) / (n + 1.0);
        self.steps += 1;
        self.duration_s += dt_s;
        self.height_m += climbed_m;
        self.climb_rate_mps = self.height_m / self.duration_s;
    }
}

/// What the flight cost the propulsion battery ([`sim::propulsion`]).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EnergySummary {
    /// Electrical energy drawn from the battery, Wh.
    pub used_wh: f64,
    /// Charge drawn, mAh.
    pub used_mah: f64,
    /// Distance flown over the ground, km.
    pub ground_distance_km: f64,
    /// Energy per km over the ground, Wh/km (null for a flight that went nowhere).
    pub per_km_wh: Option<f64>,
    /// Charge left at the end, % of the capacity.
    pub remaining_pct: f64,
    /// When the battery was used up and the motor stopped, s (null: it lasted).
    pub exhausted_at_s: Option<f64>,
}

impl EnergySummary {
    pub fn of(battery: &sim::propulsion::BatteryReading, ground_distance_m: f64, events: &[FlightEvent]) -> Self {
        let km = ground_distance_m / 1000.0;
        Self {
            used_wh: battery.consumed_wh,
            used_mah: battery.consumed_mah,
            ground_distance_km: km,
            per_km_wh: (ground_distance_m >= 1.0).then(|| battery.consumed_wh / km),
            remaining_pct: 100.0 * battery.remaining,
            exhausted_at_s: events.iter().find(|e| matches!(e, FlightEvent::BatteryExhausted { .. })).map(FlightEvent::time_s),
        }
    }
}

/// A liftoff or touchdown of the flight, from the world's events.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GroundContact {
    Liftoff {
        time_s: f64,
        airspeed_mps: f64,
        ground_roll_m: f64,
        xi: f64,
    },
    Touchdown {
        time_s: f64,
        sink_rate_mps: f64,
        airspeed_mps: f64,
        hard: bool,
        /// Where on the runway: along it from its takeoff end, right of its centreline,
        /// m, and the heading's angle from its axis, deg (none without a runway).
        runway_along_m: Option<f64>,
        runway_cross_m: Option<f64>,
        heading_error_deg: Option<f64>,
    },
}

/// The flight's liftoffs and touchdowns.
pub fn ground_contacts(events: &[FlightEvent]) -> Vec<GroundContact> {
    let hard_at = |t: f64| events.iter().any(|e| matches!(e, FlightEvent::HardTouchdown { time_s, .. } if *time_s == t));
    events
        .iter()
        .filter_map(|e| match *e {
            FlightEvent::Liftoff { airspeed_mps, ground_roll_m, xi, time_s } => {
                Some(GroundContact::Liftoff { time_s, airspeed_mps, ground_roll_m, xi })
            }
            FlightEvent::Touchdown { sink_rate_mps, airspeed_mps, time_s, runway, .. } => Some(GroundContact::Touchdown {
                time_s,
                sink_rate_mps,
                airspeed_mps,
                hard: hard_at(time_s),
                runway_along_m: runway.map(|r| r.along_m),
                runway_cross_m: runway.map(|r| r.cross_m),
                heading_error_deg: runway.map(|r| r.heading_error_rad.to_degrees()),
            }),
            _ => None,
        })
        .collect()
}

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scenario: String,
    pub passed: bool,
    /// A signal stopped the run: the flights end where they were, and it did not pass.
    pub interrupted: bool,
    pub controllers: BTreeMap<String, ControllerSummary>,
}

fn per_state(v: &LonVector) -> PerState {
    STATE_KEYS.iter().enumerate().map(|(i, (k, f))| (*k, v[i] * f)).collect()
}

impl Difference {
    pub fn from_vectors(max_abs: &LonVector, rms: &LonVector) -> Self {
        Self { max_abs: per_state(max_abs), rms: per_state(rms) }
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[rank.min(sorted.len() - 1)]
}

/// Checks each bound; returns (all within, detail text).
fn check_bounds(bounds: &StateBounds, measured: &PerState) -> (bool, String) {
    let mut ok = true;
    let mut parts = Vec::new();
    for (key, bound) in bounds.entries() {
        if let Some(b) = bound {
            let m = measured[key];
            ok &= m <= b;
            parts.push(format!("{key} {m:.4} {} {b}", if m <= b { "<=" } else { ">" }));
        }
    }
    (ok, parts.join(", "))
}

fn judge(c: &PassCriteria, n: usize, rec: &FlightRecord, scenario: &Scenario) -> Vec<CriterionResult> {
    let mut out = Vec::new();
    let Some(stats) = rec.stats.criteria.get(n) else { return out };
    let suffix = if c.after_s > 0.0 { format!(" (t >= {} s)", c.after_s) } else { String::new() };
    if c.completes {
        let passed = rec.ending == Ending::Completed;
        let detail = match &rec.ending {
            Ending::Completed => format!("flew all {} s", scenario.duration_s),
            Ending::LeftValidity(e) => e.to_string(),
            Ending::Interrupted { at_s } => format!("interrupted at {at_s:.1} s"),
        };
        out.push(CriterionResult { name: format!("pass[{n}].completes"), passed, detail });
    }
    if let Some(b) = &c.max_abs_dev {
        let (passed, detail) = check_bounds(b, &stats.deviation.difference().max_abs);
        out.push(CriterionResult { name: format!("pass[{n}].max_abs_dev"), passed, detail: detail + &suffix });
    }
    if c.within_state_limits {
        let v = stats.outside_state_limits;
        out.push(CriterionResult {
            name: format!("pass[{n}].within_state_limits"),
            passed: v == 0,
            detail: format!("{v} steps outside the paper's state box{suffix}"),
        });
    }
    if let Some(max) = c.max_fallbacks {
        out.push(CriterionResult {
            name: format!("pass[{n}].max_fallbacks"),
            passed: rec.fallbacks <= max,
            detail: format!("{} fallbacks, at most {max} allowed", rec.fallbacks),
        });
    }
    if let Some(w) = &c.waypoints_reached {
        out.push(judge_waypoints(w, n, rec, scenario));
    }
    if c.no_failsafe {
        let mut seen = Vec::new();
        if rec.emergency {
            seen.push("controller emergency (LQR flies)".to_owned());
        }
        if let Some(t) = rec.underspeed_at_s {
            seen.push(format!("underspeed from {t:.1} s"));
        }
        if let Some(t) = rec.engine_failed_at_s {
            seen.push(format!("engine failure from {t:.1} s"));
        }
        if let Some(t) = rec.elevator_failed_at_s {
            seen.push(format!("elevator failure from {t:.1} s"));
        }
        out.push(CriterionResult {
            name: format!("pass[{n}].no_failsafe"),
            passed: seen.is_empty(),
            detail: if seen.is_empty() { "no failsafe".to_owned() } else { seen.join(", ") },
        });
    }
    for (key, band, range) in
        [("altitude_band_m", c.altitude_band_m, stats.altitude_m), ("airspeed_band_mps", c.airspeed_band_mps, stats.airspeed_mps)]
    {
        if let Some([lo, hi]) = band {
            let Range { min, max } = range;
            let passed = min >= lo && max <= hi;
            let verdict = if passed { "within" } else { "outside" };
            out.push(CriterionResult {
                name: format!("pass[{n}].{key}"),
                passed,
                detail: format!("{min:.3} .. {max:.3} {verdict} [{lo}, {hi}]{suffix}"),
            });
        }
    }
    if let Some(l) = &c.landed {
        let nearest = rec.landings.iter().map(|r| r.distance_from_aim_m).fold(f64::INFINITY, f64::min);
        let passed = nearest <= l.within_m && rec.ended_parked;
        let detail = match rec.landings.last() {
            None => "no landing".to_owned(),
            Some(r) => format!(
                "{} landing(s), nearest {nearest:.1} m from the aim point (<= {} m), last sink {:.2} m/s; {}",
                rec.landings.len(),
                l.within_m,
                r.sink_rate_mps,
                if rec.ended_parked { "ended at rest, disarmed" } else { "did not end at rest and disarmed" }
            ),
        };
        out.push(CriterionResult { name: format!("pass[{n}].landed"), passed, detail });
    }
    if let Some(l) = &c.lpv_agreement {
        let (passed, detail) = if rec.stats.lpv_whole_run.is_some() {
            check_bounds(&l.max_abs_diff, &stats.lpv.difference().max_abs)
        } else {
            (false, "this run flew no LPV model alongside (open loop only)".into())
        };
        out.push(CriterionResult {
            name: format!("pass[{n}].lpv_agreement"),
            passed,
            detail: format!("{detail} over t < {} s", l.until_s),
        });
    }
    out
}

/// Every waypoint item of the mission must be reached each time the mission comes
/// to it; here: at least once, every reach within `within_m` horizontally and
/// `altitude_within_m` vertically (a reach outside either is no reach), the last by
/// `by_s`, and none of them refused by the vehicle.
fn judge_waypoints(w: &WaypointsReached, n: usize, rec: &FlightRecord, scenario: &Scenario) -> CriterionResult {
    let items = scenario.mission().map(|m| m.items).unwrap_or_default();
    let waypoints: Vec<u16> =
        items.iter().enumerate().filter(|(_, m)| matches!(m, MissionCommand::Waypoint { .. })).map(|(i, _)| i as u16).collect();
    let reaches: Vec<&ReachedItem> = rec.reached.iter().filter(|r| waypoints.contains(&r.seq)).collect();
    let in_3d = |r: &&ReachedItem| r.altitude_error_m.is_none_or(|e| e.abs() <= w.altitude_within_m);
    let missing: Vec<u16> = waypoints.iter().copied().filter(|seq| !reaches.iter().any(|r| r.seq == *seq && in_3d(r))).collect();
    let far = reaches.iter().map(|r| r.distance_m.unwrap_or(f64::INFINITY)).fold(0.0, f64::max);
    let high = reaches.iter().filter_map(|r| r.altitude_error_m).fold(0.0, |m: f64, e| m.max(e.abs()));
    let last = reaches.iter().map(|r| r.time_s).fold(0.0, f64::max);
    let refused: Vec<&RefusedItem> = rec.refused_items.iter().filter(|r| waypoints.contains(&r.seq)).collect();
    let mut detail = format!(
        "{} reaches of {} waypoints, missing {missing:?}; farthest {far:.1} m (<= {} m), {high:.1} m off altitude (<= {} m), last at {last:.1} s (<= {} s)",
        reaches.len(),
        waypoints.len(),
        w.within_m,
        w.altitude_within_m,
        w.by_s
    );
    for r in &refused {
        detail.push_str(&format!("; item {} refused at {:.1} s: {}", r.seq, r.time_s, r.reason));
    }
    CriterionResult {
        name: format!("pass[{n}].waypoints_reached"),
        passed: !waypoints.is_empty()
            && missing.is_empty()
            && refused.is_empty()
            && far <= w.within_m
            && high <= w.altitude_within_m
            && last <= w.by_s,
        detail,
    }
}

/// The criteria every flight is judged by ([`missions::scenario::ALWAYS_ON_CRITERIA`]):
/// a flight a real aircraft could not have flown does not pass. A scenario's
/// `[waive]` keeps one from failing the run, with its reason beside what was measured.
fn always_on(rec: &FlightRecord, scenario: &Scenario) -> Vec<CriterionResult> {
    let kind = |e: &FlightEvent| match e {
        FlightEvent::StallStarted { .. } => Some("stall"),
        FlightEvent::DepartureStarted { .. } => Some("departure"),
        FlightEvent::OverspeedStarted { .. } => Some("overspeed"),
        FlightEvent::HardTouchdown { .. } => Some("hard touchdown"),
        FlightEvent::TakeoffPastRunwayEnd { .. } => Some("takeoff beyond the runway's end"),
        FlightEvent::RunwayExcursion { .. } => Some("runway excursion"),
        FlightEvent::TouchdownOffRunway { .. } => Some("touchdown off the runway"),
        FlightEvent::TouchdownMisaligned { .. } => Some("misaligned touchdown"),
        _ => None,
    };
    let failure = |name: &str| {
        let mut started = rec.events.iter().filter(|e| kind(e) == Some(name));
        let first = started.next()?;
        Some(format!("{} {name}(s), the first at {:.2} s: {first}", 1 + started.count(), first.time_s()))
    };
    let (on_runway, aligned) = touchdowns_on_the_runway(&rec.events, &scenario.runway);
    let verdicts = [
        ("no_stall", failure("stall"), "never past the stall angle for longer than the dwell"),
        ("no_departure", failure("departure"), "pitch attitude and rate inside their bounds"),
        ("no_overspeed", failure("overspeed"), "equivalent airspeed below the never-exceed speed"),
        ("no_hard_landing", failure("hard touchdown"), "every touchdown within the gear's limit sink rate"),
        (
            "stays_valid",
            match &rec.ending {
                Ending::Completed | Ending::Interrupted { .. } => None,
                Ending::LeftValidity(e) => Some(format!("left the model's validity: {e}")),
            },
            "inside the model's validity throughout",
        ),
        (
            "no_refused_item",
            rec.refused_items.first().map(|r| {
                format!("{} item(s) refused, the first #{} at {:.1} s: {}", rec.refused_items.len(), r.seq, r.time_s, r.reason)
            }),
            "every mission item flown as written",
        ),
        (
            "lifts_off_within_runway",
            failure("takeoff beyond the runway's end"),
            "every takeoff lifted off before the runway's end",
        ),
        ("no_runway_excursion", failure("runway excursion"), "on the wheels only on the runway"),
        ("touchdown_on_runway", failure("touchdown off the runway"), on_runway.as_str()),
        ("touchdown_aligned", failure("misaligned touchdown"), aligned.as_str()),
    ];
    verdicts
        .into_iter()
        .map(|(name, failure, fine)| {
            let measured = failure.clone().unwrap_or_else(|| fine.to_owned());
            match scenario.waive.get(name) {
                Some(reason) => {
                    CriterionResult { name: name.to_owned(), passed: true, detail: format!("waived ({reason}); {measured}") }
                }
                None => CriterionResult { name: name.to_owned(), passed: failure.is_none(), detail: measured },
            }
        })
        .collect()
}

/// What the runway's touchdown criteria measured when they pass: the touchdowns'
/// widest offset from the centreline and span along the runway, their largest
/// heading error, against the runway's size and alignment limit.
fn touchdowns_on_the_runway(events: &[FlightEvent], size: &sim::runway::RunwaySize) -> (String, String) {
    let at: Vec<_> = events
        .iter()
        .filter_map(|e| match e {
            FlightEvent::Touchdown { runway: Some(r), .. } => Some(*r),
            _ => None,
        })
        .collect();
    if at.is_empty() {
        return ("no touchdown".into(), "no touchdown".into());
    }
    let widest = at.iter().map(|r| r.cross_m.abs()).fold(0.0, f64::max);
    let (first, last) = at.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.along_m), b.max(r.along_m)));
    let worst = at.iter().map(|r| r.heading_error_rad.to_degrees()).fold(0.0, f64::max);
    (
        format!(
            "{} touchdown(s), at most {widest:.1} m from the centreline (half-width {:.1} m), {first:.0} to {last:.0} m along (0..{:.0} m)",
            at.len(),
            0.5 * size.width_m,
            size.length_m
        ),
        format!("{} touchdown(s), at most {worst:.1} deg off the runway's heading (<= {:.1} deg)", at.len(), size.alignment_limit_deg),
    )
}

/// Summarises one flight against its scenario.
pub fn summarise(rec: &FlightRecord, scenario: &Scenario) -> ControllerSummary {
    let st = &rec.stats;
    let dev = st.deviation.difference();
    let mut times = rec.solve_times_us.clone();
    times.sort_by(f64::total_cmp);
    let simulated_s = st.simulated_s;
    let lpv_difference = st.lpv_whole_run.map(|whole| LpvDifference {
        whole_run: whole.difference(),
        window_s: st.lpv_window_s,
        before_window: st.lpv_before_window.difference(),
    });
    let criteria: Vec<CriterionResult> = scenario
        .pass
        .iter()
        .enumerate()
        .filter(|(_, c)| c.controllers.is_empty() || c.controllers.contains(&rec.controller))
        .flat_map(|(n, c)| judge(c, n, rec, scenario))
        .chain(always_on(rec, scenario))
        .collect();
    ControllerSummary {
        max_abs_dev: dev.max_abs,
        rms_dev: dev.rms,
        input_use: st.input_use(),
        constraint_violations: st.constraint_violations,
        steps_outside_alpha_fit: rec.steps_outside_fit,
        solver: SolverSummary {
            solves: rec.solves,
            failures: rec.solver_failures,
            fallbacks: rec.fallbacks,
            fast_path_share: rec.fast_path_share,
            median_us: percentile(&times, 50.0),
            p99_us: percentile(&times, 99.0),
            max_us: times.last().copied().unwrap_or(0.0),
            deadline_us: rec.sample_time_s * 1e6,
            deadline_misses: times.iter().filter(|t| **t > rec.sample_time_s * 1e6).count() as u64,
            emergency: rec.emergency,
        },
        setup_s: rec.setup_s,
        wall_s: rec.wall_s,
        realtime_factor: if rec.wall_s > 0.0 { simulated_s / rec.wall_s } else { f64::INFINITY },
        ending: match &rec.ending {
            Ending::Completed => "completed".into(),
            Ending::LeftValidity(e) => format!("left validity: {e}"),
            Ending::Interrupted { at_s } => format!("interrupted at {at_s:.1} s"),
        },
        simulated_s,
        lpv_difference,
        ground_contacts: ground_contacts(&rec.events),
        rotation: rec.rotation,
        climb_out: rec.climb_out,
        energy: EnergySummary::of(&rec.battery, rec.ground_distance_m, &rec.events),
        landings: rec.landings.clone(),
        refused_items: rec.refused_items.clone(),
        statustext: rec.notices.clone(),
        passed: criteria.iter().all(|c| c.passed) && !matches!(rec.ending, Ending::Interrupted { .. }),
        criteria,
    }
}

pub fn summary(scenario: &Scenario, records: &[FlightRecord]) -> Summary {
    let controllers: BTreeMap<String, ControllerSummary> =
        records.iter().map(|r| (r.controller.clone(), summarise(r, scenario))).collect();
    let interrupted = records.iter().any(|r| matches!(r.ending, Ending::Interrupted { .. }));
    let passed = !interrupted && controllers.values().all(|c| c.passed);
    Summary { scenario: scenario.name.clone(), passed, interrupted, controllers }
}
