//! Controller builds off the control loop ([`Builds::Threaded`]): a write that needs
//! one is answered in progress, the controller flying keeps flying until the new one
//! is swapped in, and a build that fails keeps it, with the reason.

use std::time::{Duration, Instant};

use autopilot::control::ControllerKind;
use autopilot::pilot::builds::worker::Builds;
use autopilot::pilot::{Autopilot, Observation};
use autopilot::vehicle::{names, CommandOutcome, ParamTable, Ticket, VehicleCommand};
use sim::Aircraft;

mod common;

const DT: f64 = 0.01;

fn pilot_at(airspeed: f64, altitude: f64, builds: Builds) -> (Autopilot, Observation) {
    let aircraft = Aircraft::default_aircraft();
    let trim = sim::trim(&aircraft, airspeed, altitude, 0.0, 0.0).expect("trim");
    let mut pilot = Autopilot::new(aircraft, ParamTable::with_defaults(), &trim).expect("autopilot");
    pilot.set_builds(builds);
    let obs = common::observation_at_trim(&trim, altitude);
    (pilot, obs)
}

fn set(pilot: &mut Autopilot, obs: &Observation, name: &str, value: f64) -> CommandOutcome {
    let index = pilot.params().index_of(name).expect("parameter");
    pilot.command(VehicleCommand::SetParam { index, value }, obs)
}

/// Steps the autopilot (holding the trim observation) until `ticket` is decided,
/// checking at every step that the controller flying is still `flying`. Returns
/// the outcome and the controller samples run meanwhile.
fn fly_until_decided(
    pilot: &mut Autopilot,
    obs: &mut Observation,
    ticket: Ticket,
    flying: ControllerKind,
) -> (CommandOutcome, u64) {
    let started = Instant::now();
    let mut samples = 0;
    loop {
        if let Some((t, outcome)) = pilot.poll_outcome() {
            assert_eq!(t, ticket);
            return (outcome, samples);
        }
        assert!(started.elapsed() < Duration::from_secs(120), "no final outcome");
        assert_eq!(pilot.controller_kind(), flying, "the old controller flies during the build");
        let out = pilot.step(obs, DT);
        samples += u64::from(out.ran_controller);
        obs.time_s += DT;
        // Paced roughly like a served vehicle at speed-up 10.
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn a_controller_switch_is_built_off_the_loop_and_swapped_in() {
    let (mut pilot, mut obs) = pilot_at(40.0, 5000.0, Builds::Threaded);
    assert_eq!(pilot.controller_kind(), ControllerKind::Mpc);
    let CommandOutcome::InProgress { ticket } = set(&mut pilot, &obs, names::CTRL_TYPE, 2.0) else {
        panic!("a tube build is answered in progress");
    };
    assert!(pilot.building());
    assert_eq!(pilot.params().get(names::CTRL_TYPE), Some(0.0), "the parameter changes with the swap");
    let (outcome, samples) = fly_until_decided(&mut pilot, &mut obs, ticket, ControllerKind::Mpc);
    assert_eq!(outcome, CommandOutcome::Accepted);
    assert!(samples > 0, "the MPC ran while the tube was built");
    // Swapped in at the sample the result arrived: the parameter says so now.
    assert_eq!(pilot.controller_kind(), ControllerKind::Tube);
    assert_eq!(pilot.params().get(names::CTRL_TYPE), Some(2.0));
    let solves_before = pilot.controller_stats().solves;
    for _ in 0..20 {
        pilot.step(&obs, DT);
        obs.time_s += DT;
    }
    assert!(pilot.controller_stats().solves > solves_before, "the tube flies, statistics carried over");
    assert!(pilot.controller_stats().solves >= samples);
}

#[test]
fn a_write_during_a_build_lets_it_land_and_joins_the_next() {
    let (mut pilot, mut obs) = pilot_at(40.0, 5000.0, Builds::Threaded);
    let CommandOutcome::InProgress { ticket: first } = set(&mut pilot, &obs, names::CTRL_TYPE, 2.0) else { panic!() };
    let CommandOutcome::InProgress { ticket: second } = set(&mut pilot, &obs, "CTRL_Q_H", 20.0) else { panic!() };
    let CommandOutcome::InProgress { ticket: third } = set(&mut pilot, &obs, "CTRL_Q_H", 30.0) else { panic!() };
    // The build under way is not thrown away: the tube lands first...
    let (outcome, _) = fly_until_decided(&mut pilot, &mut obs, first, ControllerKind::Mpc);
    assert_eq!(outcome, CommandOutcome::Accepted);
    assert_eq!(pilot.controller_kind(), ControllerKind::Tube);
    let q_h = pilot.params().index_of("CTRL_Q_H").expect("CTRL_Q_H");
    assert_eq!(pilot.params().value(q_h), pilot.params().descriptor(q_h).map(|d| d.default), "not yet built");
    assert!(pilot.building(), "the writes made meanwhile are built next");
    // ...then one more build decides both later writes.
    let (outcome, _) = fly_until_decided(&mut pilot, &mut obs, second, ControllerKind::Tube);
    assert_eq!(outcome, CommandOutcome::Accepted);
    assert_eq!(pilot.poll_outcome(), Some((third, CommandOutcome::Accepted)), "one build decided both");
    assert_eq!(pilot.controller_kind(), ControllerKind::Tube);
    assert_eq!(pilot.params().get("CTRL_Q_H"), Some(30.0));
    // (No check that nothing builds now: over two builds the held trim observation
    // trips the engine monitor, whose glide asks for a refit.)
}

/// At 2000 m, 40 m/s the tube's terminal set cannot be built (`docs/controllers.md`).
const NO_TUBE: (f64, f64) = (40.0, 2000.0);

#[test]
fn a_failed_build_keeps_the_controller_and_says_why() {
    let (mut pilot, mut obs) = pilot_at(NO_TUBE.0, NO_TUBE.1, Builds::Threaded);
    let CommandOutcome::InProgress { ticket } = set(&mut pilot, &obs, names::CTRL_TYPE, 2.0) else { panic!() };
    let (outcome, _) = fly_until_decided(&mut pilot, &mut obs, ticket, ControllerKind::Mpc);
    let CommandOutcome::Failed { reason } = outcome else { panic!("expected Failed, got {outcome:?}") };
    assert!(reason.starts_with("CTRL_TYPE refused: "), "{reason}");
    assert_eq!(pilot.controller_kind(), ControllerKind::Mpc);
    assert_eq!(pilot.params().get(names::CTRL_TYPE), Some(0.0));
}

#[test]
fn inline_builds_decide_at_the_request() {
    let (mut pilot, obs) = pilot_at(40.0, 5000.0, Builds::Inline);
    assert_eq!(set(&mut pilot, &obs, names::CTRL_TYPE, 2.0), CommandOutcome::Accepted);
    assert_eq!(pilot.controller_kind(), ControllerKind::Tube);
    let (mut pilot, obs) = pilot_at(NO_TUBE.0, NO_TUBE.1, Builds::Inline);
    let outcome = set(&mut pilot, &obs, names::CTRL_TYPE, 2.0);
    assert!(matches!(outcome, CommandOutcome::Denied { .. }), "{outcome:?}");
    assert_eq!(pilot.controller_kind(), ControllerKind::Mpc);
}

/// How long the builds take (printed; `--ignored --nocapture`): the numbers behind
/// running them off the loop.
#[test]
#[ignore]
fn build_times() {
    use autopilot::control::ControllerSettings;
    use autopilot::pilot::builds::worker::{build, BuildRequest, ModelSource};
    let aircraft = Aircraft::default_aircraft();
    for kind in [ControllerKind::Mpc, ControllerKind::Tube, ControllerKind::Rmpc, ControllerKind::Lqr] {
        for (airspeed_mps, altitude_m) in [(40.0, 5000.0), (45.0, 5000.0), (40.0, 5100.0)] {
            let request = BuildRequest {
                generation: 0,
                kind,
                settings: ControllerSettings::default(),
                model: ModelSource::Refit { airspeed_mps, altitude_m },
                mpc_fallback: false,
            };
            let started = Instant::now();
            let ok = build(&request, &aircraft).is_ok();
            println!("{kind:?} refit at {airspeed_mps} m/s {altitude_m} m: {:.3} s ok {ok}", started.elapsed().as_secs_f64());
        }
    }
}

#[test]
fn a_refit_is_built_while_the_old_model_flies() {
    let (mut pilot, mut obs) = pilot_at(40.0, 5000.0, Builds::Threaded);
    assert_eq!(set(&mut pilot, &obs, names::CTRL_TYPE, 2.0), CommandOutcome::InProgress { ticket: Ticket(0) });
    fly_until_decided(&mut pilot, &mut obs, Ticket(0), ControllerKind::Mpc);
    assert_eq!(pilot.command(VehicleCommand::SetAirspeed { airspeed_mps: 45.0 }, &obs), CommandOutcome::Accepted);
    // The reference slews at ARSPD_RATE_MAX (0.3 m/s^2): 3 m/s, the refit distance, in 10 s.
    let started = Instant::now();
    let mut saw_build = false;
    while pilot.lpv().airspeed < 42.9 {
        assert!(started.elapsed() < Duration::from_secs(120), "no refit");
        if pilot.building() {
            saw_build = true;
            assert_eq!(pilot.lpv().airspeed, 40.0, "the model fitted at 40 m/s flies during the refit");
        }
        // The engine delivers what is commanded (ESC telemetry), so the held
        // observation does not read as an engine failure and a glide.
        obs.throttle_applied = pilot.step(&obs, DT).command.throttle;
        obs.time_s += DT;
        std::thread::sleep(Duration::from_micros(200));
    }
    assert!(saw_build, "the refit ran on the builder");
    assert_eq!(pilot.controller_kind(), ControllerKind::Tube, "refitted, same controller");
    assert!(pilot.poll_outcome().is_none(), "a refit answers nobody");
}
