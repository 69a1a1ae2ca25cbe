//! The engine quits at 10 s on the short wing at the paper's point (40 m/s,
//! 5000 m, xi = 0, 1.036 x the 1 g stall speed): `missions/faults/throttle-loss*.toml`, flown by
//! every controller that flies a mission (MPC, RMPC, tube, LQR; open loop has no
//! feedback to protect). Measured after 10 s, on the plant's truth:
//!
//! - alpha never above `sim::stall::stall_alpha` at the current xi;
//! - the lift coefficient flown never above C_Lmax, i.e. the airspeed never below
//!   the stall speed at the load factor flown, V_s,1g sqrt(n);
//! - the airspeed never below the 1 g stall speed V_s,1g at the current xi and
//!   altitude from the fault on, bare controllers (whose reference stays the
//!   scenario's level trim at 40 m/s) and AUTO alike: the limiter protects the
//!   airspeed it will have ([`autopilot::pilot::protection::energy::AIRSPEED_LEAD_S`] ahead);
//! - in AUTO, energy height h + V^2 / (2 g) lost over 20..90 s at the mean sink
//!   rate of the zero-thrust glide at the airspeed, altitude, shape and bank flown
//!   (the autopilot morphs to the long wing and turns home), within 15 %, and the reference altitude
//!   never frozen for more than 2 s while the aircraft sinks;
//! - with `STALL_PREVENTION = 0` the same bare flight takes alpha above the stall
//!   angle (the LQR and the tube MPC: to about 48 deg).

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{Ending, FlightRecord, FlightSetup, Preset};
use sim::atmosphere::G0;
use sim::Aircraft;

const KINDS: [ControllerKind; 4] = [ControllerKind::Mpc, ControllerKind::Rmpc, ControllerKind::Tube, ControllerKind::Lqr];
const FAULT_S: f64 = 10.0;

fn fly(name: &str, kind: ControllerKind) -> FlightRecord {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/faults").join(format!("{name}.toml"));
    let mut sc = Scenario::from_file(&path).unwrap();
    // Every integration step in the record: the measures below are maxima and runs.
    sc.integration.output_step_s = sc.integration.step_s;
    let aircraft = Aircraft::default_aircraft();
    let rec = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap().fly(kind).unwrap();
    assert!(matches!(rec.ending, Ending::Completed), "{name} {kind}: {:?}", rec.ending);
    // The verdict: the always-on no_stall fails exactly when the protection is off.
    let verdict = morphsim::summary::summary(&sc, std::slice::from_ref(&rec));
    let no_stall = verdict.controllers[kind.as_str()].criteria.iter().find(|c| c.name == "no_stall").unwrap();
    assert_eq!(no_stall.passed, !name.ends_with("-unprotected"), "{name} {kind}: {}", no_stall.detail);
    rec
}

#[derive(Debug)]
struct Measured {
    /// Largest alpha - stall angle, deg.
    alpha_over_stall_deg: f64,
    /// Largest C_L / C_Lmax.
    cl_ratio: f64,
    /// Smallest V / V_s,1g over 10..20 s and from 20 s.
    speed_ratio_pushover: f64,
    speed_ratio_glide: f64,
    /// Energy-height loss rate over 20..90 s and the glide's sink at the mean airspeed, m/s.
    sink_mps: f64,
    glide_sink_mps: f64,
    /// Longest the reference altitude stayed put while the aircraft sank faster than 1 m/s, s.
    frozen_s: f64,
}

fn measure(rec: &FlightRecord) -> Measured {
    let a = Aircraft::default_aircraft();
    let mut m = Measured {
        alpha_over_stall_deg: f64::NEG_INFINITY,
        cl_ratio: 0.0,
        speed_ratio_pushover: f64::INFINITY,
        speed_ratio_glide: f64::INFINITY,
        sink_mps: 0.0,
        glide_sink_mps: 0.0,
        frozen_s: 0.0,
    };
    let (mut run, mut last_ref, mut last_h) = (0.0, f64::NAN, f64::NAN);
    let dt = rec.samples[1].time_s - rec.samples[0].time_s;
    let energy = |s: &morphsim::flight::Sample| s.state.altitude + s.state.airspeed.powi(2) / (2.0 * G0);
    let (mut e0, mut e1, mut sink_sum, mut n) = (None, None, 0.0, 0.0);
    for s in rec.samples.iter().filter(|s| s.time_s >= FAULT_S) {
        let x = &s.state;
        m.alpha_over_stall_deg = m.alpha_over_stall_deg.max((x.alpha - sim::stall::stall_alpha(&a, s.xi)).to_degrees());
        let cl = sim::dynamics::coefficients(&a, s.xi, x.airspeed, x.alpha, x.pitch_rate, s.elevator).lift;
        m.cl_ratio = m.cl_ratio.max(cl / a.aero.cl_max);
        let ratio = x.airspeed / sim::stall::stall_speed_1g(&a, x.altitude, s.xi);
        if s.time_s < 20.0 {
            m.speed_ratio_pushover = m.speed_ratio_pushover.min(ratio);
        } else {
            m.speed_ratio_glide = m.speed_ratio_glide.min(ratio);
        }
        if (20.0..=90.0).contains(&s.time_s) {
            e0.get_or_insert((s.time_s, energy(s)));
            e1 = Some((s.time_s, energy(s)));
            // The zero-thrust glide at the airspeed, altitude, shape and bank flown (NaN below its stall speed).
            let glide = sim::glide::trim_at_throttle(&a, x.airspeed, x.altitude, s.xi, x.bank, 0.0);
            sink_sum += glide.map_or(f64::NAN, |t| -x.airspeed * t.flight_path_angle.sin());
            n += 1.0;
        }
        let ref_h = s.reference[sim::dynamics::idx::ALTITUDE];
        let sinking = (last_h - x.altitude) / dt > 1.0;
        run = if ref_h == last_ref && sinking { run + dt } else { 0.0 };
        m.frozen_s = f64::max(m.frozen_s, run);
        (last_ref, last_h) = (ref_h, x.altitude);
    }
    let ((t0, e0), (t1, e1)) = (e0.unwrap(), e1.unwrap());
    m.sink_mps = (e0 - e1) / (t1 - t0);
    // No glide below the stall speed (the unprotected flights): NaN.
    m.glide_sink_mps = sink_sum / n;
    m
}

#[test]
fn auto_glides_at_best_glide_without_stalling() {
    for kind in KINDS {
        let m = measure(&fly("throttle-loss-auto", kind));
        eprintln!("auto {kind}: {m:?}");
        assert!(m.alpha_over_stall_deg < 0.0, "{kind}: {m:?}");
        assert!(m.cl_ratio < 1.0, "{kind}: {m:?}");
        assert!(m.speed_ratio_pushover.min(m.speed_ratio_glide) >= 1.0, "{kind}: {m:?}");
        assert!((m.sink_mps / m.glide_sink_mps - 1.0).abs() < 0.15, "{kind}: {m:?}");
        assert!(m.frozen_s <= 2.0, "{kind}: {m:?}");
    }
}

#[test]
fn bare_controllers_keep_alpha_below_stall() {
    for kind in KINDS {
        let m = measure(&fly("throttle-loss", kind));
        eprintln!("bare {kind}: {m:?}");
        assert!(m.alpha_over_stall_deg < 0.0, "{kind}: {m:?}");
        assert!(m.cl_ratio < 1.0, "{kind}: {m:?}");
        assert!(m.speed_ratio_pushover.min(m.speed_ratio_glide) >= 1.0, "{kind}: {m:?}");
    }
}

/// The same flights with `STALL_PREVENTION = 0`: the protection is what keeps alpha down.
#[test]
fn without_stall_prevention_alpha_goes_past_the_stall() {
    for kind in KINDS {
        let bare = measure(&fly("throttle-loss-unprotected", kind));
        let auto = measure(&fly("throttle-loss-auto-unprotected", kind));
        eprintln!("unprotected {kind}: bare {bare:?}\n  auto {auto:?}");
        assert!(bare.alpha_over_stall_deg > 1.0 && auto.alpha_over_stall_deg > 1.0, "{kind}");
    }
}

/// `[params]` names the key it refuses: unknown names and values out of range.
#[test]
fn scenario_params_are_checked_against_the_table() {
    let aircraft = Aircraft::default_aircraft();
    for (line, why) in [("NO_SUCH_PARAM = 1.0", "params.NO_SUCH_PARAM"), ("STALL_PREVENTION = 2.0", "params.STALL_PREVENTION")] {
        let text =
            format!("name = \"p\"\nduration_s = 1.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n[params]\n{line}\n");
        let sc = Scenario::from_toml_str(&text, "p.toml").unwrap();
        let e = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).err().expect("refused").to_string();
        assert!(e.contains(why), "{e}");
    }
    let text =
        "name = \"p\"\nduration_s = 1.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n[params]\nSTALL_PREVENTION = nan\n";
    let e = Scenario::from_toml_str(text, "p.toml").expect_err("refused").to_string();
    assert!(e.contains("params.STALL_PREVENTION"), "{e}");
}

/// A used-up battery stops the motor: the plant says so (CRITICAL), the autopilot
/// sees the throttle not delivered, declares the engine failed and glides on the
/// short wing at the paper's point without a stall.
#[test]
fn an_exhausted_battery_is_an_engine_failure_and_the_autopilot_glides() {
    use autopilot::vehicle::{Severity, Vehicle};
    use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
    let setup =
        VehicleSetup { params: vec![("BATT_CAPACITY".into(), 300.0)], ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    let mut v = SimVehicle::new(setup).unwrap();
    let mut notices = Vec::new();
    let mut lowest_speed_ratio = f64::INFINITY;
    for _ in 0..(60.0 / STEP_S) as usize {
        v.step();
        while let Some(n) = v.poll_notice() {
            notices.push(n);
        }
        let s = v.world().truth();
        let stall = sim::stall::stall_speed_1g(v.world().plant().aircraft(), s.altitude, v.world().plant().xi());
        lowest_speed_ratio = lowest_speed_ratio.min(s.airspeed / stall);
    }
    let empty = notices.iter().find(|n| n.text.starts_with("BATTERY EMPTY")).expect("the plant says so");
    assert_eq!(empty.severity, Severity::Critical);
    assert!(notices.iter().any(|n| n.text.starts_with("Engine failure")), "{notices:?}");
    assert!(v.autopilot().expect("the autopilot flies").engine_failed() && v.world().battery_exhausted());
    assert!(v.world().plant().controls().throttle < 1e-6);
    assert!(v.telemetry().altitude_amsl_m < 5000.0 - 50.0, "gliding down: {:.0} m", v.telemetry().altitude_amsl_m);
    assert!(lowest_speed_ratio > 1.0, "never below the 1 g stall speed: {lowest_speed_ratio:.3}");
    assert!(!notices.iter().any(|n| n.text.contains("STALL")), "{notices:?}");
}
