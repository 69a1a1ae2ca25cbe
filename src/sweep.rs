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

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use autopilot::control::ControllerKind;
use missions::{Scenario, ScenarioError};
use serde::Deserialize;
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

/// One swept axis: the keys it sets (all to the same value) and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub keys: Vec<String>,
    pub values: Vec<f64>,
}

/// Most flights one sweep may ask for (a typo in STEP should not mean a year of flying).
pub const MAX_FLIGHTS: usize = 100_000;

impl Axis {
    /// Parses `KEY[,KEY...]=START..END:STEP` or `KEY[,KEY...]=VALUE`.
    pub fn parse(spec: &str) -> Result<Self, SweepError> {
        let bad = |reason: &str| SweepError::Spec { spec: spec.to_owned(), reason: reason.to_owned() };
        let (keys, range) = spec.split_once('=').ok_or_else(|| bad("expected KEY=START..END:STEP"))?;
        let keys: Vec<String> = keys.split(',').map(|k| k.trim().to_owned()).collect();
        if keys.iter().any(String::is_empty) {
            return Err(bad("empty key"));
        }
        let number = |s: &str| -> Result<f64, SweepError> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(&format!("`{}` is not a finite number", s.trim())))
        };
        let values = match range.split_once("..") {
            None => vec![number(range)?],
            Some((start, rest)) => {
                let (end, step) = rest.split_once(':').ok_or_else(|| bad("a range needs a step: START..END:STEP"))?;
                let (start, end, step) = (number(start)?, number(end)?, number(step)?);
                if step <= 0.0 {
                    return Err(bad("STEP must be > 0"));
                }
                if end < start {
                    return Err(bad("END must be >= START"));
                }
                // Tolerance so that 0..1:0.1 ends on 1 despite rounding.
                let n = ((end - start) / step * (1.0 + 1e-9) + 1e-6).floor() + 1.0;
                if n > MAX_FLIGHTS as f64 {
                    return Err(bad(&format!("{n} values; at most {MAX_FLIGHTS}")));
                }
                (0..n as usize).map(|i| start + i as f64 * step).collect()
            }
        };
        Ok(Self { keys, values })
    }

    /// The axis's name in tables and plots.
    pub fn name(&self) -> String {
        self.keys.join(",")
    }
}

/// The cartesian product of the axes' values, first axis slowest.
pub fn grid(axes: &[Axis]) -> Vec<Vec<f64>> {
    let mut points = vec![Vec::new()];
    for axis in axes {
        points = points.iter().flat_map(|p| axis.values.iter().map(move |v| [&p[..], &[*v]].concat())).collect();
    }
    points
}

/// One step of a key path: a table key or an array index.
#[derive(Debug, PartialEq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn parse_path(key: &str) -> Result<Vec<Step<'_>>, SweepError> {
    let bad = |reason: String| SweepError::Key { key: key.to_owned(), reason };
    let mut steps = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if name.is_empty() && rest.is_empty() {
            return Err(bad("empty path segment".into()));
        }
        if !name.is_empty() {
            match name.parse::<usize>() {
                Ok(i) if !steps.is_empty() => steps.push(Step::Index(i)),
                _ => steps.push(Step::Key(name)),
            }
        }
        while !rest.is_empty() {
            let inner = rest.strip_prefix('[').ok_or_else(|| bad(format!("unexpected `{rest}`")))?;
            let close = inner.find(']').ok_or_else(|| bad("unclosed `[`".into()))?;
            let index = inner[..close].parse::<usize>().map_err(|_| bad(format!("`[{}]` is not an index", &inner[..close])))?;
            if steps.is_empty() {
                return Err(bad("the path starts with an index".into()));
            }
            steps.push(Step::Index(index));
            rest = &inner[close + 1..];
        }
    }
    Ok(steps)
}

/// Sets the number at `key` in `root`. The key's parent must exist; a missing
/// leaf in an existing table is added (deserialising then names it if the
/// scenario has no such field). Integers stay integers.
pub fn set_number(root: &mut toml::Value, key: &str, value: f64) -> Result<(), SweepError> {
    let bad = |reason: String| SweepError::Key { key: key.to_owned(), reason };
    let steps = parse_path(key)?;
    let (last, parents) = steps.split_last().ok_or_else(|| bad("empty key".into()))?;
    let mut node = root;
    let mut at = String::new();
    for step in parents {
        node = match (step, node) {
            (Step::Key(k), toml::Value::Table(t)) => {
                t.get_mut(*k).ok_or_else(|| bad(format!("the scenario has no `{}`", join(&at, k))))?
            }
            (Step::Index(i), toml::Value::Array(a)) => {
                let len = a.len();
                a.get_mut(*i).ok_or_else(|| bad(format!("`{at}` has {len} entries, no [{i}]")))?
            }
            (Step::Key(k), _) => return Err(bad(format!("`{at}` is not a table, so it has no `{k}`"))),
            (Step::Index(i), _) => return Err(bad(format!("`{at}` is not an array, so it has no [{i}]"))),
        };
        at = match step {
            Step::Key(k) => join(&at, k),
            Step::Index(i) => format!("{at}[{i}]"),
        };
    }
    let integral = value.fract() == 0.0 && value.abs() < 9.0e15;
    let slot = match (last, node) {
        (Step::Key(k), toml::Value::Table(t)) => t.entry((*k).to_owned()).or_insert(if integral {
            // An integer deserialises into integer and float fields alike.
            toml::Value::Integer(value as i64)
        } else {
            toml::Value::Float(value)
        }),
        (Step::Index(i), toml::Value::Array(a)) => {
            let len = a.len();
            a.get_mut(*i).ok_or_else(|| bad(format!("`{at}` has {len} entries, no [{i}]")))?
        }
        (Step::Key(k), _) => return Err(bad(format!("`{at}` is not a table, so it has no `{k}`"))),
        (Step::Index(i), _) => return Err(bad(format!("`{at}` is not an array, so it has no [{i}]"))),
    };
    *slot = match slot {
        toml::Value::Float(_) => toml::Value::Float(value),
        toml::Value::Integer(_) if integral => toml::Value::Integer(value as i64),
        toml::Value::Integer(_) => return Err(bad(format!("holds an integer, and {value} is not one"))),
        other => return Err(bad(format!("holds a {}, not a number", other.type_str()))),
    };
    Ok(())
}

fn join(at: &str, key: &str) -> String {
    if at.is_empty() {
        key.to_owned()
    } else {
        format!("{at}.{key}")
    }
}

/// `base` with each `(key, value)` set, deserialised and validated again.
pub fn scenario_with(base: &Scenario, sets: &[(&str, f64)]) -> Result<Scenario, SweepError> {
    let shown = || sets.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join(", ");
    let point_err = |reason: String| SweepError::Point { point: shown(), reason };
    let mut value = toml::Value::try_from(base).map_err(|e| point_err(format!("cannot represent the scenario: {e}")))?;
    for (key, v) in sets {
        set_number(&mut value, key, *v)?;
    }
    let mut s = Scenario::deserialize(value).map_err(|e| point_err(e.to_string()))?;
    // The mission read from a file is not part of the TOML value.
    s.mission.clone_from(&base.mission);
    s.validate().map_err(|(key, reason)| point_err(format!("`{key}` {reason}")))?;
    Ok(s)
}

fn point_name(axes: &[Axis], values: &[f64]) -> String {
    axes.iter().zip(values).map(|(a, v)| format!("{} = {v}", a.name())).collect::<Vec<_>>().join(", ")
}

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
        let points = grid(&axes);
        let total = points.len().saturating_mul(seeds as usize).saturating_mul(controllers.len());
        if total > MAX_FLIGHTS {
            return Err(SweepError::Spec { spec: "(all)".into(), reason: format!("{total} flights; at most {MAX_FLIGHTS}") });
        }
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

    /// Flies one plan.
    pub fn fly(&self, plan: &Plan) -> (Row, Option<(Scenario, crate::flight::FlightRecord)>) {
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
        let flown = FlightSetup::new(&scenario, self.aircraft, self.lpv_degree, self.preset).and_then(|s| s.fly(plan.controller));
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

    /// Flies every plan on `jobs` threads; `done` is called after each flight
    /// with its row and record (for progress and per-flight files). Rows come
    /// back in plan order.
    pub fn run(
        &self,
        jobs: usize,
        done: impl Fn(usize, &Row, Option<&(Scenario, crate::flight::FlightRecord)>) + Sync,
    ) -> Vec<Row> {
        let next = AtomicUsize::new(0);
        let rows: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; self.plans.len()]);
        std::thread::scope(|scope| {
            for _ in 0..jobs.clamp(1, self.plans.len().max(1)) {
                scope.spawn(|| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(plan) = self.plans.get(i) else { break };
                    let (row, flown) = self.fly(plan);
                    done(i, &row, flown.as_ref());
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

/// Writes sweep.png: the worst-case |dV|, |dh| and |d| of every other state the
/// scenario's `max_abs_dev` bounds, against the first axis, a line per
/// controller and per combination of the other axes' values; a failed point is
/// a cross, a passed one a dot; the bound, where there is one, dashed.
pub fn write_plot(
    path: &Path,
    title: &str,
    base: &Scenario,
    axes: &[Axis],
    rows: &[Row],
) -> Result<(), Box<dyn std::error::Error>> {
    use crate::plots::{legend, mesh, padded_range, render, FONT, PALETTE};
    use plotters::prelude::*;

    let worst = worst_cases(rows);
    let x_name = axes.first().map(Axis::name).unwrap_or_default();
    // A curve per (controller, values of the other axes): colour by controller and
    // dash pattern by the other values when both vary, else colour by whichever does.
    let mut controllers: Vec<&str> = Vec::new();
    let mut combos: Vec<&[f64]> = Vec::new();
    let mut curves: Vec<(String, usize, usize, Vec<&Worst>)> = Vec::new();
    for w in &worst {
        let others = w.values.get(1..).unwrap_or(&[]);
        let c = controllers.iter().position(|c| *c == w.controller).unwrap_or_else(|| {
            controllers.push(&w.controller);
            controllers.len() - 1
        });
        let k = combos.iter().position(|o| *o == others).unwrap_or_else(|| {
            combos.push(others);
            combos.len() - 1
        });
        match curves.iter_mut().find(|(_, ci, ki, _)| (*ci, *ki) == (c, k)) {
            Some((_, _, _, points)) => points.push(w),
            None => {
                let named: Vec<String> = axes.iter().skip(1).zip(others).map(|(a, v)| format!("{} = {v}", a.name())).collect();
                let label =
                    if named.is_empty() { w.controller.clone() } else { format!("{}, {}", w.controller, named.join(", ")) };
                curves.push((label, c, k, vec![w]));
            }
        }
    }
    let by_controller = controllers.len() > 1;
    const DASHES: [(u32, u32); 4] = [(0, 0), (10, 5), (3, 4), (16, 4)];
    let bound = |key: &str| {
        base.pass
            .iter()
            .filter_map(|p| p.max_abs_dev)
            .find_map(|b| b.entries().into_iter().find(|(k, _)| *k == key).and_then(|(_, v)| v))
    };
    const LABELS: [&str; 5] = [
        "worst-case |V - V_ref| (m/s)",
        "worst-case |alpha - alpha_ref| (deg)",
        "worst-case |theta - theta_ref| (deg)",
        "worst-case |q - q_ref| (deg/s)",
        "worst-case |h - h_ref| (m)",
    ];
    let panels: Vec<(usize, &str, &str)> = STATE_KEYS
        .iter()
        .enumerate()
        .filter(|(i, (key, _))| *i == 0 || *i == 4 || bound(key).is_some())
        .map(|(i, (key, _))| (i, LABELS[i], *key))
        .collect();
    render(path, (1100, 60 + 420 * panels.len() as u32), |root| {
        let root = root.titled(title, (FONT, 24))?;
        let x_of = |w: &Worst| w.values.first().copied().unwrap_or(0.0);
        let (x_lo, x_hi) = padded_range(worst.iter().map(x_of));
        for ((state, y_label, key), area) in panels.iter().zip(root.split_evenly((panels.len(), 1))) {
            let b = bound(key);
            let (_, y_hi) = padded_range(worst.iter().map(|w| w.max_abs_dev[*state]).chain(b).chain([0.0]));
            let mut chart = ChartBuilder::on(&area)
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(x_lo..x_hi, 0.0..y_hi)?;
            mesh(&mut chart, &x_name, y_label)?;
            if let Some(b) = b {
                chart
                    .draw_series(DashedLineSeries::new(vec![(x_lo, b), (x_hi, b)], 8, 5, BLACK.stroke_width(1)))?
                    .label(format!("pass bound {b}"))
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
            }
            for (label, c, k, points) in &curves {
                let (color_index, dash) = if by_controller { (*c, DASHES[k % DASHES.len()]) } else { (*k, DASHES[0]) };
                let color = PALETTE[color_index % PALETTE.len()];
                let style = color.stroke_width(2);
                let pts: Vec<(f64, f64)> =
                    points.iter().map(|w| (x_of(w), w.max_abs_dev[*state])).filter(|(_, y)| y.is_finite()).collect();
                let series = if dash.0 == 0 {
                    chart.draw_series(LineSeries::new(pts, style))?
                } else {
                    chart.draw_series(DashedLineSeries::new(pts, dash.0, dash.1, style))?
                };
                series.label(label.as_str()).legend(move |(x, y)| {
                    let end = if dash.0 == 0 { 18 } else { dash.0 as i32 };
                    PathElement::new(vec![(x, y), (x + end, y)], style)
                });
                let at = |w: &&&Worst| (x_of(w), w.max_abs_dev[*state]);
                let measured = || points.iter().filter(|w| w.max_abs_dev[*state].is_finite());
                chart.draw_series(measured().filter(|w| w.passed).map(|w| Circle::new(at(&w), 4, color.filled())))?;
                chart.draw_series(measured().filter(|w| !w.passed).map(|w| Cross::new(at(&w), 6, color.stroke_width(3))))?;
            }
            legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
        // How to read the marks, once, under the title.
        root.draw(&Text::new("dot: every seed passed; cross: a criterion failed", (80, 2), (FONT, 14)))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_ranges_values_and_shared_keys() {
        let a = Axis::parse("disturbance[0].lift_n=100..200:50").unwrap();
        assert_eq!(a.keys, ["disturbance[0].lift_n"]);
        assert_eq!(a.values, [100.0, 150.0, 200.0]);
        let tenths = Axis::parse("x=0..1:0.1").unwrap();
        assert_eq!(tenths.values.len(), 11, "rounding does not lose the end");
        assert_eq!(Axis::parse("seed=3").unwrap().values, [3.0]);
        let shared = Axis::parse("a.b,c[1]=1..2:1").unwrap();
        assert_eq!(shared.keys, ["a.b", "c[1]"]);
        for bad in ["x", "x=1..2", "x=2..1:1", "x=1..2:0", "x=a..2:1", "=1", "x=nan"] {
            assert!(Axis::parse(bad).is_err(), "{bad} should be refused");
        }
    }

    #[test]
    fn the_grid_is_the_cartesian_product() {
        let axes = [
            Axis { keys: vec!["a".into()], values: vec![1.0, 2.0] },
            Axis { keys: vec!["b".into()], values: vec![10.0, 20.0, 30.0] },
        ];
        let g = grid(&axes);
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], [1.0, 10.0]);
        assert_eq!(g[2], [1.0, 30.0]);
        assert_eq!(g[5], [2.0, 30.0]);
    }

    #[test]
    fn keys_set_numbers_and_bad_keys_are_named() {
        let mut v: toml::Value = toml::from_str("seed = 1\n[initial]\nxi = 0.0\n[[morph]]\nend_s = 40.0\n").unwrap();
        set_number(&mut v, "initial.xi", 0.5).unwrap();
        set_number(&mut v, "morph[0].end_s", 30.0).unwrap();
        set_number(&mut v, "morph.0.end_s", 31.0).unwrap();
        set_number(&mut v, "seed", 7.0).unwrap();
        assert_eq!(v["initial"]["xi"].as_float(), Some(0.5));
        assert_eq!(v["morph"][0]["end_s"].as_float(), Some(31.0));
        assert_eq!(v["seed"].as_integer(), Some(7));
        for (key, says) in [
            ("morph[3].end_s", "`morph` has 1 entries, no [3]"),
            ("nope.x", "no `nope`"),
            ("seed", "not one"),
            ("initial.xi[0]", "not an array"),
            ("morph[x].end_s", "not an index"),
        ] {
            let value = if key == "seed" { 1.5 } else { 1.0 };
            let err = set_number(&mut v, key, value).unwrap_err().to_string();
            assert!(err.contains(key) && err.contains(says), "{key}: {err}");
        }
    }
}
