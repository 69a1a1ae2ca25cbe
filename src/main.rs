//! `morphsim`: the command line. Thin: parses arguments, loads files, calls
//! the libraries and prints. Exit codes: 0 success, 1 a pass criterion
//! failed, 2 bad input or an error.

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

mod cli {
    pub(crate) mod fly;
    pub(crate) mod model;
    pub(crate) mod sweep;
}
mod serve;

use cli::fly::fly_cmd;
use cli::model::{envelope_cmd, lpv_cmd, trim_cmd};
use cli::sweep::{merge_cmd, sweep_cmd, SweepOpts};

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
