//! Files a run leaves behind, each written atomically (temporary file in the
//! same directory, then rename), so a reader never sees half a result.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use crate::flight::FlightRecord;

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

pub const CSV_HEADER: &str =
    "controller,time_s,xi,xi_cmd,airspeed_mps,alpha_deg,theta_deg,pitch_rate_dps,altitude_m,downrange_m,\
ref_airspeed_mps,ref_alpha_deg,ref_theta_deg,ref_pitch_rate_dps,ref_altitude_m,elevator_deg,throttle_pct,\
dist_lift_n,dist_drag_n,dist_moment_nm,solve_us,solver_status,\
lpv_airspeed_mps,lpv_alpha_deg,lpv_theta_deg,lpv_pitch_rate_dps,lpv_altitude_m";

/// The time series of every record, one row per output step, long format
/// (a `controller` column), units in the column names.
pub fn timeseries_csv(records: &[FlightRecord], step_s: f64, output_step_s: f64) -> String {
    let every = ((output_step_s / step_s).round() as usize).max(1);
    let mut out = String::with_capacity(records.iter().map(|r| r.samples.len() / every * 260).sum());
    out.push_str(CSV_HEADER);
    out.push('\n');
    for r in records {
        for (i, s) in r.samples.iter().enumerate() {
            if i % every != 0 && i + 1 != r.samples.len() {
                continue;
            }
            let st = &s.state;
            let _ = write!(
                out,
                "{},{:.3},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4},{:.2},{:.6},{:.6},{:.6},{:.6},{:.4},{:.5},{:.4},{:.3},{:.3},{:.3},{:.1},{}",
                r.controller,
                s.time_s,
                s.xi,
                s.xi_command,
                st.airspeed,
                st.alpha.to_degrees(),
                st.theta.to_degrees(),
                st.pitch_rate.to_degrees(),
                st.altitude,
                st.downrange,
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
                s.solve_us,
                s.solver_status,
            );
            match s.lpv {
                Some(l) => {
                    let _ = writeln!(
                        out,
                        ",{:.6},{:.6},{:.6},{:.6},{:.4}",
                        l[0],
                        l[1].to_degrees(),
                        l[2].to_degrees(),
                        l[3].to_degrees(),
                        l[4]
                    );
                }
                None => out.push_str(",,,,,\n"),
            }
        }
    }
    out
}
