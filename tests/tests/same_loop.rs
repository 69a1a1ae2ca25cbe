//! One vehicle loop: a mission flown by `morphsim serve`'s driver (in lockstep,
//! commands through the bridge's channels) and by `morphsim fly` is the same
//! trajectory, bit for bit.

use std::sync::atomic::AtomicBool;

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
