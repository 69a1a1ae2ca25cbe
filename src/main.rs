//! `morphsim`: the command line. Thin: parses arguments, loads files, calls
//! the libraries and prints. Exit codes: 0 success, 1 a pass criterion
//! failed, 2 bad input or an error.

mod serve;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use serde::Serialize;
use serde_json::json;

use autopilot::control::ControllerKind;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::output::{write_atomic, write_run, CsvStream, RunOutputs};
use morphsim::summary::STATE_KEYS;
use sim::lpv::{modes, LpvModel};
use sim::{paper, Aircraft};

/// Writes a line to stdout. A closed pipe (`morphsim ... | head`) is the
/// reader's choice, not an error: the write is dropped instead of panicking.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// [`say!`] without the newline.
macro_rules! say_inline {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

#[derive(Parser)]
#[command(name = "morphsim", version, about = "Autopilot simulator for a morphing (variable-span) aircraft")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly the vehicle and serve it over MAVLink (UDP) to ground stations and APIs.
    Serve(serve::ServeArgs),
    /// Level trim at xi = 0, 0.1, ..., 1 beside the paper's curves (eq. 9-10).
    Trim {
        /// Altitude, m.
        #[arg(long, default_value_t = paper::TRIM_ALTITUDE_M)]
        altitude: f64,
        /// True airspeed, m/s.
        #[arg(long, default_value_t = paper::TRIM_AIRSPEED_MPS)]
        airspeed: f64,
        #[command(flatten)]
        aircraft: AircraftArg,
        /// One JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// The LPV model A(xi) = A0 + A1 xi, B(xi): matrices, fit residual, ZOH discretisation, modes.
    Lpv {
        /// Sample time of the discretisation, s.
        #[arg(long, default_value_t = 1.0)]
        sample_time: f64,
        /// Polynomial degree of the fit in xi (1 is the paper's affine model).
        #[arg(long, default_value_t = 1)]
        degree: usize,
        #[arg(long, default_value_t = paper::TRIM_ALTITUDE_M)]
        altitude: f64,
        #[arg(long, default_value_t = paper::TRIM_AIRSPEED_MPS)]
        airspeed: f64,
        #[command(flatten)]
        aircraft: AircraftArg,
        #[arg(long)]
        json: bool,
    },
    /// Fly a scenario headless; writes timeseries.csv, summary.json, junit.xml and plots to --out.
    Fly {
        /// Scenario file (TOML), or a mission file (`.plan`, `QGC WPL 110`) flown in a default scenario.
        scenario: PathBuf,
        /// Controller to fly (open-loop, mpc, rmpc, tube, lqr, or all); default: the scenario's list.
        #[arg(long)]
        controller: Option<String>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        #[command(flatten)]
        model: ModelArgs,
        /// Print summary.json to stdout as well.
        #[arg(long)]
        json: bool,
    },
    /// Fly a grid (and Monte Carlo over the gust seed) of a scenario in parallel; writes sweep.csv and sweep.png.
    /// `morphsim sweep merge DIR... [--out DIR]` merges the shard directories of `--shard K/N` runs.
    Sweep {
        /// Scenario file (TOML), or a mission file flown in a default scenario.
        scenario: PathBuf,
        /// KEY[,KEY...]=START..END:STEP or KEY=VALUE; KEY a dotted path into the scenario, e.g.
        /// `disturbance[0].moment_nm` or `morph[0].end_s`. Repeat for a grid (cartesian product).
        #[arg(long = "set", value_name = "KEY=START..END:STEP", required = true)]
        sets: Vec<String>,
        /// Seeds per grid point: the scenario's seed, +1, ... (gust disturbances draw on it).
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// Flights at once (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Controller to fly (mpc, rmpc, tube, lqr, open-loop, or all); default: the scenario's list.
        #[arg(long)]
        controller: Option<String>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Also write each flight's fly outputs (CSV, summary, junit, plots) to DIR/flights/NNNN/.
        #[arg(long)]
        per_flight: bool,
        /// Fly only the K-th (0-based) of N interleaved slices of the flights and write
        /// DIR/shard.json; `morphsim sweep merge DIR...` writes sweep.csv and sweep.png of all N.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        #[command(flatten)]
        model: ModelArgs,
    },
    /// The level-flight envelope: airspeed range of steady flight against xi and altitude.
    Envelope {
        /// Altitudes to tabulate, m (comma-separated).
        #[arg(long, value_delimiter = ',', default_values_t = [1000.0, 3000.0, 5000.0, 7000.0, 8000.0])]
        altitudes: Vec<f64>,
        #[command(flatten)]
        aircraft: AircraftArg,
        #[arg(long)]
        json: bool,
    },
    /// Load benchmark: N ground stations against `serve` (streams, commands); prints JSON.
    BenchLoad(morphsim::bench::LoadArgs),
    /// The vehicle's parameters (autopilot and SIM_): name, type, default, range, unit, meaning.
    Params {
        /// A Markdown table (what docs/commands-and-parameters.md embeds).
        #[arg(long)]
        markdown: bool,
    },
    /// Regenerate the default aircraft from its calibration basis (prints TOML).
    Calibrate {
        /// Write to this file instead of stdout (e.g. sim/aircraft/default.toml).
        #[arg(long)]
        write: Option<PathBuf>,
    },
}

/// What a headless flight is built from, besides the scenario.
#[derive(clap::Args)]
struct ModelArgs {
    /// Polynomial degree of the LPV fit in xi.
    #[arg(long, default_value_t = morphsim::flight::DEFAULT_LPV_DEGREE)]
    lpv_degree: usize,
    /// Controller settings to start from (the scenario's [controller] table overrides them).
    #[arg(long, value_enum, default_value_t = Preset::Default)]
    preset: Preset,
    #[command(flatten)]
    aircraft: AircraftArg,
}

#[derive(clap::Args)]
struct AircraftArg {
    /// Aircraft definition (TOML); default: the embedded calibrated aircraft.
    #[arg(long = "aircraft", value_name = "FILE")]
    path: Option<PathBuf>,
}

impl AircraftArg {
    fn load(&self) -> Result<Aircraft> {
        Ok(match &self.path {
            Some(p) => Aircraft::from_file(p)?,
            None => Aircraft::default_aircraft(),
        })
    }
}

fn main() -> ExitCode {
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    let result = if args.get(1).is_some_and(|a| a == "sweep") && args.get(2).is_some_and(|a| a == "merge") {
        let merge = MergeCli::parse_from(args.iter().skip(2));
        morphsim::logging::init(morphsim::logging::LogOptions::default());
        merge_cmd(&merge)
    } else {
        let cli = Cli::parse_from(args);
        morphsim::logging::init(match &cli.command {
            Command::Serve(serve) => serve.log_options(),
            _ => morphsim::logging::LogOptions::default(),
        });
        run(cli)
    };
    let code = match result {
        Ok(code) => code,
        Err(e) => {
            morphsim::logging::eprint_line(&format!("error: {}", error_chain(&e)));
            ExitCode::from(2)
        }
    };
    // The last lines reach a stderr that is read; one nobody reads does not hold the exit.
    morphsim::logging::drain(LOG_DRAIN);
    code
}

/// How long the exit waits for queued log lines to be written.
const LOG_DRAIN: std::time::Duration = std::time::Duration::from_secs(1);

/// The error and its causes, each said once: library errors already name their
/// source in their message, so a cause that the text so far contains is skipped.
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !text.contains(&cause) {
            text.push_str(": ");
            text.push_str(&cause);
        }
    }
    text
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Serve(args) => serve::run(args).map(|()| ExitCode::SUCCESS),
        Command::BenchLoad(args) => {
            let report = morphsim::bench::run(&args)?;
            say!("{}", serde_json::to_string_pretty(&report)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Trim { altitude, airspeed, aircraft, json } => trim_cmd(&aircraft.load()?, altitude, airspeed, json),
        Command::Lpv { sample_time, degree, altitude, airspeed, aircraft, json } => {
            lpv_cmd(&aircraft.load()?, sample_time, degree, altitude, airspeed, json)
        }
        Command::Fly { scenario, controller, out, model, json } => {
            fly_cmd(&scenario, controller.as_deref(), &out, model.lpv_degree, model.preset, &model.aircraft.load()?, json)
        }
        Command::Sweep { scenario, sets, seeds, jobs, controller, out, per_flight, shard, model } => {
            let shard = shard.map(|s| morphsim::sweep::shard::ShardSpec::parse(&s)).transpose()?;
            let opts =
                SweepOpts { seeds, jobs, controller, out, per_flight, shard, lpv_degree: model.lpv_degree, preset: model.preset };
            sweep_cmd(&scenario, &sets, &opts, &model.aircraft.load()?)
        }
        Command::Envelope { altitudes, aircraft, json } => envelope_cmd(&aircraft.load()?, &altitudes, json),
        Command::Params { markdown } => {
            let table = morphsim::sim_params::markdown_table();
            if markdown {
                say_inline!("{table}");
            } else {
                for line in table.lines().skip(2) {
                    let cells: Vec<&str> = line.trim_matches('|').split(" | ").map(|c| c.trim().trim_matches('`')).collect();
                    say!("{}", cells.join("\t"));
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Calibrate { write } => {
            let text = sim::calibration::default_aircraft_toml();
            match write {
                Some(p) => write_atomic(&p, text.as_bytes()).with_context(|| format!("writing {}", p.display()))?,
                None => say_inline!("{text}"),
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

#[derive(Serialize)]
struct TrimPoint {
    xi: f64,
    alpha_deg: f64,
    theta_deg: f64,
    elevator_deg: f64,
    throttle_pct: f64,
    lift_coefficient: f64,
    paper_alpha_deg: f64,
    paper_elevator_deg: f64,
    paper_throttle_pct: f64,
}

fn trim_cmd(aircraft: &Aircraft, altitude: f64, airspeed: f64, json: bool) -> Result<ExitCode> {
    let mut points = Vec::new();
    for xi in paper::xi_grid() {
        let t = sim::trim(aircraft, airspeed, altitude, xi, 0.0).with_context(|| format!("trim at xi = {xi}"))?;
        points.push(TrimPoint {
            xi,
            alpha_deg: t.state.alpha.to_degrees(),
            theta_deg: t.state.theta.to_degrees(),
            elevator_deg: t.controls.elevator.to_degrees(),
            throttle_pct: 100.0 * t.controls.throttle,
            lift_coefficient: t.lift_coefficient,
            paper_alpha_deg: paper::alpha_e().eval(xi).to_degrees(),
            paper_elevator_deg: paper::elevator_e().eval(xi).to_degrees(),
            paper_throttle_pct: paper::throttle_e_pct().eval(xi),
        });
    }
    if json {
        say!("{}", serde_json::to_string_pretty(&json!({"altitude_m": altitude, "airspeed_mps": airspeed, "points": points}))?);
        return Ok(ExitCode::SUCCESS);
    }
    let paper_point = altitude == paper::TRIM_ALTITUDE_M && airspeed == paper::TRIM_AIRSPEED_MPS;
    say!("Level trim at {altitude} m, {airspeed} m/s ({})", aircraft.name);
    if !paper_point {
        say!("(the paper's curves hold at 5000 m, 40 m/s only; shown for reference)");
    }
    say!(
        "{:>4} {:>9} {:>9} {:>11} {:>11} {:>6} | {:>9} {:>11} {:>11} | {:>7} {:>7} {:>7}",
        "xi",
        "alpha_deg",
        "theta_deg",
        "elevator_deg",
        "throttle_pct",
        "C_L",
        "paper_a",
        "paper_de",
        "paper_dt",
        "err_a",
        "err_de",
        "err_dt"
    );
    for p in &points {
        say!(
            "{:>4.1} {:>9.3} {:>9.3} {:>12.3} {:>12.2} {:>6.3} | {:>9.3} {:>11.3} {:>11.2} | {:>7.3} {:>7.3} {:>7.3}",
            p.xi,
            p.alpha_deg,
            p.theta_deg,
            p.elevator_deg,
            p.throttle_pct,
            p.lift_coefficient,
            p.paper_alpha_deg,
            p.paper_elevator_deg,
            p.paper_throttle_pct,
            p.alpha_deg - p.paper_alpha_deg,
            p.elevator_deg - p.paper_elevator_deg,
            p.throttle_pct - p.paper_throttle_pct
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn envelope_cmd(aircraft: &Aircraft, altitudes: &[f64], json: bool) -> Result<ExitCode> {
    let xis = [0.0, 0.25, 0.5, 0.75, 1.0];
    let mut table = Vec::new();
    for &h in altitudes {
        for &xi in &xis {
            let r = sim::envelope::speed_range(aircraft, h, xi, 0.0);
            table.push((h, xi, r));
        }
    }
    if json {
        let points: Vec<_> = table
            .iter()
            .map(|(h, xi, r)| match r {
                Ok(r) => {
                    json!({"altitude_m": h, "xi": xi, "min_airspeed_mps": r.min_airspeed, "max_airspeed_mps": r.max_airspeed})
                }
                Err(e) => json!({"altitude_m": h, "xi": xi, "error": e.to_string()}),
            })
            .collect();
        say!("{}", serde_json::to_string_pretty(&json!({"points": points}))?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("Level-flight airspeed range, m/s (min from stall or alpha limit, max from thrust or alpha limit)");
    say_inline!("{:>10}", "altitude_m");
    for xi in xis {
        say_inline!(" | {:>15}", format!("xi = {xi}"));
    }
    say!("");
    for row in table.chunks(xis.len()) {
        say_inline!("{:>10}", row[0].0);
        for (_, _, r) in row {
            match r {
                Ok(r) => say_inline!(" | {:>6.1} .. {:>5.1}", r.min_airspeed, r.max_airspeed),
                Err(_) => say_inline!(" | {:>15}", "no trim"),
            }
        }
        say!("");
    }
    Ok(ExitCode::SUCCESS)
}

fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|r| (0..C).map(|c| m[(r, c)]).collect()).collect()
}

fn print_matrix<const R: usize, const C: usize>(name: &str, m: &nalgebra::SMatrix<f64, R, C>) {
    say!("{name} =");
    for r in 0..R {
        let row: Vec<String> = (0..C).map(|c| format!("{:>12.5e}", m[(r, c)])).collect();
        say!("  [{}]", row.join(" "));
    }
}

fn lpv_cmd(aircraft: &Aircraft, ts: f64, degree: usize, altitude: f64, airspeed: f64, json: bool) -> Result<ExitCode> {
    anyhow::ensure!(ts.is_finite() && ts > 0.0 && ts <= 10.0, "--sample-time must be in (0, 10] s, got {ts}");
    let fit = LpvModel::fit(aircraft, airspeed, altitude, degree)?;
    let m = &fit.model;
    let grid = paper::xi_grid();
    if json {
        let coeff = |k: usize| json!({"a": rows(&m.a[k]), "b": rows(&m.b[k]), "e": rows(&m.e[k])});
        let discrete: Vec<_> = grid
            .iter()
            .map(|&xi| {
                let d = m.discretise(xi, ts);
                json!({"xi": xi, "ad": rows(&d.ad), "bd": rows(&d.bd), "ed": rows(&d.ed)})
            })
            .collect();
        let mode_list: Vec<_> = fit
            .jacobians
            .iter()
            .zip(grid)
            .map(|(j, xi)| {
                let ms: Vec<_> = modes(&j.a)
                    .iter()
                    .map(|md| {
                        json!({"name": md.name, "re": md.eigenvalue.re, "im": md.eigenvalue.im,
                        "natural_frequency_rad_s": md.natural_frequency, "damping_ratio": md.damping_ratio})
                    })
                    .collect();
                json!({"xi": xi, "modes": ms})
            })
            .collect();
        let out = json!({
            "altitude_m": altitude, "airspeed_mps": airspeed, "degree": degree, "sample_time_s": ts,
            "state": ["airspeed_mps", "alpha_rad", "theta_rad", "pitch_rate_rad_s", "altitude_m"],
            "input": ["elevator_rad", "throttle_fraction"],
            "disturbance": ["lift_n", "drag_n", "moment_nm"],
            "continuous": (0..=degree).map(coeff).collect::<Vec<_>>(),
            "discrete": discrete,
            "residual": {"max_relative_a": fit.residual.max_relative_a, "max_relative_b": fit.residual.max_relative_b,
                "points": fit.residual.points.iter().map(|p| json!({"xi": p.0, "relative_a": p.1, "relative_b": p.2})).collect::<Vec<_>>()},
            "modes": mode_list,
        });
        say!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }
    say!("LPV model at {altitude} m, {airspeed} m/s, degree {degree} in xi; x = [V m/s, alpha rad, theta rad, q rad/s, h m], u = [elevator rad, throttle 0..1]");
    for k in 0..=degree {
        print_matrix(&format!("A{k}"), &m.a[k]);
        print_matrix(&format!("B{k}"), &m.b[k]);
    }
    say!(
        "fit residual ||A_fit - A||_F / ||A||_F: max {:.3e}; for B: max {:.3e}",
        fit.residual.max_relative_a,
        fit.residual.max_relative_b
    );
    for xi in [0.0, 1.0] {
        let d = m.discretise(xi, ts);
        print_matrix(&format!("Ad(xi = {xi}, Ts = {ts} s)"), &d.ad);
        print_matrix(&format!("Bd(xi = {xi}, Ts = {ts} s)"), &d.bd);
    }
    say!("modes of the Jacobian at each trim point (rad/s):");
    for (j, xi) in fit.jacobians.iter().zip(grid) {
        let text: Vec<String> = modes(&j.a)
            .iter()
            .map(|md| {
                if md.eigenvalue.im > 0.0 {
                    format!(
                        "{} {:.3}±{:.3}i (wn {:.3}, zeta {:.3})",
                        md.name, md.eigenvalue.re, md.eigenvalue.im, md.natural_frequency, md.damping_ratio
                    )
                } else {
                    format!("{} {:.3e}", md.name, md.eigenvalue.re)
                }
            })
            .collect();
        say!("  xi {xi:.1}: {}", text.join("; "));
    }
    Ok(ExitCode::SUCCESS)
}

/// The controllers `--controller` names, else the scenario's list.
fn controller_kinds(controller: Option<&str>, scenario: &missions::Scenario) -> Result<Vec<ControllerKind>> {
    Ok(match controller {
        Some("all") => ControllerKind::ALL.to_vec(),
        Some(c) => vec![c.parse()?],
        None => scenario.controllers.iter().map(|c| c.parse()).collect::<Result<_, _>>()?,
    })
}

/// `morphsim sweep merge`: the shard directories of one sharded sweep.
#[derive(Parser)]
#[command(name = "morphsim sweep merge", about = "Merge the shard directories of `morphsim sweep --shard K/N` runs")]
struct MergeCli {
    /// The N shard directories (each holding shard.json), in any order.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Output directory for sweep.csv and sweep.png (created if missing).
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

fn merge_cmd(m: &MergeCli) -> Result<ExitCode> {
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
fn write_sweep_outputs(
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

struct SweepOpts {
    shard: Option<morphsim::sweep::shard::ShardSpec>,
    seeds: u64,
    jobs: Option<usize>,
    controller: Option<String>,
    out: PathBuf,
    per_flight: bool,
    lpv_degree: usize,
    preset: Preset,
}

fn sweep_cmd(path: &Path, sets: &[String], o: &SweepOpts, aircraft: &Aircraft) -> Result<ExitCode> {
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

fn fly_cmd(
    path: &Path,
    controller: Option<&str>,
    out: &Path,
    lpv_degree: usize,
    preset: Preset,
    aircraft: &Aircraft,
    json: bool,
) -> Result<ExitCode> {
    let scenario = missions::Scenario::from_file(path)?;
    let kinds = controller_kinds(controller, &scenario)?;
    let setup =
        FlightSetup::new(&scenario, aircraft, lpv_degree, preset).with_context(|| format!("scenario {}", path.display()))?;
    // A controller that refuses these settings (a typed build error with its
    // reason) is not flown; the others are, and the run fails.
    let mut records = Vec::with_capacity(kinds.len());
    let mut not_built = Vec::new();
    // The CSV and a DataFlash log per controller (`flight-<controller>.BIN`).
    let mut sinks = (CsvStream::create(out), morphsim::dataflash::FlightLogSink::new(out));
    // From here a signal ends the flight and the files below are still written.
    morphsim::interrupt::install().context("listening for SIGINT, SIGTERM and SIGHUP")?;
    for k in &kinds {
        if morphsim::interrupt::requested() {
            break;
        }
        match setup.fly_into(*k, &mut sinks) {
            Ok(r) => records.push(r),
            Err(morphsim::flight::FlightError::Controller(e)) => not_built.push(format!("{k}: not flown, cannot be built: {e}")),
            Err(e) => return Err(e.into()),
        }
    }
    anyhow::ensure!(!records.is_empty(), "no controller could be built: {}", not_built.join("; "));
    let (csv, logs) = sinks;
    let logs = logs.finish()?;
    let RunOutputs { summary, summary_json: text, mut files } = write_run(out, &scenario, &records, csv)?;
    files.extend(logs.into_iter().map(|l| l.path));
    let passed = summary.passed && not_built.is_empty();
    if json {
        say!("{text}");
        for line in &not_built {
            morphsim::logging::eprint_line(line);
        }
    } else {
        say!("scenario {}: {}", scenario.name, if passed { "PASSED" } else { "FAILED" });
        for line in &not_built {
            say!("  {line}");
        }
        for (name, c) in &summary.controllers {
            let devs: Vec<String> = STATE_KEYS.iter().map(|(k, _)| format!("{k} {:.3}", c.max_abs_dev[k])).collect();
            say!("  {name:<10} {} | max |dev|: {}", if c.passed { "pass" } else { "FAIL" }, devs.join(", "));
            for cr in c.criteria.iter().filter(|cr| !cr.passed) {
                say!("      failed {}: {}", cr.name, cr.detail);
            }
        }
        let names: Vec<String> = files.iter().filter_map(|p| p.file_name()).map(|n| n.to_string_lossy().into_owned()).collect();
        say!("wrote {} in {}", names.join(", "), out.display());
    }
    if summary.interrupted {
        morphsim::logging::eprint_line("interrupted: the flight so far is written, marked interrupted");
        return Ok(ExitCode::from(morphsim::interrupt::EXIT_INTERRUPTED));
    }
    Ok(if passed { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
