//! `fly`: one scenario, each of its controllers, headless, into the run's outputs and a verdict.

use crate::*;

pub(crate) fn fly_cmd(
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
