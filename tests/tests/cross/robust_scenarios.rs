//! The paper's operating point with the aircraft's state limits
//! (missions/robust/): 40 m/s, 5000 m, xi = 0, 1.036 x the stall speed, where
//! alpha trims 1.3 deg below the stall angle and 0.8 deg below the controllers'
//! alpha bound (stall angle less `stall_margin_deg`). Every controller flies the
//! paper's periodic disturbances (100 and 120) and light and moderate seeded
//! turbulence; the table printed by `cargo test --release -p morphsim-tests --test
//! robust_scenarios -- --nocapture` goes with the flights of missions/robust/ in
//! docs/results.md, and the assertions are what it measures: who keeps alpha under the bound, who stalls.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{Ending, FlightRecord, FlightSetup, Preset};
use sim::disturbance::DisturbanceSpec;
use sim::events::FlightEvent;
use sim::Aircraft;

const FILES: [&str; 4] =
    ["paper-point-periodic-100", "paper-point-periodic-120", "paper-point-gust-light", "paper-point-gust-moderate"];
const KINDS: [ControllerKind; 4] = [ControllerKind::Mpc, ControllerKind::Rmpc, ControllerKind::Tube, ControllerKind::Lqr];

fn scenario(name: &str) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/robust").join(format!("{name}.toml"));
    let mut sc = Scenario::from_file(&path).unwrap();
    // Every integration step in the record: the measures are maxima.
    sc.integration.output_step_s = sc.integration.step_s;
    sc
}

/// What one flight measured.
#[derive(Debug)]
struct Row {
    /// Largest alpha over the flight, deg.
    max_alpha_deg: f64,
    /// Largest alpha less the controllers' bound at the same xi, deg (> 0: above it).
    over_bound_deg: f64,
    /// Largest wing angle (alpha with the gust) less the stall angle at the same xi, deg (> 0: past it).
    over_stall_deg: f64,
    stalls: usize,
    fallbacks: u64,
    dv_mps: f64,
    dh_m: f64,
    median_us: f64,
    completed: bool,
}

fn measure(setup: &FlightSetup, rec: &FlightRecord) -> Row {
    let aircraft = setup.aircraft;
    let limits = setup.settings.limits_si(aircraft);
    let (mut max_alpha, mut over_bound, mut over_stall, mut dv, mut dh) =
        (f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64);
    for s in &rec.samples {
        let x = s.state.lon();
        max_alpha = max_alpha.max(x[1]);
        over_bound = over_bound.max(x[1] - limits.alpha_max_at(s.xi));
        // The stall is the wing's: its angle including the gust.
        over_stall = over_stall.max(s.wing_alpha - sim::stall::stall_alpha(aircraft, s.xi));
        dv = dv.max((x[0] - s.reference[0]).abs());
        dh = dh.max((x[4] - s.reference[4]).abs());
    }
    let mut times = rec.solve_times_us.clone();
    times.sort_by(f64::total_cmp);
    Row {
        max_alpha_deg: max_alpha.to_degrees(),
        over_bound_deg: over_bound.to_degrees(),
        over_stall_deg: over_stall.to_degrees(),
        stalls: rec.events.iter().filter(|e| matches!(e, FlightEvent::StallStarted { .. })).count(),
        fallbacks: rec.fallbacks,
        dv_mps: dv,
        dh_m: dh,
        median_us: times.get(times.len() / 2).copied().unwrap_or(0.0),
        completed: rec.ending == Ending::Completed,
    }
}

fn fly_all() -> Vec<(&'static str, ControllerKind, Row)> {
    let aircraft = Aircraft::default_aircraft();
    let mut rows = Vec::new();
    eprintln!("| scenario | controller | max alpha, deg | - bound | - stall | stalls | fallbacks | max abs dV, m/s | max abs dh, m | solve median, us |");
    eprintln!("|---|---|---|---|---|---|---|---|---|---|");
    for name in FILES {
        let sc = scenario(name);
        let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
        for kind in KINDS {
            let rec = setup.fly(kind).unwrap_or_else(|e| panic!("{name} {kind}: {e}"));
            let r = measure(&setup, &rec);
            eprintln!(
                "| {name} | {kind} | {:.2} | {:+.2} | {:+.2} | {} | {} | {:.2} | {:.1} | {:.0} |{}",
                r.max_alpha_deg,
                r.over_bound_deg,
                r.over_stall_deg,
                r.stalls,
                r.fallbacks,
                r.dv_mps,
                r.dh_m,
                r.median_us,
                if r.completed { "" } else { " ended early" }
            );
            rows.push((name, kind, r));
        }
    }
    rows
}

#[test]
fn at_the_paper_point_with_the_aircraft_limits() {
    use ControllerKind::{Lqr, Mpc, Rmpc, Tube};
    let rows = fly_all();
    let get = |name: &str, kind: ControllerKind| &rows.iter().find(|(n, k, _)| *n == name && *k == kind).unwrap().2;
    let mut wrong = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            wrong.push(what);
        }
    };
    for (name, kind, r) in &rows {
        check(r.completed, format!("{name} {kind}: completes"));
        // Sample time 0.1 s: every solve well inside it.
        check(r.median_us < 100_000.0, format!("{name} {kind}: median solve {:.0} us inside Ts", r.median_us));
    }
    for name in ["paper-point-periodic-100", "paper-point-periodic-120"] {
        // MPC, tube and LQR keep alpha under the bound; MPC and tube never fall back.
        for kind in [Mpc, Tube, Lqr] {
            let r = get(name, kind);
            check(r.over_bound_deg < 0.0 && r.stalls == 0, format!("{name} {kind}: alpha under the bound, no stall: {r:?}"));
        }
        for kind in [Mpc, Tube] {
            check(get(name, kind).fallbacks == 0, format!("{name} {kind}: no fallback"));
        }
        // The paper's RMPC: its slacked start takes alpha above the bound (not past stall).
        let r = get(name, Rmpc);
        check(
            r.over_bound_deg > 0.0 && r.over_stall_deg < 0.0 && r.stalls == 0 && r.fallbacks >= 6,
            format!("{name} rmpc: {r:?}"),
        );
    }
    // Light turbulence in the air: the gusts take the wing's angle past the stall
    // angle for less than the monitor's dwell, so nobody stalls; MPC and tube keep
    // the body's alpha under the bound without a fallback, the RMPC falls back.
    let name = "paper-point-gust-light";
    for kind in [Mpc, Tube, Rmpc, Lqr] {
        let r = get(name, kind);
        check(r.over_stall_deg > 0.0 && r.stalls == 0, format!("{name} {kind}: brief excursions, no stall: {r:?}"));
    }
    for kind in [Mpc, Tube] {
        let r = get(name, kind);
        check(r.over_bound_deg < 0.0 && r.fallbacks == 0, format!("{name} {kind}: under the bound, no fallback: {r:?}"));
    }
    check(get(name, Rmpc).fallbacks > 0, format!("{name} rmpc: falls back"));
    // Moderate turbulence in the air at 1.036 x the stall speed: the gusts hold the
    // wing's angle past the stall angle beyond the dwell for every controller.
    let name = "paper-point-gust-moderate";
    for kind in [Mpc, Tube, Rmpc, Lqr] {
        let r = get(name, kind);
        check(r.over_bound_deg > 0.0 && r.over_stall_deg > 0.0 && r.stalls > 0, format!("{name} {kind}: stalls: {r:?}"));
    }
    for kind in [Mpc, Tube, Rmpc] {
        check(get(name, kind).fallbacks > 0, format!("{name} {kind}: falls back"));
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The turbulence files are MIL-F-8785C turbulence in the air at the severities
/// and intensities their comments give (MIL-HDBK-1797: light 1.32 m/s, moderate
/// 2.38 m/s at 5000 m).
#[test]
fn gust_files_are_the_turbulence_model_at_the_stated_intensity() {
    use sim::air::{DrydenScales, Severity};
    for (name, severity, sigma_w) in
        [("paper-point-gust-light", Severity::Light, 1.32), ("paper-point-gust-moderate", Severity::Moderate, 2.38)]
    {
        let sc = scenario(name);
        let [DisturbanceSpec::Turbulence { severity: file, scale, .. }] = sc.disturbance[..] else {
            panic!("{name}: one turbulence");
        };
        assert_eq!((file, scale), (severity, 1.0), "{name}");
        let at = DrydenScales::at(sc.initial.altitude_m, severity).sigma_w_mps;
        assert!((at - sigma_w).abs() < 0.005, "{name}: sigma_w {at} at the start");
    }
}

/// The paper RMPC flying the controller check 0.4 m under the paper box's
/// 5005 m ceiling (the reference there, as docs/bench.md's binding case): with
/// the shrinking horizon stopped at 1 it fell back at 590 of 700 steps and
/// climbed 58.6 m, nothing regulating the altitude once the one-step set had
/// left the box; stopped at 3 (`rmpc::horizon_floor`) 54 fallbacks and 1.6 m
/// (measured).
#[test]
fn the_paper_rmpc_under_its_ceiling_holds_its_altitude() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/paper/controller-check.toml");
    let mut sc = Scenario::from_file(&path).unwrap();
    sc.initial.altitude_m = 5004.6;
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    let rec = setup.fly(ControllerKind::Rmpc).unwrap();
    let r = measure(&setup, &rec);
    eprintln!("rmpc under the ceiling: {} fallbacks, max |dh| {:.2} m", r.fallbacks, r.dh_m);
    assert!(r.completed && r.stalls == 0, "{r:?}");
    assert!(r.fallbacks < 100 && r.dh_m < 3.0, "{r:?}");
}
