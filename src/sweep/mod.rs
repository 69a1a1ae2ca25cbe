//! `morphsim sweep`: a grid of flights over scenario values, times a Monte
//! Carlo over the gust seed, flown in parallel; the answer to "how much
//! disturbance, how fast a morph, before it fails".
//!
//! - An axis is `KEY=START..END:STEP` (or `KEY=VALUE`): the values START,
//!   START + STEP, ... up to END (within STEP / 1e6, so 0.1 steps land on END).
//!   KEY is a dotted path into the scenario as a TOML value, with `[i]` (or a
//!   bare `.i`) indexing arrays: `disturbance[0].moment_nm`, `morph[0].end_s`,
//!   `initial.airspeed_mps`, `seed`. Several keys joined by commas share one
//!   axis (`disturbance[0].lift_n,disturbance[0].drag_n=...` scales both at once).
//!   Every number of the scenario can be swept, defaults included, because the
//!   path is applied to the parsed scenario re-serialised, before it is
//!   deserialised and validated again: a key that does not exist, or does not
//!   hold a number, is an error naming it.
//! - The grid is the cartesian product of the axes (the first axis varies
//!   slowest); each grid point is flown with `seeds` seeds (the scenario's seed,
//!   +1, ...; only gust disturbances draw on it) and each controller.
//! - Flights are independent, synchronous and deterministic, so `jobs` threads
//!   take them from a shared counter and the rows come out in grid order
//!   whatever the thread count. A flight that cannot start (no trim at a swept
//!   initial condition) is a failed row, not an error: failures are data.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use autopilot::control::ControllerKind;
use missions::{Scenario, ScenarioError};
use sim::Aircraft;

use crate::flight::{FlightSetup, Preset};
use crate::summary::{summarise, STATE_KEYS};

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("--set {spec}: {reason}")]
    Spec { spec: String, reason: String },
    #[error("--set `{key}`: {reason}")]
    Key { key: String, reason: String },
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    #[error("at {point}: {reason}")]
    Point { point: String, reason: String },
}

/// Most flights one sweep may ask for (a typo in STEP should not mean a year of flying).
pub const MAX_FLIGHTS: usize = 100_000;

mod axes;
mod plot;
pub mod shard;

use axes::point_name;
pub use axes::{grid, scenario_with, set_number, Axis};
pub use plot::write_plot;

/// One flight of the sweep: a grid point, a seed, a controller.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Index of the grid point.
    pub point: usize,
    pub seed: u64,
    pub controller: ControllerKind,
}

/// What one flight gave.
#[derive(Clone, Debug)]
pub struct Row {
    pub values: Vec<f64>,
    pub seed: u64,
    pub controller: String,
    pub passed: bool,
    /// Max |x - x_ref| per state, keyed like [`STATE_KEYS`] (NaN when the flight could not start).
    pub max_abs_dev: [f64; 5],
    pub fallbacks: u64,
    pub steps_outside_state_box: u64,
    /// `completed`, `left validity: ...` or `not flown: ...`.
    pub ending: String,
    pub failed_criteria: Vec<String>,
    /// Flying it, s of wall time (setup included).
    pub wall_s: f64,
}

/// Everything a sweep needs.
pub struct Sweep<'a> {
    pub axes: Vec<Axis>,
    /// The scenario at each grid point, seed not yet set.
    pub scenarios: Vec<Scenario>,
    pub points: Vec<Vec<f64>>,
    pub plans: Vec<Plan>,
    pub aircraft: &'a Aircraft,
    pub lpv_degree: usize,
    pub preset: Preset,
}

impl<'a> Sweep<'a> {
    /// Builds and checks every grid point's scenario before anything flies.
    pub fn new(
        base: &Scenario,
        axes: Vec<Axis>,
        seeds: u64,
        controllers: &[ControllerKind],
        aircraft: &'a Aircraft,
        lpv_degree: usize,
        preset: Preset,
    ) -> Result<Self, SweepError> {
        // Counted before the grid is built: the product of three 1000-value axes is
        // a billion points.
        let total = axes
            .iter()
            .fold(1usize, |n, a| n.saturating_mul(a.values.len()))
            .saturating_mul(usize::try_from(seeds).unwrap_or(usize::MAX))
            .saturating_mul(controllers.len());
        if total > MAX_FLIGHTS {
            return Err(SweepError::Spec { spec: "(all)".into(), reason: format!("{total} flights; at most {MAX_FLIGHTS}") });
        }
        let points = grid(&axes);
        let scenarios = points
            .iter()
            .map(|p| {
                let sets: Vec<(&str, f64)> =
                    axes.iter().zip(p).flat_map(|(a, v)| a.keys.iter().map(move |k| (k.as_str(), *v))).collect();
                let s = scenario_with(base, &sets)?;
                // A bad `controller.*` value is bad input too, not a failed flight.
                crate::flight::controller_settings(&s, preset)
                    .map_err(|e| SweepError::Point { point: point_name(&axes, p), reason: e.to_string() })?;
                Ok(s)
            })
            .collect::<Result<Vec<_>, SweepError>>()?;
        let plans = (0..points.len())
            .flat_map(|point| {
                (0..seeds).flat_map(move |k| {
                    controllers.iter().map(move |c| Plan { point, seed: base.seed.wrapping_add(k), controller: *c })
                })
            })
            .collect();
        Ok(Self { axes, scenarios, points, plans, aircraft, lpv_degree, preset })
    }

    /// Flies one plan, its output samples to `sink`.
    pub fn fly(
        &self,
        plan: &Plan,
        sink: &mut dyn crate::record::SampleSink,
    ) -> (Row, Option<(Scenario, crate::flight::FlightRecord)>) {
        let started = std::time::Instant::now();
        let mut scenario = self.scenarios[plan.point].clone();
        scenario.seed = plan.seed;
        let row = |passed, max_abs_dev, fallbacks, outside, ending, failed| Row {
            values: self.points[plan.point].clone(),
            seed: plan.seed,
            controller: plan.controller.as_str().to_owned(),
            passed,
            max_abs_dev,
            fallbacks,
            steps_outside_state_box: outside,
            ending,
            failed_criteria: failed,
            wall_s: started.elapsed().as_secs_f64(),
        };
        let flown = FlightSetup::new(&scenario, self.aircraft, self.lpv_degree, self.preset)
            .and_then(|s| s.fly_into(plan.controller, sink));
        match flown {
            Err(e) => (row(false, [f64::NAN; 5], 0, 0, format!("not flown: {e}"), vec!["flight".into()]), None),
            Ok(rec) => {
                let c = summarise(&rec, &scenario);
                let dev = STATE_KEYS.map(|(k, _)| c.max_abs_dev[k]);
                let failed = c.criteria.iter().filter(|cr| !cr.passed).map(|cr| cr.name.clone()).collect();
                let r = row(c.passed, dev, c.solver.fallbacks, c.constraint_violations, c.ending.clone(), failed);
                (r, Some((scenario, rec)))
            }
        }
    }

    /// Flies every plan on `jobs` threads; `sink(i)` takes plan i's output samples
    /// while it flies and `done` is called after each flight with its row, record
    /// and sink (for progress and per-flight files). Memory is `jobs` flights', as
    /// a flight's does not grow with its steps. Rows come back in plan order.
    pub fn run<S: crate::record::SampleSink>(
        &self,
        jobs: usize,
        sink: impl Fn(usize) -> S + Sync,
        done: impl Fn(usize, &Row, Option<&(Scenario, crate::flight::FlightRecord)>, S) + Sync,
    ) -> Vec<Row> {
        let next = AtomicUsize::new(0);
        let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; self.plans.len()]);
        std::thread::scope(|scope| {
            for _ in 0..jobs.clamp(1, self.plans.len().max(1)) {
                scope.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(plan) = self.plans.get(i) else { break };
                    let mut s = sink(i);
                    let (row, flown) = self.fly(plan, &mut s);
                    done(i, &row, flown.as_ref(), s);
                    // A poisoned lock means another worker panicked; its panic surfaces at the scope's end.
                    if let Ok(mut rows) = rows.lock() {
                        rows[i] = Some(row);
                    }
                });
            }
        });
        rows.into_inner().unwrap_or_default().into_iter().flatten().collect()
    }
}

/// A CSV field, quoted when it has to be.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

/// sweep.csv: one row per flight; a column per swept key (keys sharing an
/// axis each get theirs), then seed, controller, verdict and the worst-case
/// deviations in user units.
pub fn sweep_csv(axes: &[Axis], rows: &[Row]) -> String {
    let mut header: Vec<String> = axes.iter().flat_map(|a| a.keys.iter().map(|k| csv_field(k))).collect();
    header.extend(["seed", "controller", "passed"].map(String::from));
    header.extend(STATE_KEYS.iter().map(|(k, _)| format!("max_abs_dev_{k}")));
    header.extend(["fallbacks", "steps_outside_state_box", "ending", "failed_criteria"].map(String::from));
    let mut out = header.join(",") + "\n";
    for r in rows {
        let mut cells: Vec<String> =
            axes.iter().zip(&r.values).flat_map(|(a, v)| std::iter::repeat_n(format!("{v}"), a.keys.len())).collect();
        cells.push(r.seed.to_string());
        cells.push(csv_field(&r.controller));
        cells.push(r.passed.to_string());
        cells.extend(r.max_abs_dev.iter().map(|d| if d.is_finite() { format!("{d:.4}") } else { String::new() }));
        cells.push(r.fallbacks.to_string());
        cells.push(r.steps_outside_state_box.to_string());
        cells.push(csv_field(&r.ending));
        cells.push(csv_field(&r.failed_criteria.join(";")));
        out += &cells.join(",");
        out.push('\n');
    }
    out
}

/// The worst case over seeds of each (controller, grid point): the curve sweep.png draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Worst {
    pub controller: String,
    pub values: Vec<f64>,
    /// Max over seeds of max |dev| per state (NaN if no flight of the point flew).
    pub max_abs_dev: [f64; 5],
    /// Every seed passed.
    pub passed: bool,
}

/// Folds the rows over seeds, keeping plan order.
pub fn worst_cases(rows: &[Row]) -> Vec<Worst> {
    let mut out: Vec<Worst> = Vec::new();
    for r in rows {
        match out.iter_mut().find(|w| w.controller == r.controller && w.values == r.values) {
            Some(w) => {
                for (m, d) in w.max_abs_dev.iter_mut().zip(r.max_abs_dev) {
                    // NaN (not flown) does not hide a measured value.
                    *m = if m.is_nan() { d } else { m.max(d) };
                }
                w.passed &= r.passed;
            }
            None => out.push(Worst {
                controller: r.controller.clone(),
                values: r.values.clone(),
                max_abs_dev: r.max_abs_dev,
                passed: r.passed,
            }),
        }
    }
    out
}
