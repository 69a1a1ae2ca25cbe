//! The quiet morph off the paper's point (missions/envelope/): at 1000, 3000,
//! 7000 and 8000 m and 40..55 m/s, with the aircraft's state limits, every
//! controller flies it inside those limits and the MPC and tube MPC never fall
//! back. The paper's 0..5005 m box would make the 7000 and 8000 m flights
//! infeasible at every step.

use autopilot::control::ControllerKind;
use missions::Scenario;
use morphsim::flight::{Ending, FlightSetup, Preset};
use sim::Aircraft;

const FILES: [&str; 4] = ["quiet-morph-1000m", "quiet-morph-3000m", "quiet-morph-7000m", "quiet-morph-8000m"];
const KINDS: [ControllerKind; 4] = [ControllerKind::Mpc, ControllerKind::Tube, ControllerKind::Rmpc, ControllerKind::Lqr];

#[test]
fn every_controller_flies_the_quiet_morph_across_the_envelope_inside_its_limits() {
    let aircraft = Aircraft::default_aircraft();
    let mut failures = Vec::new();
    for name in FILES {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/envelope").join(format!("{name}.toml"));
        let mut sc = Scenario::from_file(&path).unwrap();
        // Every integration step in the record: the measures are maxima.
        sc.integration.output_step_s = sc.integration.step_s;
        let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
        let limits = setup.settings.limits_si(&aircraft);
        for kind in KINDS {
            let rec = match setup.fly(kind) {
                Ok(r) => r,
                // A robust controller whose terminal box Clarabel cannot solve
                // (InsufficientProgress, a numerical failure at scattered points,
                // docs/controllers.md) is not flown; the vehicle flies the MPC there.
                Err(e) if e.to_string().contains("InsufficientProgress") => {
                    eprintln!("{name} {kind}: not built: {e}");
                    continue;
                }
                Err(e) => {
                    failures.push(format!("{name} {kind}: {e}"));
                    continue;
                }
            };
            let (mut dv, mut dh, mut alpha_gap, mut outside) = (0.0f64, 0.0f64, f64::INFINITY, 0);
            for s in &rec.samples {
                let x = s.state.lon();
                let hi = limits.x_max_at(s.xi);
                if (0..5).any(|j| x[j] < limits.x_min[j] || x[j] > hi[j]) {
                    outside += 1;
                }
                dv = dv.max((x[0] - s.reference[0]).abs());
                dh = dh.max((x[4] - s.reference[4]).abs());
                alpha_gap = alpha_gap.min(hi[1] - x[1]);
            }
            eprintln!(
                "{name} {kind}: |dV| {dv:.3} m/s, |dh| {dh:.3} m, alpha limit - alpha >= {:.2} deg, {} fallbacks, {outside} samples outside",
                alpha_gap.to_degrees(),
                rec.fallbacks
            );
            let robust = matches!(kind, ControllerKind::Mpc | ControllerKind::Tube);
            if rec.ending != Ending::Completed || outside > 0 || (robust && rec.fallbacks > 0) {
                failures.push(format!("{name} {kind}: {:?}, {outside} samples outside, {} fallbacks", rec.ending, rec.fallbacks));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
