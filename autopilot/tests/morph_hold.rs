//! The span schedule holds where its choice would cross a limit, and says so once:
//! the autopilot at 5000 m on the long wing with a 60 m/s reference, whose span of
//! least power is shorter, while the airspeed it measures (30 m/s) is inside the
//! stall margin of that shorter span. The measured airspeed back at the reference,
//! the schedule flies its choice.

use autopilot::pilot::{Autopilot, Observation};
use autopilot::vehicle::{names, CommandOutcome, MorphReason, ParamTable, VehicleCommand};
use sim::Aircraft;

mod common;

const DT: f64 = 0.01;

fn step_for(pilot: &mut Autopilot, obs: &mut Observation, seconds: f64, texts: &mut Vec<String>) {
    for _ in 0..(seconds / DT).round() as usize {
        let out = pilot.step(obs, DT);
        // The actuators follow their commands (no engine or elevator failure seen).
        obs.throttle_applied = out.command.throttle;
        obs.elevator_applied = out.command.elevator;
        obs.time_s += DT;
        while let Some(n) = pilot.poll_notice() {
            texts.push(n.text);
        }
    }
}

#[test]
fn a_morph_into_the_stall_margin_holds_and_says_so_once() {
    let aircraft = Aircraft::default_aircraft();
    let (altitude, airspeed) = (5000.0, 60.0);
    let trim = sim::trim(&aircraft, airspeed, altitude, 1.0, 0.0).expect("trim");
    let mut pilot = Autopilot::new(aircraft.clone(), ParamTable::with_defaults(), &trim).expect("autopilot");
    let mut obs = common::observation_at_trim(&trim, altitude);
    let index = pilot.params().index_of(names::MORPH_MODE).unwrap();
    assert_eq!(pilot.command(VehicleCommand::SetParam { index, value: 1.0 }, &obs), CommandOutcome::Accepted);
    // The airspeed measured is far below the reference: too slow for a shorter span.
    obs.state.airspeed = 30.0;
    let mut texts = Vec::new();
    step_for(&mut pilot, &mut obs, 3.0, &mut texts);
    let status = pilot.morph_status();
    assert_eq!(pilot.xi_command(), 1.0, "{status:?} {texts:?}");
    assert_eq!(status.reason, MorphReason::Held, "{status:?}");
    assert!(status.target_xi < 0.9, "the least-power span at 60 m/s is shorter: {status:?}");
    let holds: Vec<String> = texts.iter().filter(|t| t.starts_with("Morph holds at xi 1.00")).cloned().collect();
    assert_eq!(holds.len(), 1, "said once: {texts:?}");
    assert!(holds[0].contains("margin"), "{holds:?}");
    // At the reference airspeed the shorter span keeps the margin: it is flown.
    obs.state.airspeed = airspeed;
    step_for(&mut pilot, &mut obs, 1.0, &mut texts);
    let status = pilot.morph_status();
    assert_eq!(status.reason, MorphReason::MinPower, "{status:?} {texts:?}");
    assert!((pilot.xi_command() - status.target_xi).abs() < 1e-12 && pilot.xi_command() < 0.9, "{status:?}");
    println!("held at xi 1 at 30 m/s, then flown to xi {:.3} at {airspeed} m/s: {holds:?}", pilot.xi_command());
}
