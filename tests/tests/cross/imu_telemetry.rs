//! The inertial sensors in timeseries.csv, judged against the physics of the
//! flight they measured: `missions/examples/climb-and-loiter.toml` (straight legs
//! and a 500 m loiter on the long wing), flown by the autopilot with the MPC.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::output::CsvStream;
use sim::atmosphere::G0;
use sim::Aircraft;

/// In steady flight the accelerometer reads the load factor: 1 g straight and
/// level, 1 / cos(bank) in a level coordinated turn, with next to nothing sideways
/// (the ball centred) and no sideslip; the gyros read the turn's rates,
/// r = psi' cos(bank) cos(theta) with psi' the heading's rate the track shows.
#[test]
fn the_imu_in_timeseries_reads_the_turns_it_flew() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/climb-and-loiter.toml");
    let sc = Scenario::from_file(&path).unwrap();
    let dir = std::env::temp_dir().join(format!("morphsim-imu-{}", std::process::id()));
    let mut csv = CsvStream::create(&dir);
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    setup.fly_into(ControllerKind::Mpc, &mut csv).unwrap();
    let table = std::fs::read_to_string(csv.finish().unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect()).collect();
    let (t, bank, theta, heading) = (col("time_s"), col("bank_deg"), col("theta_deg"), col("heading_deg"));
    let (gz, ax, ay, az, beta) =
        (col("gyro_z_dps"), col("accel_x_mps2"), col("accel_y_mps2"), col("accel_z_mps2"), col("sideslip_deg"));
    let (mut turning, mut straight) = (0, 0);
    for w in rows.windows(3) {
        let (before, now, after) = (&w[0], &w[1], &w[2]);
        let steady_bank = (after[bank] - before[bank]).abs() < 0.05;
        let steady_pitch = (after[theta] - before[theta]).abs() < 0.05;
        if !(steady_bank && steady_pitch) {
            continue;
        }
        let n = (now[ax].powi(2) + now[ay].powi(2) + now[az].powi(2)).sqrt() / G0;
        let phi = now[bank].to_radians();
        // The yaw damper and rudder mix coordinate the turn, not perfectly: the long
        // wing's steady turns keep a couple of degrees of sideslip (measured 2.4 deg at
        // 45 deg of bank), the side force it makes under 3 % of the load.
        assert!(now[ay].abs() < 0.03 * G0 * n, "t {}: side force {} m/s^2", now[t], now[ay]);
        assert!(now[beta].abs() < 3.0, "t {}: sideslip {} deg", now[t], now[beta]);
        if phi.abs() > 10f64.to_radians() {
            turning += 1;
            // A level turn's 1 / cos(phi), to what the controller holds the path in the
            // turn (it climbs or sinks a little: the load factor is a few % off).
            assert!((n * phi.cos() - 1.0).abs() < 0.06, "t {}: load factor {n:.3} at {:.1} deg of bank", now[t], now[bank]);
            let psi_dot = ((after[heading] - before[heading] + 540.0).rem_euclid(360.0) - 180.0) / (after[t] - before[t]);
            let expected = psi_dot * phi.cos() * now[theta].to_radians().cos();
            assert!(
                (now[gz] - expected).abs() < 0.02 * psi_dot.abs() + 0.01,
                "t {}: yaw rate {} vs {expected} deg/s",
                now[t],
                now[gz]
            );
        } else if phi.abs() < 0.5f64.to_radians() {
            straight += 1;
            assert!((n - 1.0).abs() < 0.03, "t {}: load factor {n:.3} wings level", now[t]);
        }
    }
    assert!(turning > 100 && straight > 100, "the flight had steady turns ({turning} rows) and straight legs ({straight})");
}
