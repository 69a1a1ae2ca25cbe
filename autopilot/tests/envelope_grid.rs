//! Every controller builds across the flight envelope, not only at the paper's
//! point: altitude 500..8000 m (the setpoint envelope), airspeed from the stall
//! margin at the slowest shape up to 60 m/s, xi 0, 0.5, 1, with the aircraft's
//! state limits. Where a robust controller has no terminal set the error says
//! so (`ControlError::TerminalSet`, with the xi), and the autopilot flies the
//! MPC instead with a notice.

use autopilot::control::{ControlError, Controller, ControllerKind, ControllerSettings};
use autopilot::pilot::Autopilot;
use autopilot::vehicle::{names, ParamTable};
use sim::lpv::LpvModel;
use sim::Aircraft;

const ALTITUDES_M: [f64; 6] = [500.0, 1000.0, 3000.0, 5000.0, 7000.0, 8000.0];
const XIS: [f64; 3] = [0.0, 0.5, 1.0];
const KINDS: [ControllerKind; 4] = [ControllerKind::Mpc, ControllerKind::Tube, ControllerKind::Rmpc, ControllerKind::Lqr];
/// Above the 1 g stall speed, m/s.
const SPEED_MARGIN_MPS: f64 = 1.0;

/// From the stall speed of the shortest wing of the narrowest xi range a fit
/// accepts (the longest `MIN_FIT_POINTS` grid points) plus the margin, to 60 m/s.
fn airspeeds(aircraft: &Aircraft, altitude: f64) -> Vec<f64> {
    let xi = 1.0 - (sim::lpv::MIN_FIT_POINTS - 1) as f64 / 10.0;
    let min = sim::envelope::speed_range(aircraft, altitude, xi, 0.0).unwrap().min_airspeed + SPEED_MARGIN_MPS;
    let mut v: Vec<f64> = (0..).map(|k| min.ceil() + 5.0 * k as f64).take_while(|v| *v < 60.0).collect();
    v.push(60.0);
    v
}

/// What one altitude of the grid gave: builds, points outside the envelope, and
/// the robust builds without a terminal set.
#[derive(Default)]
struct GridRow {
    built: usize,
    outside: usize,
    no_terminal_set: Vec<String>,
}

fn build_at_altitude(aircraft: &Aircraft, settings: &ControllerSettings, h: f64) -> GridRow {
    let mut row = GridRow::default();
    for v in airspeeds(aircraft, h) {
        let model = LpvModel::fit(aircraft, v, h, 1).unwrap_or_else(|e| panic!("{h} m, {v} m/s: {e}")).model;
        for xi in XIS {
            if !model.covers(xi) {
                // Outside the envelope at this airspeed: no trim for this shape.
                assert!(sim::trim(aircraft, v, h, xi, 0.0).is_err(), "{h} m {v} m/s xi {xi} trims but is not covered");
                row.outside += 1;
                continue;
            }
            for kind in KINDS {
                match Controller::new(kind, settings, &model, aircraft) {
                    Ok(_) => row.built += 1,
                    Err(ControlError::TerminalSet(why)) if matches!(kind, ControllerKind::Tube | ControllerKind::Rmpc) => {
                        row.no_terminal_set.push(format!("{kind} at {h} m, {v} m/s, xi {xi}: {why}"));
                    }
                    Err(e) => panic!("{kind} at {h} m, {v} m/s, xi {xi}: {e}"),
                }
            }
        }
    }
    row
}

#[test]
fn every_controller_builds_across_the_envelope_or_names_why() {
    let aircraft = Aircraft::default_aircraft();
    let settings = ControllerSettings::default();
    // The altitudes are independent: build them on every core (the grid is the
    // slowest test of a debug run).
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()).min(ALTITUDES_M.len());
    let rows: Vec<GridRow> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let (aircraft, settings) = (&aircraft, &settings);
                scope.spawn(move || {
                    ALTITUDES_M
                        .iter()
                        .skip(w)
                        .step_by(workers)
                        .map(|&h| build_at_altitude(aircraft, settings, h))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("a grid worker panicked")).collect()
    });
    let built: usize = rows.iter().map(|r| r.built).sum();
    let outside: usize = rows.iter().map(|r| r.outside).sum();
    let no_terminal_set: Vec<String> = rows.into_iter().flat_map(|r| r.no_terminal_set).collect();
    eprintln!("built {built}, outside the envelope {outside}, without terminal set {}:", no_terminal_set.len());
    for line in &no_terminal_set {
        eprintln!("  {line}");
    }
    // The model is fitted per (h, V), so a point without a terminal set fails for
    // every xi of that fit. Measured: 56 of 448 robust builds, at 19 operating
    // points: at the slowest speed of each altitude (the trim at the fit's slow
    // edge is within the stall margin: no box below the alpha limit) and at
    // isolated points where Clarabel stops on InsufficientProgress.
    assert!(no_terminal_set.len() <= 60, "{}", no_terminal_set.join("\n"));
}

#[test]
fn the_autopilot_flies_the_mpc_where_the_tube_cannot_be_built() {
    let aircraft = Aircraft::default_aircraft();
    let settings = ControllerSettings::default();
    // Find an operating point of the grid where the tube has no terminal set.
    let point = ALTITUDES_M.iter().flat_map(|&h| airspeeds(&aircraft, h).into_iter().map(move |v| (h, v))).find(|&(h, v)| {
        let model = LpvModel::fit(&aircraft, v, h, 1).unwrap().model;
        matches!(Controller::new(ControllerKind::Tube, &settings, &model, &aircraft), Err(ControlError::TerminalSet(_)))
    });
    // Measured: some points have none (see above); a grid where all have one tests nothing here.
    let (h, v) = point.expect("an operating point of the grid without a tube terminal set");
    let mut params = ParamTable::with_defaults();
    params.set_by_name(names::CTRL_TYPE, 2.0).unwrap();
    let xi = if sim::trim(&aircraft, v, h, 0.0, 0.0).is_ok() { 0.0 } else { 1.0 };
    let initial = sim::trim(&aircraft, v, h, xi, 0.0).unwrap();
    let mut pilot = Autopilot::new(aircraft, params, &initial).unwrap();
    assert_eq!(pilot.controller_kind(), ControllerKind::Mpc, "{h} m, {v} m/s");
    let notice = pilot.poll_notice().expect("a notice says why");
    assert!(notice.text.contains("TUBE unavailable") && notice.text.contains("MPC flies"), "{}", notice.text);
}
