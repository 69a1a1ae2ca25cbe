//! `sweep` and `sweep merge`: grids of flights, sharded or not, into sweep.csv and sweep.png.

use crate::*;

pub(crate) fn merge_cmd(m: &MergeCli) -> Result<ExitCode> {
    use morphsim::sweep::shard::{merge, ShardFile};
    let shards = m.dirs.iter().map(|d| Ok((d.clone(), ShardFile::read(d)?))).collect::<Result<Vec<_>>>()?;
    let merged = merge(shards)?;
    let base: missions::Scenario = toml::from_str(&merged.scenario_toml).context("the scenario recorded in the shards")?;
    let passed = merged.rows.iter().filter(|r| r.passed).count();
    let (csv_path, png_path) = write_sweep_outputs(&m.out, &base, merged.seeds, &merged.axes, &merged.rows)?;
    say!("merged {} shards: {} flights, {passed} passed, {} failed", m.dirs.len(), merged.rows.len(), merged.rows.len() - passed);
    say!("wrote {} and {}", csv_path.display(), png_path.display());
    Ok(ExitCode::SUCCESS)
}

/// Writes sweep.csv and sweep.png into `out`; their paths.
pub(crate) fn write_sweep_outputs(
    out: &Path,
    base: &missions::Scenario,
    seeds: u64,
    axes: &[morphsim::sweep::Axis],
    rows: &[morphsim::sweep::Row],
) -> Result<(PathBuf, PathBuf)> {
    use morphsim::sweep::{sweep_csv, write_plot};
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let csv_path = out.join("sweep.csv");
    write_atomic(&csv_path, sweep_csv(axes, rows).as_bytes()).with_context(|| format!("writing {}", csv_path.display()))?;
    let png_path = out.join("sweep.png");
    let title = format!("{}: worst case over {seeds} seed(s)", base.name);
    write_plot(&png_path, &title, base, axes, rows).map_err(|e| anyhow::anyhow!("writing {}: {e}", png_path.display()))?;
    Ok((csv_path, png_path))
}

pub(crate) struct SweepOpts {
    pub(crate) shard: Option<morphsim::sweep::shard::ShardSpec>,
    pub(crate) seeds: u64,
    pub(crate) jobs: Option<usize>,
    pub(crate) controller: Option<String>,
    pub(crate) out: PathBuf,
    pub(crate) per_flight: bool,
    pub(crate) lpv_degree: usize,
    pub(crate) preset: Preset,
}

pub(crate) fn sweep_cmd(path: &Path, sets: &[String], o: &SweepOpts, aircraft: &Aircraft) -> Result<ExitCode> {
    use morphsim::sweep::{Axis, Sweep};
    let base = missions::Scenario::from_file(path)?;
    anyhow::ensure!(o.seeds >= 1, "--seeds must be at least 1");
    let kinds = controller_kinds(o.controller.as_deref(), &base)?;
    let axes = sets.iter().map(|s| Axis::parse(s)).collect::<Result<Vec<_>, _>>()?;
    let mut sweep = Sweep::new(&base, axes, o.seeds, &kinds, aircraft, o.lpv_degree, o.preset)
        .with_context(|| format!("scenario {}", path.display()))?;
    let has_gust = base.disturbance.iter().any(|d| {
        matches!(d, sim::disturbance::DisturbanceSpec::Gust { .. } | sim::disturbance::DisturbanceSpec::Turbulence { .. })
    });
    if o.seeds > 1 && !has_gust {
        morphsim::logging::eprint_line(&format!(
            "note: {} has no gust disturbance, so its {} seeds fly alike",
            path.display(),
            o.seeds
        ));
    }
    std::fs::create_dir_all(&o.out).with_context(|| format!("creating {}", o.out.display()))?;
    let total = sweep.plans.len();
    // The plan numbers this run flies (all, or one shard's slice).
    let numbers: Vec<usize> = (0..total).filter(|&i| o.shard.is_none_or(|s| s.holds(i, total, kinds.len()))).collect();
    if let Some(s) = o.shard {
        let plans = std::mem::take(&mut sweep.plans);
        sweep.plans = plans.into_iter().enumerate().filter(|(i, _)| s.holds(*i, total, kinds.len())).map(|(_, p)| p).collect();
    }
    let jobs = o.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let bar = indicatif::ProgressBar::new(sweep.plans.len() as u64).with_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} flights, {msg}, eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message("0 failed");
    let failures = std::sync::atomic::AtomicUsize::new(0);
    let failed_writes = std::sync::Mutex::new(Vec::<String>::new());
    let started = std::time::Instant::now();
    let flight_dir = |i: usize| o.out.join("flights").join(format!("{:04}", numbers[i]));
    let csv = |i: usize| o.per_flight.then(|| CsvStream::create(&flight_dir(i)));
    let rows = sweep.run(jobs, csv, |i, row, flown, csv| {
        match (csv, flown) {
            (Some(csv), Some((scenario, record))) => {
                if let Err(e) = write_run(&flight_dir(i), scenario, std::slice::from_ref(record), csv) {
                    if let Ok(mut f) = failed_writes.lock() {
                        f.push(e.to_string());
                    }
                }
            }
            (Some(csv), None) => {
                // Not flown: its row says why, and it leaves no directory.
                drop(csv);
                let _ = std::fs::remove_dir(flight_dir(i));
            }
            (None, _) => {}
        }
        if !row.passed {
            let n = failures.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            bar.set_message(format!("{n} failed"));
        }
        bar.inc(1);
    });
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(e) = failed_writes.into_inner().unwrap_or_default().first() {
        anyhow::bail!("per-flight files: {e}");
    }
    let passed = rows.iter().filter(|r| r.passed).count();
    let flights_per_s = rows.len() as f64 / wall_s.max(1e-9);
    say!(
        "{} flights in {wall_s:.2} s ({flights_per_s:.2} flights/s, {jobs} jobs): {passed} passed, {} failed",
        rows.len(),
        rows.len() - passed
    );
    let timing = serde_json::json!({
        "flights": rows.len(), "wall_s": wall_s, "flights_per_s": flights_per_s, "jobs": jobs,
        "shard": o.shard.map(|s| format!("{}/{}", s.index, s.count)),
    });
    let timing_path = o.out.join("sweep-timing.json");
    write_atomic(&timing_path, (timing.to_string() + "\n").as_bytes())
        .with_context(|| format!("writing {}", timing_path.display()))?;
    match o.shard {
        None => {
            let (csv_path, png_path) = write_sweep_outputs(&o.out, &base, o.seeds, &sweep.axes, &rows)?;
            say!("wrote {} and {}", csv_path.display(), png_path.display());
        }
        Some(shard) => {
            use morphsim::sweep::shard::{sweep_id, Identity, RowRecord, ShardFile};
            let scenario_toml = toml::to_string(&base).context("the scenario as TOML")?;
            let aircraft_toml = toml::to_string(aircraft).context("the aircraft as TOML")?;
            let axes: Vec<(Vec<String>, Vec<f64>)> = sweep.axes.iter().map(|a| (a.keys.clone(), a.values.clone())).collect();
            let controllers: Vec<String> = kinds.iter().map(|k| k.as_str().to_owned()).collect();
            let scenario_and_aircraft = format!("{scenario_toml}\n# aircraft\n{aircraft_toml}");
            let id = sweep_id(&Identity {
                version: env!("CARGO_PKG_VERSION"),
                scenario_toml: &scenario_and_aircraft,
                axes: &axes,
                seeds: o.seeds,
                controllers: &controllers,
                lpv_degree: o.lpv_degree,
                preset: &format!("{:?}", o.preset),
            });
            let file = ShardFile {
                sweep_id: id,
                shard,
                plans: total,
                controllers: kinds.len(),
                scenario_toml,
                seeds: o.seeds,
                axes,
                rows: rows.iter().map(RowRecord::from).collect(),
            };
            let written = file.write(&o.out)?;
            say!("wrote {} (shard {}/{} of {total} flights)", written.display(), shard.index, shard.count);
        }
    }
    Ok(ExitCode::SUCCESS)
}
