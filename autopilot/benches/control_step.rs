//! One control step of each controller at its default settings (N = 10,
//! Ts = 0.1 s), mid-morph with a small perturbation from trim.

use autopilot::control::{
    ControlContext, Controller, ControllerKind, ControllerSettings, QpForm, Reference, Rmpc, SolverSettings,
};
use criterion::{criterion_group, criterion_main, Criterion};
use sim::dynamics::LonVector;
use sim::lpv::LpvModel;
use sim::Aircraft;

fn context(m: &LpvModel) -> ControlContext {
    let xi = 0.5;
    let reference = Reference { state: m.trim.state_at(xi), input: m.trim.input_at(xi) };
    ControlContext {
        time_s: 20.0,
        state: reference.state + LonVector::new(0.3, 0.2f64.to_radians(), 0.4f64.to_radians(), 0.5f64.to_radians(), -0.4),
        xi,
        xi_command: 1.0,
        xi_rate_max_per_s: 1.0 / 30.0,
        reference,
    }
}

fn bench(c: &mut Criterion) {
    let ac = Aircraft::default_aircraft();
    let m = LpvModel::fit(&ac, 40.0, 5000.0, 1).unwrap().model;
    let s = ControllerSettings::paper_box();
    let ctx = context(&m);
    for kind in ControllerKind::ALL {
        let mut ctrl = Controller::new(kind, &s, &m, &ac).unwrap();
        c.bench_function(&format!("step/{kind}"), |b| b.iter(|| std::hint::black_box(ctrl.step(std::hint::black_box(&ctx)))));
    }
    // The MPC and tube QPs without the exact fast path: Clarabel alone, same
    // form. The RMPC as it was before its sparse form and the skip of an empty
    // hard QP: condensed, screened, tolerance 1e-8.
    let solver_alone = ControllerSettings { unconstrained_fast_path: false, ..ControllerSettings::paper_box() };
    let rmpc_before = ControllerSettings { qp_form: QpForm::Condensed, ..solver_alone.clone() };
    for (kind, name, settings) in [
        (ControllerKind::Mpc, "mpc-solver-alone", &solver_alone),
        (ControllerKind::Tube, "tube-solver-alone", &solver_alone),
        (ControllerKind::Rmpc, "rmpc-condensed", &rmpc_before),
    ] {
        let mut ctrl = Controller::new(kind, settings, &m, &ac).unwrap();
        c.bench_function(&format!("step/{name}"), |b| b.iter(|| std::hint::black_box(ctrl.step(std::hint::black_box(&ctx)))));
    }
    // The QP controllers as they were before the sparse form, the row
    // screening and the fast path (condensed, every row, tolerance 1e-6), to
    // compare in one run on the same machine.
    let reference = ControllerSettings {
        qp_form: QpForm::Condensed,
        screen_rows: false,
        unconstrained_fast_path: false,
        solver: SolverSettings { tol_gap: 1e-6, tol_feas: 1e-6, ..SolverSettings::default() },
        ..ControllerSettings::paper_box()
    };
    for kind in [ControllerKind::Mpc, ControllerKind::Tube, ControllerKind::Rmpc] {
        let mut ctrl = Controller::new(kind, &reference, &m, &ac).unwrap();
        c.bench_function(&format!("step/{kind}-condensed-reference"), |b| {
            b.iter(|| std::hint::black_box(ctrl.step(std::hint::black_box(&ctx))))
        });
    }
    // The paper's RMPC at its full horizon N = 10 (first step of the shrinking horizon).
    for (name, settings) in [
        ("rmpc-full-horizon", &s),
        ("rmpc-full-horizon-solver-alone", &solver_alone),
        ("rmpc-full-horizon-condensed", &rmpc_before),
        ("rmpc-full-horizon-condensed-reference", &reference),
    ] {
        let mut rmpc = Rmpc::new(settings, &m, &Aircraft::default_aircraft()).unwrap();
        c.bench_function(&format!("step/{name}"), |b| {
            b.iter(|| {
                rmpc.reset();
                std::hint::black_box(rmpc.step(std::hint::black_box(&ctx)))
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
