//! Files a run leaves behind, each written atomically (temporary file in the
//! same directory, then rename), so a reader never sees half a result.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use missions::Scenario;

use crate::flight::{FlightRecord, Sample};
use crate::summary::{self, Summary};

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("writing {path}: {source}")]
    Write { path: String, source: std::io::Error },
    #[error("summary.json: {0}")]
    Json(#[from] serde_json::Error),
    #[error("writing plots in {dir}: {reason}")]
    Plot { dir: String, reason: String },
}

/// What a run left behind.
pub struct RunOutputs {
    pub summary: Summary,
    /// summary.json as written.
    pub summary_json: String,
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
}

/// Writes a run's files into `dir`: `csv` (streamed during the flights) is
/// completed, then summary.json, junit.xml and the plots are written.
pub fn write_run(dir: &Path, scenario: &Scenario, records: &[FlightRecord], csv: CsvStream) -> Result<RunOutputs, OutputError> {
    let io_err = |path: &Path| {
        let path = path.display().to_string();
        move |source| OutputError::Write { path, source }
    };
    let mut files = vec![csv.finish()?];
    let summary = summary::summary(scenario, records);
    let summary_json = serde_json::to_string_pretty(&summary)?;
    for (name, bytes) in
        [("summary.json", summary_json.clone().into_bytes()), ("junit.xml", crate::junit::junit_xml(&summary).into_bytes())]
    {
        let path = dir.join(name);
        write_atomic(&path, &bytes).map_err(io_err(&path))?;
        files.push(path);
    }
    let plots = crate::plots::write_plots(dir, scenario, records)
        .map_err(|e| OutputError::Plot { dir: dir.display().to_string(), reason: e.to_string() })?;
    files.extend(plots);
    Ok(RunOutputs { summary, summary_json, files })
}

/// The temporary file beside `path` that [`write_atomic`] and [`CsvStream`] rename.
fn temporary(path: &Path) -> PathBuf {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    dir.join(format!(".{name}.tmp-{}", std::process::id()))
}

/// `timeseries.csv` written while the flights run, one row per output step, into a
/// temporary file that [`CsvStream::finish`] renames: a reader never sees half of
/// it, and a flight of any length holds none of it in memory. The first write
/// error stops the writing and is reported at the finish.
pub struct CsvStream {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
    error: Option<std::io::Error>,
    controller: String,
    ltp: sim::lateral::LocalTangentPlane,
    renamed: bool,
}

impl CsvStream {
    /// Starts `dir`/timeseries.csv (`dir` created if missing) with its header.
    pub fn create(dir: &Path) -> Self {
        let path = dir.join("timeseries.csv");
        let tmp = temporary(&path);
        let opened = std::fs::create_dir_all(dir).and_then(|()| {
            let mut out = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
            writeln!(out, "{CSV_HEADER}")?;
            Ok(out)
        });
        let (out, error) = match opened {
            Ok(out) => (Some(out), None),
            Err(e) => (None, Some(e)),
        };
        let ltp = autopilot::vehicle::Home::default().tangent_plane();
        Self { path, tmp, out, error, controller: String::new(), ltp, renamed: false }
    }

    /// Flushes, syncs and renames the file into place; on any error the temporary
    /// file is removed (a full disk leaves nothing behind).
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        let finished = match (self.error.take(), self.out.take()) {
            (Some(e), _) => Err(e),
            (None, Some(out)) => out
                .into_inner()
                .map_err(|e| e.into_error())
                .and_then(|f| f.sync_all())
                .and_then(|()| std::fs::rename(&self.tmp, &self.path)),
            (None, None) => Err(std::io::Error::other("not opened")),
        };
        match finished {
            Ok(()) => {
                self.renamed = true;
                Ok(std::mem::take(&mut self.path))
            }
            Err(source) => Err(OutputError::Write { path: self.path.display().to_string(), source }),
        }
    }
}

/// A run that fails before its outputs are written leaves no temporary file.
impl Drop for CsvStream {
    fn drop(&mut self) {
        if !self.renamed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl crate::record::SampleSink for CsvStream {
    fn begin(&mut self, controller: &str, home: &autopilot::vehicle::Home) {
        controller.clone_into(&mut self.controller);
        self.ltp = home.tangent_plane();
    }

    fn sample(&mut self, s: &Sample) {
        let Some(out) = &mut self.out else { return };
        if let Err(e) = write_row(out, &self.controller, &self.ltp, s) {
            self.error = Some(e);
            self.out = None;
        }
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temporary(path);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        // A full disk must not leave the temporary file behind.
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Whether a file can be written at `path` later (`--summary`, written at stop):
/// creates and removes a probe file in its directory, so that a bad path is found
/// at the start rather than after the whole run.
pub fn check_writable(path: &Path) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if path.is_dir() {
        return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"));
    }
    let probe =
        dir.join(format!(".{}.probe-{}", path.file_name().map(|n| n.to_string_lossy()).unwrap_or_default(), std::process::id()));
    std::fs::File::create(&probe)?;
    std::fs::remove_file(&probe)
}

pub const CSV_HEADER: &str =
    "controller,time_s,xi,xi_cmd,airspeed_mps,alpha_deg,theta_deg,pitch_rate_dps,altitude_m,downrange_m,\
north_m,east_m,lat_deg,lon_deg,heading_deg,bank_deg,\
ref_airspeed_mps,ref_alpha_deg,ref_theta_deg,ref_pitch_rate_dps,ref_altitude_m,elevator_deg,throttle_pct,\
dist_lift_n,dist_drag_n,dist_moment_nm,wing_alpha_deg,aero_airspeed_mps,solve_us,solver_status,\
lpv_airspeed_mps,lpv_alpha_deg,lpv_theta_deg,lpv_pitch_rate_dps,lpv_altitude_m,\
gyro_x_dps,gyro_y_dps,gyro_z_dps,accel_x_mps2,accel_y_mps2,accel_z_mps2,sideslip_deg,morph_tgt,morph_reason,aileron_deg,rudder_deg,bank_demand_deg";

/// One row of timeseries.csv (long format: a `controller` column; units in the
/// column names).
fn write_row(
    out: &mut impl std::io::Write,
    controller: &str,
    ltp: &sim::lateral::LocalTangentPlane,
    s: &Sample,
) -> std::io::Result<()> {
    let st = &s.state;
    let (lat, lon) = ltp.to_geodetic(st.north, st.east);
    // Heading as a compass reads it, 0..360 deg.
    let heading_deg = st.heading.to_degrees().rem_euclid(360.0);
    write!(
        out,
        // 1e-7 deg of latitude is 1 cm, MAVLink's own resolution.
        "{},{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4},{:.2},{:.2},{:.2},{:.7},{:.7},{:.3},{:.3},{:.6},{:.6},{:.6},{:.6},{:.4},{:.5},{:.4},{:.3},{:.3},{:.3},{:.6},{:.6},{:.1},{}",
        controller,
        s.time_s,
        s.xi,
        s.xi_command,
        st.airspeed,
        st.alpha.to_degrees(),
        st.theta.to_degrees(),
        st.pitch_rate.to_degrees(),
        st.altitude,
        st.downrange,
        st.north,
        st.east,
        lat,
        lon,
        heading_deg,
        st.bank.to_degrees(),
        s.reference[0],
        s.reference[1].to_degrees(),
        s.reference[2].to_degrees(),
        s.reference[3].to_degrees(),
        s.reference[4],
        s.elevator.to_degrees(),
        100.0 * s.throttle,
        s.disturbance.lift,
        s.disturbance.drag,
        s.disturbance.pitch_moment,
        s.wing_alpha.to_degrees(),
        s.aero_airspeed_mps,
        s.solve_us,
        s.solver_status,
    )?;
    match s.lpv {
        Some(l) => {
            write!(out, ",{:.6},{:.6},{:.6},{:.6},{:.4}", l[0], l[1].to_degrees(), l[2].to_degrees(), l[3].to_degrees(), l[4])?
        }
        None => write!(out, ",,,,,")?,
    }
    let (g, a) = (s.imu.gyro_radps, s.imu.accel_mps2);
    write!(
        out,
        ",{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
        g[0].to_degrees(),
        g[1].to_degrees(),
        g[2].to_degrees(),
        a[0],
        a[1],
        a[2],
        s.sideslip.to_degrees()
    )?;
    // The reason's code ([`autopilot::vehicle::MorphReason::ALL`]'s order).
    write!(out, ",{:.6},{}", s.morph.target_xi, s.morph.reason.code())?;
    writeln!(
        out,
        ",{:.4},{:.4},{:.4}",
        s.surfaces.aileron.to_degrees(),
        s.surfaces.rudder.to_degrees(),
        s.bank_demand.to_degrees()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A write that fails after its temporary file exists leaves no temporary file.
    #[test]
    fn a_failed_atomic_write_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("morphsim-output-{}", std::process::id()));
        let target = dir.join("summary.json");
        std::fs::create_dir_all(target.join("occupied")).unwrap();
        assert!(write_atomic(&target, b"{}").is_err());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
        assert_eq!(left, [std::ffi::OsString::from("summary.json")], "temporary files left: {left:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
