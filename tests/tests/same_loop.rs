//! One vehicle loop: a mission flown by `morphsim serve`'s driver (in lockstep,
//! commands through the bridge's channels) and by `morphsim fly` is the same
//! trajectory, bit for bit; paced, a command is answered when it arrives and flies
//! from the next step, as in lockstep.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use autopilot::control::ControllerKind;
use autopilot::vehicle::{CommandOutcome, FlightMode, Vehicle, VehicleCommand};
use missions::Scenario;
use morphsim::flight::{Ending, FlightSetup, Preset};
use morphsim::pacing::{self, Pacing};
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
