//! Sharded sweeps: `--shard K/N` flies the plans [`shard_of`] deals to shard K
//! and writes `shard.json`; `sweep merge DIR...` puts N such files back in plan
//! order and writes the sweep.csv and sweep.png of the unsharded run (the CSV
//! byte for byte: rows are deterministic and their numbers survive JSON exactly).
//!
//! The plans are dealt controller by controller: a controller's flights cost
//! alike and controllers do not (an RMPC or tube flight several times an LQR
//! one), so each shard gets an equal share (to one flight) of every
//! controller's flights, and the shards' loads differ by at most one flight per
//! controller whatever the grid, the seeds and N.
//!
//! Each shard records the sweep it belongs to: a SHA-256 over the morphsim
//! version, the scenario (as TOML), the axes, the seeds, the controllers, the
//! LPV degree and the settings preset. The merge refuses shards of different
//! sweeps, of different shard counts, and a set that misses or repeats a shard.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::{Axis, Row};

/// File a shard writes into its output directory.
pub const SHARD_FILE: &str = "shard.json";

#[derive(Debug, thiserror::Error)]
pub enum ShardError {
    #[error("--shard {spec}: {reason}")]
    Spec { spec: String, reason: String },
    #[error("{path}: {reason}")]
    File { path: PathBuf, reason: String },
    #[error("{0}")]
    Mismatch(String),
}

/// The K-th (0-based) of N shards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardSpec {
    pub index: usize,
    pub count: usize,
}

impl ShardSpec {
    /// Parses `K/N` with 0 <= K < N: a batch engine's 0-based index
    /// (`$SLURM_ARRAY_TASK_ID`, `$JOB_COMPLETION_INDEX`, a matrix entry) and the count.
    pub fn parse(spec: &str) -> Result<Self, ShardError> {
        let bad = |reason: &str| ShardError::Spec { spec: spec.to_owned(), reason: reason.to_owned() };
        let (k, n) = spec.split_once('/').ok_or_else(|| bad("expected K/N, e.g. 0/4"))?;
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad(&format!("`{}` is not a whole number", s.trim())));
        let (index, count) = (number(k)?, number(n)?);
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index >= count {
            return Err(bad("K counts from 0 and must be below N"));
        }
        Ok(Self { index, count })
    }

    /// Whether plan `i` of `plans`, of `controllers` per grid point and seed, belongs to this shard.
    pub fn holds(&self, i: usize, plans: usize, controllers: usize) -> bool {
        shard_of(i, plans, controllers, self.count) == self.index
    }
}

/// The shard (of `count`) that flies plan `i` of `plans`, where the plans run
/// over the grid points and seeds with the `controllers` varying fastest: in
/// controller-major order (every flight of the first controller, then of the
/// second...), the flights are dealt to the shards in turn, so each shard gets
/// every controller's share to one flight, and the extra flights of one
/// controller continue the turn where the previous controller's stopped.
pub fn shard_of(i: usize, plans: usize, controllers: usize, count: usize) -> usize {
    let c = controllers.max(1);
    if plans % c != 0 {
        return i % count;
    }
    let groups = plans / c;
    ((i % c) * groups + i / c) % count
}

/// What identifies a sweep, hashed into [`sweep_id`].
#[derive(Serialize)]
pub struct Identity<'a> {
    pub version: &'a str,
    pub scenario_toml: &'a str,
    pub axes: &'a [(Vec<String>, Vec<f64>)],
    pub seeds: u64,
    pub controllers: &'a [String],
    pub lpv_degree: usize,
    pub preset: &'a str,
}

/// Hex SHA-256 of the identity's JSON.
pub fn sweep_id(identity: &Identity<'_>) -> String {
    let json = serde_json::to_vec(identity).unwrap_or_default();
    Sha256::digest(&json).iter().map(|b| format!("{b:02x}")).collect()
}

/// A [`Row`] as JSON holds it (NaN, a flight that did not start, as null).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RowRecord {
    pub values: Vec<f64>,
    pub seed: u64,
    pub controller: String,
    pub passed: bool,
    pub max_abs_dev: [Option<f64>; 5],
    pub fallbacks: u64,
    pub steps_outside_state_box: u64,
    pub ending: String,
    pub failed_criteria: Vec<String>,
    pub wall_s: f64,
}

impl From<&Row> for RowRecord {
    fn from(r: &Row) -> Self {
        Self {
            values: r.values.clone(),
            seed: r.seed,
            controller: r.controller.clone(),
            passed: r.passed,
            max_abs_dev: r.max_abs_dev.map(|d| d.is_finite().then_some(d)),
            fallbacks: r.fallbacks,
            steps_outside_state_box: r.steps_outside_state_box,
            ending: r.ending.clone(),
            failed_criteria: r.failed_criteria.clone(),
            wall_s: r.wall_s,
        }
    }
}

impl From<RowRecord> for Row {
    fn from(r: RowRecord) -> Self {
        Self {
            values: r.values,
            seed: r.seed,
            controller: r.controller,
            passed: r.passed,
            max_abs_dev: r.max_abs_dev.map(|d| d.unwrap_or(f64::NAN)),
            fallbacks: r.fallbacks,
            steps_outside_state_box: r.steps_outside_state_box,
            ending: r.ending,
            failed_criteria: r.failed_criteria,
            wall_s: r.wall_s,
        }
    }
}

/// One shard's output: what the merge needs to write the unsharded files.
#[derive(Debug, Serialize, Deserialize)]
pub struct ShardFile {
    pub sweep_id: String,
    pub shard: ShardSpec,
    /// Flights in the whole sweep.
    pub plans: usize,
    /// Controllers per grid point and seed (how [`shard_of`] deals the plans).
    pub controllers: usize,
    /// The scenario as TOML (sweep.png takes its bounds and name from it).
    pub scenario_toml: String,
    pub seeds: u64,
    pub axes: Vec<(Vec<String>, Vec<f64>)>,
    /// This shard's rows, in plan order.
    pub rows: Vec<RowRecord>,
}

impl ShardFile {
    pub fn write(&self, dir: &Path) -> Result<PathBuf, ShardError> {
        let path = dir.join(SHARD_FILE);
        let text =
            serde_json::to_string_pretty(self).map_err(|e| ShardError::File { path: path.clone(), reason: e.to_string() })?;
        std::fs::write(&path, text + "\n").map_err(|e| ShardError::File { path: path.clone(), reason: e.to_string() })?;
        Ok(path)
    }

    pub fn read(dir: &Path) -> Result<Self, ShardError> {
        let path = dir.join(SHARD_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| ShardError::File { path: path.clone(), reason: e.to_string() })?;
        serde_json::from_str(&text).map_err(|e| ShardError::File { path, reason: format!("not a sweep shard: {e}") })
    }
}

/// A merged sweep: the axes, the scenario TOML, the seeds and every row in plan order.
pub struct Merged {
    pub axes: Vec<Axis>,
    pub scenario_toml: String,
    pub seeds: u64,
    pub rows: Vec<Row>,
}

/// Checks that `shards` (with the directory each came from) are the N shards
/// of one sweep, each once, and interleaves their rows back into plan order.
pub fn merge(shards: Vec<(PathBuf, ShardFile)>) -> Result<Merged, ShardError> {
    let Some((first_dir, first)) = shards.first() else {
        return Err(ShardError::Mismatch("no shard directories given".into()));
    };
    let (id, count, plans, controllers) = (first.sweep_id.clone(), first.shard.count, first.plans, first.controllers);
    for (dir, s) in &shards {
        if s.sweep_id != id {
            return Err(ShardError::Mismatch(format!(
                "{} is a shard of sweep {}, {} of sweep {}: not the same scenario, axes, seeds, controllers or version",
                first_dir.display(),
                &id[..12],
                dir.display(),
                &s.sweep_id[..s.sweep_id.len().min(12)]
            )));
        }
        if s.shard.count != count || s.plans != plans || s.controllers != controllers {
            return Err(ShardError::Mismatch(format!(
                "{} is a shard of {} ({} flights), {} of {} ({} flights)",
                first_dir.display(),
                count,
                plans,
                dir.display(),
                s.shard.count,
                s.plans
            )));
        }
    }
    let mut slots: Vec<Option<&(PathBuf, ShardFile)>> = vec![None; count];
    let mut repeated = Vec::new();
    for entry in &shards {
        let k = entry.1.shard.index;
        match slots.get_mut(k) {
            Some(Some(seen)) => {
                repeated.push(format!("shard {k}/{count} in both {} and {}", seen.0.display(), entry.0.display()))
            }
            Some(slot) => *slot = Some(entry),
            None => return Err(ShardError::Mismatch(format!("{}: shard {k} of {count}", entry.0.display()))),
        }
    }
    let missing: Vec<String> = (0..count).filter(|&k| slots[k].is_none()).map(|k| format!("{k}/{count}")).collect();
    if !repeated.is_empty() || !missing.is_empty() {
        let mut why = Vec::new();
        if !missing.is_empty() {
            why.push(format!("missing shard(s) {}", missing.join(", ")));
        }
        if !repeated.is_empty() {
            why.push(format!("duplicated: {}", repeated.join("; ")));
        }
        return Err(ShardError::Mismatch(why.join("; ")));
    }
    let mut rows = Vec::with_capacity(plans);
    let mut taken = vec![0usize; count];
    for i in 0..plans {
        let k = shard_of(i, plans, controllers, count);
        let (dir, s) = slots[k].ok_or_else(|| ShardError::Mismatch(format!("shard {k} missing")))?;
        let row = s.rows.get(taken[k]).ok_or_else(|| ShardError::File {
            path: dir.join(SHARD_FILE),
            reason: format!("{} rows, fewer than shard {k}/{count} of {plans} flights has", s.rows.len()),
        })?;
        taken[k] += 1;
        rows.push(Row::from(row.clone()));
    }
    for (dir, s) in slots.iter().flatten() {
        let expected = taken[s.shard.index];
        if s.rows.len() != expected {
            return Err(ShardError::File {
                path: dir.join(SHARD_FILE),
                reason: format!("{} rows, shard {}/{count} of {plans} flights has {expected}", s.rows.len(), s.shard.index),
            });
        }
    }
    let axes = first.axes.iter().map(|(keys, values)| Axis { keys: keys.clone(), values: values.clone() }).collect();
    Ok(Merged { axes, scenario_toml: first.scenario_toml.clone(), seeds: first.seeds, rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs_parse_and_slice_the_plans() {
        let s = ShardSpec::parse("1/3").unwrap();
        assert_eq!((s.index, s.count), (1, 3));
        assert_eq!((0..7).filter(|&i| s.holds(i, 7, 1)).collect::<Vec<_>>(), [1, 4]);
        for bad in ["3/3", "1", "a/3", "0/0", "-1/2"] {
            assert!(ShardSpec::parse(bad).is_err(), "{bad}");
        }
    }

    /// The documented sweep (105 grid points, 4 controllers) over 8 shards: every
    /// shard flies 13 or 14 flights of every controller, and every plan exactly once.
    #[test]
    fn every_shard_gets_its_share_of_every_controller() {
        let (plans, controllers, count) = (105 * 4, 4, 8);
        let mut seen = vec![0; plans];
        for k in 0..count {
            let spec = ShardSpec { index: k, count };
            for c in 0..controllers {
                let n = (0..plans).filter(|&i| i % controllers == c && spec.holds(i, plans, controllers)).count();
                assert!((13..=14).contains(&n), "shard {k}: {n} flights of controller {c}");
            }
            (0..plans).filter(|&i| spec.holds(i, plans, controllers)).for_each(|i| seen[i] += 1);
        }
        assert!(seen.iter().all(|&n| n == 1));
    }
}
