//! The default MPC, tube MPC and paper RMPC QPs (sparse form, implied state
//! rows voided, the exact fast path, the active-set method, the RMPC's hard QP
//! skipped when a box is empty) have the optimum of the reference formulation (condensed, every row,
//! the solver alone): the first input agrees on random states, near trim and far
//! enough off trim that limits are active or the hard problem is infeasible. The
//! RMPC steps through its shrinking horizon (10 down to 1) over the states.

mod common;

use autopilot::control::*;
use common::model;
use sim::dynamics::LonVector;

/// Deterministic states: xi, a deviation (some of them large) and whether the morph is running.
fn contexts(m: &sim::lpv::LpvModel, count: usize) -> Vec<ControlContext> {
    let mut seed: u64 = 0x5eed;
    let mut unit = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..count)
        .map(|k| {
            let xi = 0.5 * (unit() + 1.0);
            let reference = Reference { state: m.trim.state_at(xi), input: m.trim.input_at(xi) };
            // Every third state is far off trim: alpha, q and h near or past their limits.
            let s = if k % 3 == 0 { 1.5 } else { 0.2 };
            let d = LonVector::new(
                3.0 * s * unit(),
                (6.0 * s * unit()).to_radians(),
                (6.0 * s * unit()).to_radians(),
                (12.0 * s * unit()).to_radians(),
                4.0 * s * unit() + s,
            );
            let morphing = unit() > 0.0;
            ControlContext {
                time_s: 20.0,
                state: reference.state + d,
                xi,
                xi_command: if morphing { 1.0 } else { xi },
                xi_rate_max_per_s: 1.0 / 30.0,
                reference,
            }
        })
        .collect()
}

fn solved(s: SolveStatus) -> bool {
    matches!(s, SolveStatus::Solved | SolveStatus::AlmostSolved)
}

/// Largest |difference| of the first inputs (deg, %), after checking that both
/// took the same branch of the chain (hard QP or slacked QP) on every state.
fn compare(kind: ControllerKind, fast: &ControllerSettings, reference: &ControllerSettings) -> (f64, f64, usize) {
    let (ac, m) = model();
    let mut a = Controller::new(kind, fast, &m, &ac).unwrap();
    let mut b = Controller::new(kind, reference, &m, &ac).unwrap();
    let (mut de, mut dt, mut slacked) = (0.0f64, 0.0f64, 0);
    for ctx in contexts(&m, 30) {
        let (oa, ob) = (a.step(&ctx), b.step(&ctx));
        assert_eq!(solved(oa.status), solved(ob.status), "{kind}: {:?} vs {:?} at {:?}", oa.status, ob.status, ctx.state);
        assert!(!matches!(oa.status, SolveStatus::Fallback(FallbackLevel::ShiftedPlan | FallbackLevel::Trim)));
        slacked += usize::from(!solved(oa.status));
        de = de.max((oa.elevator - ob.elevator).abs().to_degrees());
        dt = dt.max((oa.throttle - ob.throttle).abs() * 100.0);
    }
    (de, dt, slacked)
}

fn reference_form(s: &ControllerSettings) -> ControllerSettings {
    ControllerSettings { qp_form: QpForm::Condensed, screen_rows: false, unconstrained_fast_path: false, ..s.clone() }
}

/// Solved tightly (1e-10), the two formulations give the same optimum.
#[test]
fn sparse_screened_qp_has_the_condensed_optimum() {
    let tight = ControllerSettings {
        solver: SolverSettings { tol_gap: 1e-10, tol_feas: 1e-10, max_iter: 200 },
        ..ControllerSettings::paper_box()
    };
    for kind in [ControllerKind::Mpc, ControllerKind::Tube, ControllerKind::Rmpc] {
        let (de, dt, slacked) = compare(kind, &tight, &reference_form(&tight));
        eprintln!("{kind}: elevator {de:.2e} deg, throttle {dt:.2e} %, {slacked} slacked");
        // The RMPC's slacked QPs (most of its steps) weigh the slack 1e4 times the
        // protrusion cost, so either form's input is accurate to about 1e-5 deg / 1e-3 %.
        let (de_max, dt_max) = if kind == ControllerKind::Rmpc { (1e-4, 1e-3) } else { (1e-5, 1e-4) };
        assert!(de < de_max && dt < dt_max, "{kind}: elevator {de:.2e} deg, throttle {dt:.2e} %");
        assert!(slacked > 0 && slacked < 30, "{kind}: the set must hold feasible and infeasible hard QPs ({slacked} slacked)");
    }
}

/// At the default tolerance they agree within it.
#[test]
fn sparse_screened_qp_agrees_at_the_default_tolerance() {
    let s = ControllerSettings::paper_box();
    for kind in [ControllerKind::Mpc, ControllerKind::Tube, ControllerKind::Rmpc] {
        let (de, dt, _) = compare(kind, &s, &reference_form(&s));
        eprintln!("{kind}: elevator {de:.2e} deg, throttle {dt:.2e} %");
        let dt_max = if kind == ControllerKind::Rmpc { 5e-2 } else { 1e-2 };
        assert!(de < 1e-3 && dt < dt_max, "{kind}: elevator {de:.2e} deg, throttle {dt:.2e} %");
    }
}

/// The paper RMPC's hard QP with an empty box (from N = 4 on the open-loop
/// radii outgrow Omega) is skipped: on the same form every output and counter
/// is bit for bit that of the solver alone, with fewer solver iterations.
#[test]
fn rmpc_skipping_the_empty_hard_qp_changes_nothing() {
    let (ac, m) = model();
    for form in [QpForm::Condensed, QpForm::Sparse] {
        // Clarabel's chain: without the active-set method, which answers first.
        let s = ControllerSettings { qp_form: form, active_set: false, ..ControllerSettings::paper_box() };
        let mut skipping = Rmpc::new(&s, &m, &ac).unwrap();
        let mut solving = Rmpc::new(&ControllerSettings { unconstrained_fast_path: false, ..s.clone() }, &m, &ac).unwrap();
        let (mut fewer, mut steps) = (0, 0);
        for ctx in contexts(&m, 30) {
            for _ in 0..2 {
                let (a, b) = (skipping.step(&ctx), solving.step(&ctx));
                assert_eq!((a.elevator, a.throttle, a.status), (b.elevator, b.throttle, b.status), "{form:?} at {:?}", ctx.state);
                fewer += usize::from(a.iterations < b.iterations);
                steps += 1;
            }
            assert_eq!(skipping.stats(), solving.stats());
        }
        assert!(fewer >= 6, "{form:?}: the hard QP skipped on {fewer} of {steps} steps");
    }
}
