//! Crosswind landings: `missions/examples/circuit-land.toml` (a runway at home
//! heading north) in a wind from the west, flown by the autopilot with the MPC.
//! The touchdown is read from the flight's timeseries.csv: its offset from the
//! runway's centreline (east of home) and its heading against the runway's.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::output::CsvStream;
use sim::Aircraft;

/// Half the runway's width until the scenario carries one, m.
const HALF_WIDTH_M: f64 = 15.0;
/// Largest heading error at touchdown, deg.
const ALIGNED_DEG: f64 = 5.0;
const KT_MPS: f64 = 1852.0 / 3600.0;

struct Touchdown {
    /// The crab on final, 10 to 30 m above the runway, deg (nose less runway heading).
    crab_deg: f64,
    offset_m: f64,
    heading_error_deg: f64,
    crosswind_warning: bool,
}

fn land_in(wind_kt: f64) -> Touchdown {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/circuit-land.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let speed = wind_kt * KT_MPS;
    let text = format!("{text}\n[wind]\nspeed_mps = {speed}\nfrom_deg = 270.0\n\n[integration]\noutput_step_s = 0.01\n");
    let sc = Scenario::from_toml_str(&text, "circuit-land-crosswind.toml").unwrap();
    let dir = std::env::temp_dir().join(format!("morphsim-crosswind-{wind_kt}-{}", std::process::id()));
    let mut csv = CsvStream::create(&dir);
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    let rec = setup.fly_into(ControllerKind::Mpc, &mut csv).unwrap();
    let file = csv.finish().unwrap();
    let table = std::fs::read_to_string(&file).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let (alt, north, east, heading) = (col("altitude_m"), col("north_m"), col("east_m"), col("heading_deg"));
    let error_deg = |row: &[f64]| (row[heading] + 180.0).rem_euclid(360.0) - 180.0;
    let mut crab_deg = 0.0;
    let runway_m = 488.0;
    let mut airborne = false;
    for line in lines {
        let row: Vec<f64> = line.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
        if row[alt] > runway_m + 5.0 {
            airborne = true;
            let on_final = row[north] < 0.0 && row[east].abs() < 50.0;
            if on_final && row[alt] > runway_m + 10.0 && row[alt] < runway_m + 30.0 {
                crab_deg = error_deg(&row);
            }
        } else if airborne && row[alt] <= runway_m + 1e-3 {
            let error = error_deg(&row);
            let warning = rec.notices.notices.iter().find(|n| n.severity == "WARNING" && n.text.starts_with("Crosswind"));
            if let Some(n) = warning {
                eprintln!("{wind_kt} kt at {:.1} s: {}", n.time_s, n.text);
            }
            let crosswind_warning = warning.is_some();
            return Touchdown { crab_deg, offset_m: row[east], heading_error_deg: error, crosswind_warning };
        }
    }
    panic!("{wind_kt} kt: no touchdown in timeseries.csv");
}

/// 12 kt across the runway, inside the aircraft's limit: no warning, and the
/// touchdown is on the runway and aligned with it (the de-crab took the crab out).
#[test]
fn a_12_kt_crosswind_landing_touches_down_aligned_on_the_centreline() {
    let t = land_in(12.0);
    eprintln!("12 kt: crab {:+.2} deg, offset {:+.2} m, heading {:+.2} deg", t.crab_deg, t.offset_m, t.heading_error_deg);
    assert!(t.crab_deg < -ALIGNED_DEG, "crabbed into the wind from the west on final: {:.2} deg", t.crab_deg);
    assert!(!t.crosswind_warning, "12 kt is inside the limit");
    assert!(t.offset_m.abs() < HALF_WIDTH_M, "{:.2} m off the centreline", t.offset_m);
    assert!(t.heading_error_deg.abs() < ALIGNED_DEG, "{:.2} deg off the runway", t.heading_error_deg);
}

/// 25 kt across, above the limit: the warning comes before the approach, the
/// touchdown is still over the runway (the guidance flies the track), and the
/// nose cannot be taken out of the crab beyond the sideslip the rudder holds: the
/// flight fails `touchdown_aligned` by name.
#[test]
fn a_25_kt_crosswind_is_warned_of_and_lands_crabbed() {
    let t = land_in(25.0);
    eprintln!("25 kt: crab {:+.2} deg, offset {:+.2} m, heading {:+.2} deg", t.crab_deg, t.offset_m, t.heading_error_deg);
    assert!(t.crosswind_warning, "25 kt is above the limit");
    assert!(t.offset_m.abs() < HALF_WIDTH_M, "{:.2} m off the centreline", t.offset_m);
    assert!(t.heading_error_deg.abs() > ALIGNED_DEG, "{:.2} deg: the crab was more than the slip", t.heading_error_deg);
}
