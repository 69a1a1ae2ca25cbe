//! Turbulence is air: in MIL-F-8785C moderate turbulence the world's stall
//! monitor judges the wing's angle including the gust, in both directions.

use sim::air::Severity;
use sim::disturbance::DisturbanceSpec;
use sim::events::EventSettings;
use sim::stall::{stall_alpha, stall_alpha_negative, stall_speed_1g};
use sim::{ActuatorCommand, Aircraft, World};

/// What one open-loop flight at trim showed, step by step.
#[derive(Default)]
struct Seen {
    /// Steps with the body's alpha past the stall angle while the wing's was inside it.
    body_past_wing_inside: usize,
    /// Steps reported stalled.
    stalled: usize,
    /// Steps where the verdict disagreed with the wing's angle and the dwell.
    wrong: Vec<String>,
}

fn fly(seed: u64, airspeed_mps: f64) -> Seen {
    let a = Aircraft::default_aircraft();
    let t = sim::trim(&a, airspeed_mps, 5000.0, 0.0, 0.0).unwrap();
    let turbulence = DisturbanceSpec::Turbulence { severity: Severity::Moderate, scale: 1.0, start_s: 0.0, end_s: f64::INFINITY };
    let mut w = World::at_trim(a.clone(), &t, 0.01, &[turbulence], seed).unwrap();
    let cmd =
        ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 0.0, aileron: 0.0, rudder: 0.0 };
    let (hi, lo) = (stall_alpha(&a, 0.0), stall_alpha_negative(&a, 0.0));
    let dwell = EventSettings::default().stall_dwell_s;
    let mut seen = Seen::default();
    let mut beyond_s = 0.0;
    for k in 0..6000 {
        if w.step(&cmd).is_err() {
            break;
        }
        let (body, wing) = (w.plant().state().alpha, w.wing_alpha_rad());
        let past = |alpha: f64| alpha > hi || alpha < lo;
        beyond_s = if past(wing) { beyond_s + w.step_s() } else { 0.0 };
        let expected = beyond_s >= dwell;
        if w.stalled() != expected {
            seen.wrong.push(format!("seed {seed} step {k}: stalled {} with the wing {beyond_s:.2} s past", w.stalled()));
        }
        seen.stalled += usize::from(w.stalled());
        seen.body_past_wing_inside += usize::from(past(body) && !past(wing));
    }
    seen
}

/// Near the stall (1.04 x the stall speed, the paper's margin) open loop at trim:
/// the monitor reports a stall exactly when the wing's angle including the gust
/// has been past the stall angle for the dwell, never when only the body's is.
#[test]
fn the_stall_monitor_judges_the_wings_angle_in_moderate_turbulence() {
    let a = Aircraft::default_aircraft();
    let v = 1.04 * stall_speed_1g(&a, 5000.0, 0.0);
    let (mut body_only, mut stalled) = (0, 0);
    for seed in 1..=6 {
        let seen = fly(seed, v);
        assert!(seen.wrong.is_empty(), "{}", seen.wrong[..seen.wrong.len().min(5)].join("\n"));
        body_only += seen.body_past_wing_inside;
        stalled += seen.stalled;
    }
    assert!(body_only > 0, "no step had the body past the stall angle with the wing inside it");
    assert!(stalled > 0, "no step had the wing past the stall angle for the dwell");
}
