//! One vehicle loop: a mission, and a bare controller's scenario with its morph ramp,
//! input offset and fault, flown by `morphsim serve`'s driver (in lockstep, commands
//! through the bridge's channels), by `morphsim fly` and by `morphsim sweep` are the
//! same trajectory, bit for bit; paced, a command is answered when it arrives and
//! flies from the next step, as in lockstep.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use autopilot::control::ControllerKind;
use autopilot::vehicle::{CommandOutcome, FlightMode, Vehicle, VehicleCommand};
use missions::Scenario;
use morphsim::flight::{served_setup, Ending, FlightSetup, Preset};
use morphsim::pacing::{self, Pacing};
use morphsim::sweep::Sweep;
use morphsim::vehicle::{SimVehicle, VehicleSetup};
use sim::Aircraft;

#[test]
fn served_in_lockstep_and_headless_fly_the_same_trajectory() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/rectangle-morph.toml");
    let mut sc = Scenario::from_file(&path).unwrap();
    // Through the speed change, the first waypoint and into the first turn.
    sc.duration_s = 90.0;
    // A sample at every integration step, to compare step for step.
    sc.integration.output_step_s = sc.integration.step_s;
    let aircraft = Aircraft::default_aircraft();
    let headless = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap().fly(ControllerKind::Mpc).unwrap();
    assert_eq!(headless.ending, Ending::Completed);

    // As `serve --scenario` builds it; AUTO is asked over the link, as a GCS would.
    let mut served = SimVehicle::new(VehicleSetup::from_scenario(aircraft, &sc)).unwrap();
    let (link, mut end) = mavlink_bridge::vehicle_link(served.telemetry(), served.params().clone());
    let mut auto = link.submit(VehicleCommand::SetMode(FlightMode::Auto)).unwrap();
    let stop = AtomicBool::new(false);
    let chunk = 1000u64;
    let mut compared = 0;
    for k in (chunk..headless.samples.len() as u64).step_by(chunk as usize) {
        pacing::run(&mut served, &mut end, Pacing::Lockstep { steps: chunk }, &stop);
        if k == chunk {
            assert_eq!(auto.try_recv(), Ok(CommandOutcome::Accepted));
        }
        let expected = &headless.samples[k as usize];
        assert_eq!(served.time_s(), expected.time_s);
        assert_eq!(served.world().truth(), expected.state, "at {} s", expected.time_s);
        assert_eq!(served.plant().controls().elevator, expected.elevator);
        assert_eq!(served.plant().xi(), expected.xi);
        compared += 1;
    }
    assert_eq!(compared, 9);
    let last = headless.samples.last().unwrap();
    assert!(last.state.north > 2000.0 && last.state.airspeed > 44.0, "it flew the mission: {:?}", last.state);
}

#[test]
fn a_bare_controller_flies_the_same_flight_from_fly_sweep_and_serve() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/paper/robustness-check.toml");
    let mut text = std::fs::read_to_string(path).unwrap();
    // Every table the vehicle plays: the morph ramp and disturbance are the file's.
    text.push_str(
        "\n[[input_offset]]\nstart_s = 12.0\nend_s = 14.0\nelevator_deg = -1.0\nthrottle_pct = 5.0\n\
         [[fault]]\nat_s = 20.0\nkind = \"throttle_loss\"\nfraction = 0.6\n",
    );
    let mut sc = Scenario::from_toml_str(&text, "robustness-check+").unwrap();
    sc.duration_s = 30.0;
    sc.integration.output_step_s = sc.integration.step_s;
    let aircraft = Aircraft::default_aircraft();
    let kind = ControllerKind::Tube;
    let headless = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap().fly(kind).unwrap();
    assert_eq!(headless.ending, Ending::Completed);

    let sweep = Sweep::new(&sc, Vec::new(), 1, &[kind], &aircraft, 1, Preset::Default).unwrap();
    let (_, swept) = sweep.fly(&sweep.plans[0], &mut ());
    let (_, swept) = swept.expect("the sweep flew it");
    assert_eq!(swept.samples.len(), headless.samples.len());
    for (a, b) in swept.samples.iter().zip(&headless.samples) {
        assert_eq!((a.time_s, a.state, a.elevator, a.throttle, a.xi), (b.time_s, b.state, b.elevator, b.throttle, b.xi));
    }

    let mut served = SimVehicle::new(served_setup(&aircraft, &sc, Some(kind)).unwrap()).unwrap();
    let (link, mut end) = mavlink_bridge::vehicle_link(served.telemetry(), served.params().clone());
    // A bare controller takes no mode: it says so instead of flying something else.
    let mut mode = link.submit(VehicleCommand::SetMode(FlightMode::Guided)).unwrap();
    let stop = AtomicBool::new(false);
    let chunk = 250u64;
    let mut compared = 0;
    for k in (chunk..headless.samples.len() as u64).step_by(chunk as usize) {
        pacing::run(&mut served, &mut end, Pacing::Lockstep { steps: chunk }, &stop);
        if k == chunk {
            assert!(matches!(mode.try_recv(), Ok(CommandOutcome::Denied { .. })));
        }
        let expected = &headless.samples[k as usize];
        assert_eq!(served.time_s(), expected.time_s);
        assert_eq!(served.world().truth(), expected.state, "at {} s", expected.time_s);
        assert_eq!(
            (served.plant().controls().elevator, served.plant().controls().throttle),
            (expected.elevator, expected.throttle)
        );
        assert_eq!(served.plant().xi(), expected.xi);
        compared += 1;
    }
    assert_eq!(compared, 12);
    // The ramp, the offset and the fault all acted: xi moved, the engine was capped.
    let last = headless.samples.last().unwrap();
    assert!(last.xi > 0.4, "xi {}", last.xi);
    assert!(headless.samples.iter().filter(|s| s.time_s > 21.0).all(|s| s.throttle <= 0.6 + 1e-12));
    assert!(headless.notices.notices.iter().any(|n| n.text.contains("thr max 60%")), "{:?}", headless.notices);
}

/// The served vehicle with a long step (half a second of wall time at speed-up 1), so
/// that a command can be seen to arrive, and be answered, inside one wait between
/// steps. Records the steps taken when each command came and the truth after each step.
struct LongSteps {
    inner: SimVehicle,
    steps: Arc<AtomicU64>,
    commanded_after: Vec<u64>,
    truth: Vec<sim::State>,
}

const LONG_STEP_S: f64 = 0.5;
const INNER_STEPS: usize = 10;

impl Vehicle for LongSteps {
    fn command(&mut self, command: VehicleCommand) -> CommandOutcome {
        self.commanded_after.push(self.steps.load(Ordering::SeqCst));
        self.inner.command(command)
    }
    fn step(&mut self) {
        // A control period per step, so each step flies the controller's answer.
        for _ in 0..INNER_STEPS {
            self.inner.step();
        }
        self.truth.push(self.inner.world().truth());
        self.steps.fetch_add(1, Ordering::SeqCst);
    }
    fn step_s(&self) -> f64 {
        LONG_STEP_S
    }
    fn telemetry(&self) -> autopilot::vehicle::VehicleTelemetry {
        self.inner.telemetry()
    }
    fn params(&self) -> &autopilot::vehicle::ParamTable {
        self.inner.params()
    }
}

fn long_steps() -> LongSteps {
    let inner = SimVehicle::new(VehicleSetup::paper(Aircraft::default_aircraft())).unwrap();
    LongSteps { inner, steps: Arc::default(), commanded_after: Vec::new(), truth: Vec::new() }
}

const NEW_AIRSPEED: VehicleCommand = VehicleCommand::SetAirspeed { airspeed_mps: 42.0 };

#[test]
fn a_paced_vehicle_answers_a_command_when_it_arrives_and_flies_it_from_the_next_step() {
    let mut paced = long_steps();
    let steps = paced.steps.clone();
    let (link, mut end) = mavlink_bridge::vehicle_link(paced.telemetry(), paced.params().clone());
    let stop = Arc::new(AtomicBool::new(false));
    let vehicle_stop = stop.clone();
    let thread = std::thread::spawn(move || {
        pacing::run(&mut paced, &mut end, Pacing::Paced { speedup: 1.0 }, &vehicle_stop);
        paced
    });
    // The loop steps at once, then waits half a second for the next step.
    while steps.load(Ordering::SeqCst) == 0 {
        std::thread::sleep(Duration::from_millis(1));
    }
    let sent = Instant::now();
    let reply = link.submit(NEW_AIRSPEED).unwrap();
    let outcome = reply.blocking_recv().unwrap();
    let waited = sent.elapsed();
    let steps_at_reply = steps.load(Ordering::SeqCst);
    while steps.load(Ordering::SeqCst) < 3 {
        std::thread::sleep(Duration::from_millis(5));
    }
    stop.store(true, Ordering::SeqCst);
    let paced = thread.join().unwrap();
    assert_eq!(outcome, CommandOutcome::Accepted);
    assert_eq!(paced.commanded_after, [1], "carried out between the first step and the second");
    // Sent right after the first step: waiting for the second would take 0.5 s.
    assert_eq!(steps_at_reply, 1, "answered before the next step");
    assert!(waited < Duration::from_secs_f64(LONG_STEP_S / 2.0), "answered in {waited:?}, not at the next step");

    // The same command after the same step, in lockstep: the same flight, bit for bit.
    let mut stepped = long_steps();
    let (link, mut end) = mavlink_bridge::vehicle_link(stepped.telemetry(), stepped.params().clone());
    let never = AtomicBool::new(false);
    pacing::run(&mut stepped, &mut end, Pacing::Lockstep { steps: 1 }, &never);
    let mut reply = link.submit(NEW_AIRSPEED).unwrap();
    pacing::run(&mut stepped, &mut end, Pacing::Lockstep { steps: 2 }, &never);
    assert_eq!(reply.try_recv(), Ok(CommandOutcome::Accepted));
    assert_eq!(stepped.commanded_after, [1]);
    assert_eq!(paced.truth[..3], stepped.truth[..]);
    let unchanged = long_steps_without_the_command();
    assert_eq!(paced.truth[0], unchanged[0], "the first step flew before the command");
    assert_ne!(paced.truth[2], unchanged[2], "the command changed the flight");
}

fn long_steps_without_the_command() -> Vec<sim::State> {
    let mut vehicle = long_steps();
    for _ in 0..3 {
        vehicle.step();
    }
    vehicle.truth
}
