//! Injected faults, each with its documented behaviour: the
//! controller flies on within bounds, falls back, or declares an emergency, and
//! nothing panics. The served vehicle (plant + autopilot through the `Vehicle`
//! contract) is driven as the bridge drives it; MAV_CMD_INJECT_FAILURE goes
//! through the bridge's translation; headless flights schedule `[[fault]]`s.

use autopilot::control::ControllerKind;
use autopilot::pilot::protection::glide::GlideSpeed;
use autopilot::vehicle::{names, CommandOutcome, Notice, Severity, SystemHealth, Vehicle, VehicleCommand, VehicleTelemetry};
use mavlink::dialects::ardupilotmega::MavResult;
use mavlink_bridge::translate::{translate, Action};
use mavlink_bridge::wire::RawCommand;
use missions::Scenario;
use morphsim::flight::{FlightSetup, Preset};
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

fn vehicle_at(altitude_m: f64, airspeed_mps: f64, xi: f64) -> SimVehicle {
    let setup = VehicleSetup { altitude_m, airspeed_mps, xi, ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    SimVehicle::new(setup).unwrap()
}

fn set(v: &mut SimVehicle, name: &str, value: f64) -> CommandOutcome {
    let index = v.params().index_of(name).unwrap();
    v.command(VehicleCommand::SetParam { index, value })
}

/// Extremes of the plant's truth over a stretch of flight and the notices raised in it.
#[derive(Debug)]
struct Track {
    altitude: (f64, f64),
    airspeed: (f64, f64),
    notices: Vec<Notice>,
}

impl Track {
    fn says(&self, severity: Severity, text: &str) -> bool {
        self.notices.iter().any(|n| n.severity == severity && n.text.contains(text))
    }
}

fn fly(v: &mut SimVehicle, seconds: f64) -> Track {
    let mut t =
        Track { altitude: (f64::INFINITY, f64::NEG_INFINITY), airspeed: (f64::INFINITY, f64::NEG_INFINITY), notices: Vec::new() };
    for _ in 0..(seconds / STEP_S).round() as usize {
        v.step();
        let s = v.plant().state();
        t.altitude = (t.altitude.0.min(s.altitude), t.altitude.1.max(s.altitude));
        t.airspeed = (t.airspeed.0.min(s.airspeed), t.airspeed.1.max(s.airspeed));
        while let Some(n) = v.poll_notice() {
            t.notices.push(n);
        }
    }
    println!("{t:?}");
    t
}

/// The paper's periodic disturbance (100 N on lift and drag, 100 N m, 6.28 s) switched on.
fn disturb(v: &mut SimVehicle) {
    assert_eq!(set(v, "SIM_DIST_ENABLE", 1.0), CommandOutcome::Accepted);
}

/// Stuck at trim, the elevator leaves the MPC only the throttle. At the paper's
/// point the short wing flies 1.3 deg below its stall angle, so the paper's
/// periodic disturbance pitches it past the stall again and again (measured:
/// stalls of 1.1..1.9 s, alpha up to 11.8 deg against 10.8; 4996.8..5011.6 m,
/// 37.1..44.5 m/s over 120 s). The vehicle flies on (no model-limit reset, no
/// departure) and says so: every stall is a CRITICAL notice. The elevator never moves.
#[test]
fn elevator_stuck_flies_on_throttle_alone() {
    let mut v = vehicle_at(5000.0, 40.0, 0.0);
    let elevator = v.plant().controls().elevator;
    assert_eq!(set(&mut v, names::SIM_FLT_ELEV, 1.0), CommandOutcome::Accepted);
    disturb(&mut v);
    let t = fly(&mut v, 120.0);
    assert_eq!(v.plant().controls().elevator, elevator, "stuck");
    assert_eq!(v.resets(), 0);
    assert!(t.altitude.0 > 4980.0 && t.altitude.1 < 5020.0, "{t:?}");
    assert!(t.airspeed.0 > 36.0 && t.airspeed.1 < 46.0, "{t:?}");
    assert!(t.says(Severity::Warning, "elev stuck"));
    assert!(t.says(Severity::Critical, "STALL: AoA"), "the stalls are announced: {t:?}");
    assert!(!t.says(Severity::Critical, "DEPARTURE"), "{t:?}");
}

/// Half the travel (+-20 deg; the short wing's trim needs -15.4 deg) is enough:
/// the MPC, which does not know of the limit, flies through the disturbance.
#[test]
fn elevator_limited_flies_on() {
    let mut v = vehicle_at(5000.0, 40.0, 0.0);
    assert_eq!(set(&mut v, names::SIM_FLT_ELEV_FR, 0.5), CommandOutcome::Accepted);
    assert_eq!(set(&mut v, names::SIM_FLT_ELEV, 2.0), CommandOutcome::Accepted);
    disturb(&mut v);
    let t = fly(&mut v, 120.0);
    let half = 0.5 * 40f64.to_radians();
    assert!(v.plant().controls().elevator.abs() <= half + 1e-12);
    assert_eq!(v.resets(), 0);
    assert!(t.altitude.0 > 4995.0 && t.altitude.1 < 5005.0, "{t:?}");
    assert!(t.airspeed.0 > 39.0 && t.airspeed.1 < 41.0, "{t:?}");
}

/// Thrust lost at cruise: the autopilot sees the applied throttle fall short of
/// its command, announces the engine failure (CRITICAL, health Critical), morphs
/// to the best-glide shape (the long wing) and glides (home in reach: at the
/// minimum-sink airspeed of the shape it has), giving up the altitude; the underspeed
/// protection stands aside. The flight goes on (no reset) while it sinks, alpha
/// below the stall angle. The engine back: announced, and the reference returns to
/// the targets (5000 m, 40 m/s), climbing at the climb-rate limit.
#[test]
fn throttle_loss_glides_and_recovers() {
    let a = Aircraft::default_aircraft();
    let mut v = vehicle_at(5000.0, 40.0, 0.0);
    fly(&mut v, 5.0);
    assert_eq!(set(&mut v, names::SIM_FLT_THR_MAX, 0.0), CommandOutcome::Accepted);
    let t = fly(&mut v, 120.0);
    assert!(v.plant().controls().throttle < 1e-9, "no thrust");
    assert!(t.says(Severity::Critical, "Engine failure"), "{:?}", t.notices);
    assert!(t.says(Severity::Warning, "Altitude not held"), "{:?}", t.notices);
    assert_eq!(v.telemetry().health, SystemHealth::Critical);
    assert!(
        v.autopilot().expect("the autopilot flies").engine_failed() && !v.autopilot().expect("the autopilot flies").underspeed()
    );
    assert_eq!(v.resets(), 0);
    assert!(t.altitude.0 < 4850.0, "it sinks: {t:?}");
    let xi = v.plant().xi();
    assert!(xi > 0.99, "morphed to the long wing: xi {xi}");
    let h = v.plant().state().altitude;
    assert!(t.airspeed.0 > sim::stall::stall_speed_1g(&a, h, 1.0), "{t:?}");
    assert!(v.plant().state().alpha < sim::stall::stall_alpha(&a, xi));
    // Home is under it, in reach: the minimum-sink airspeed.
    let margin = v.autopilot().expect("the autopilot flies").params().read(names::STALL_MARGIN);
    let slow = autopilot::pilot::protection::glide::airspeed_for(&a, h, xi, margin, GlideSpeed::MinSink);
    assert!((v.plant().state().airspeed - slow).abs() < 3.0, "near min sink {slow}: {t:?}");
    assert_eq!(set(&mut v, names::SIM_FLT_THR_MAX, 1.0), CommandOutcome::Accepted);
    let low = v.plant().state().altitude;
    let t = fly(&mut v, 120.0);
    assert!(t.says(Severity::Notice, "Engine restored"), "{:?}", t.notices);
    assert!(t.says(Severity::Notice, "Morphing back to xi 0.00"), "{:?}", t.notices);
    assert_eq!(v.telemetry().health, SystemHealth::Nominal);
    let tel = v.telemetry();
    assert_eq!(tel.setpoints.altitude_amsl_m, 5000.0);
    assert!((tel.airspeed_mps - 40.0).abs() < 1.0 && tel.altitude_amsl_m > low + 150.0, "{tel:?}");
}

/// The morph actuator jams mid-morph: the autopilot sees xi stay put against its
/// command, says so (CRITICAL) and reports Critical health; the controller keeps
/// scheduling on the measured xi and flies on; when the jam clears xi follows.
#[test]
fn morph_jam_is_noticed_and_flown_through() {
    let mut v = vehicle_at(5000.0, 40.0, 0.0);
    assert_eq!(v.command(VehicleCommand::SetXi { xi: 1.0 }), CommandOutcome::Accepted);
    fly(&mut v, 10.0);
    assert_eq!(set(&mut v, names::SIM_FLT_MORPH, 1.0), CommandOutcome::Accepted);
    let jammed_at = v.plant().xi();
    let t = fly(&mut v, 30.0);
    assert_eq!(v.plant().xi(), jammed_at);
    assert!(t.says(Severity::Critical, "Morph actuator stuck"), "{:?}", t.notices);
    assert!(v.autopilot().expect("the autopilot flies").morph_jammed());
    assert_eq!(v.telemetry().health, SystemHealth::Critical);
    assert_eq!(v.telemetry().xi_cmd, 1.0, "the command stands");
    assert!(t.altitude.0 > 4998.0 && t.altitude.1 < 5002.0, "{t:?}");
    assert_eq!(v.resets(), 0);
    assert_eq!(set(&mut v, names::SIM_FLT_MORPH, 0.0), CommandOutcome::Accepted);
    let t = fly(&mut v, 30.0);
    assert!(t.says(Severity::Notice, "following again"), "{:?}", t.notices);
    assert!((v.plant().xi() - 1.0).abs() < 1e-9);
    assert_eq!(v.telemetry().health, SystemHealth::Nominal);
}

/// Every QP fails: the fallback chain runs (shifted plan, then trim) and counts;
/// after `CTRL_FB_MAX` (20) samples without a solution the autopilot declares
/// the emergency: LQR flies (CTRL_TYPE reads 3), CRITICAL notice, Critical health.
/// Writing CTRL_TYPE again is the operator's way back.
#[test]
fn solver_failure_falls_back_then_declares_the_emergency() {
    let mut v = vehicle_at(5000.0, 40.0, 0.0);
    disturb(&mut v);
    assert_eq!(set(&mut v, names::SIM_FLT_SOLVER, 1.0), CommandOutcome::Accepted);
    let t = fly(&mut v, 1.5);
    let tel = v.telemetry();
    assert_eq!(tel.controller, ControllerKind::Mpc, "still falling back");
    assert!(tel.ctrl_fail_count >= 15, "counted: {}", tel.ctrl_fail_count);
    assert!(t.says(Severity::Warning, "Controller fallback"));
    let t = fly(&mut v, 60.0);
    let tel = v.telemetry();
    assert_eq!(tel.controller, ControllerKind::Lqr);
    assert!(v.autopilot().expect("the autopilot flies").controller_emergency());
    assert_eq!(v.params().get(names::CTRL_TYPE), Some(3.0));
    assert_eq!(tel.health, SystemHealth::Critical);
    assert!(t.says(Severity::Critical, "Controller emergency"), "{:?}", t.notices);
    assert!(t.altitude.0 > 4995.0 && t.altitude.1 < 5005.0, "the LQR holds: {t:?}");
    assert_eq!(v.resets(), 0);
    // Solver healed, the operator selects the MPC again.
    assert_eq!(set(&mut v, names::SIM_FLT_SOLVER, 0.0), CommandOutcome::Accepted);
    assert_eq!(set(&mut v, names::CTRL_TYPE, 0.0), CommandOutcome::Accepted);
    let fails = v.telemetry().ctrl_fail_count;
    fly(&mut v, 10.0);
    let tel = v.telemetry();
    assert_eq!((tel.controller, tel.health, tel.ctrl_fail_count), (ControllerKind::Mpc, SystemHealth::Nominal, fails));
}

/// Noise on every measured state (0.5 m/s, 0.2 deg, 0.2 deg, 0.5 deg/s, 2 m):
/// the truth stays within bounds (measured over 60 s: 4993.2..5000.2 m,
/// 39.55..40.48 m/s), the controller did see the noise, and the run replays bit for bit.
#[test]
fn sensor_noise_flies_on_and_replays() {
    let noisy = || {
        let mut v = vehicle_at(5000.0, 40.0, 0.0);
        for (name, value) in [
            (names::SIM_ARSPD_RND, 0.5),
            (names::SIM_AOA_RND_DEG, 0.2),
            (names::SIM_ATT_RND_DEG, 0.2),
            (names::SIM_GYR_RND_DPS, 0.5),
            (names::SIM_BARO_RND, 2.0),
        ] {
            assert_eq!(set(&mut v, name, value), CommandOutcome::Accepted);
        }
        let t = fly(&mut v, 60.0);
        (v, t)
    };
    let (a, t) = noisy();
    assert!(t.altitude.0 > 4985.0 && t.altitude.1 < 5010.0, "{t:?}");
    assert!(t.airspeed.0 > 39.0 && t.airspeed.1 < 41.0, "{t:?}");
    assert_eq!(a.resets(), 0);
    let (b, _) = noisy();
    assert_eq!(a.plant().state(), b.plant().state(), "seeded: replays");
    let exact = {
        let mut v = vehicle_at(5000.0, 40.0, 0.0);
        fly(&mut v, 60.0);
        v
    };
    assert_ne!(a.plant().state(), exact.plant().state(), "the controller did see noise");
}

fn inject(v: &mut SimVehicle, unit: f32, kind: f32, instance: f32) -> Result<CommandOutcome, Action> {
    let cmd = RawCommand::long(420, [unit, kind, instance, f32::NAN, f32::NAN, f32::NAN, f32::NAN]);
    match translate(&cmd, &v.telemetry(), v.params(), mavlink_bridge::Identity::ArdupilotPlane) {
        Action::Vehicle(c) => Ok(v.command(c)),
        other => Err(other),
    }
}

/// MAV_CMD_INJECT_FAILURE, as the bridge translates it, reaches the same
/// parameters: refused until SIM_FAIL_EN is 1, then motor off loses thrust and
/// servo 2 STUCK sticks the elevator; units without a mapping are UNSUPPORTED.
#[test]
fn inject_failure_reaches_the_plant() {
    let mut v = vehicle_at(5000.0, 40.0, 0.0);
    assert!(matches!(inject(&mut v, 101.0, 1.0, 0.0), Err(Action::Reply(MavResult::MAV_RESULT_DENIED, Some(_)))));
    assert_eq!(set(&mut v, names::SIM_FAIL_EN, 1.0), CommandOutcome::Accepted);
    assert_eq!(inject(&mut v, 101.0, 1.0, 0.0), Ok(CommandOutcome::Accepted));
    assert_eq!(inject(&mut v, 102.0, 2.0, 2.0), Ok(CommandOutcome::Accepted));
    fly(&mut v, 2.0);
    assert_eq!(v.plant().faults().throttle_max, 0.0);
    assert_eq!(v.plant().faults().elevator, sim::ElevatorFault::Stuck);
    assert!(matches!(inject(&mut v, 105.0, 1.0, 0.0), Err(Action::Reply(MavResult::MAV_RESULT_UNSUPPORTED, Some(_)))));
    assert_eq!(inject(&mut v, 101.0, 0.0, 0.0), Ok(CommandOutcome::Accepted));
    assert_eq!(v.plant().faults().throttle_max, 1.0);
}

/// The deadline monitor counts control steps over their wall budget, the sample
/// time over the pace: at an absurd pace (budget 0.1 ns) every step misses, at a
/// crawl (budget 1e5 s) none does. Both are far from any real step time, so the
/// test cannot flake; telemetry carries the count and the load.
#[test]
fn deadline_misses_are_counted_and_reported() {
    let steps = |pace: f64| {
        let mut v = vehicle_at(5000.0, 40.0, 0.0);
        v.set_pace(pace);
        fly(&mut v, 3.0);
        (v.deadline_stats(), v.telemetry())
    };
    let (fast, tel): (_, VehicleTelemetry) = steps(1e9);
    assert_eq!(fast.steps, 30, "one control step per 0.1 s");
    assert_eq!(fast.misses, 30);
    assert_eq!(tel.ctrl_deadline_misses, 30);
    assert!(tel.ctrl_load > 1.0 && fast.max_load >= tel.ctrl_load);
    assert!(fast.p50_s > 0.0 && fast.p99_s >= fast.p50_s && fast.max_s >= fast.p99_s.min(fast.max_s));
    let (slow, tel) = steps(1e-6);
    assert_eq!((slow.steps, slow.misses, tel.ctrl_deadline_misses), (30, 0, 0));
    assert!(tel.ctrl_load < 1e-3);
}

/// A headless flight schedules faults from the scenario: the bare MPC falls back
/// on every sample once its solver fails; a mission flight's autopilot declares
/// the emergency and finishes on the LQR.
#[test]
fn scenario_faults_in_headless_flights() {
    let text =
        "name = \"solver\"\nduration_s = 20.0\ncontrollers = [\"mpc\"]\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n\
                [[fault]]\nat_s = 10.0\nkind = \"solver_failure\"\n";
    let sc = Scenario::from_toml_str(text, "solver.toml").unwrap();
    let aircraft = Aircraft::default_aircraft();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    let rec = setup.fly(ControllerKind::Mpc).unwrap();
    assert_eq!(rec.fallbacks, 100, "10 s at 0.1 s after the fault");
    assert!(!rec.emergency);
    let summary = morphsim::summary::summarise(&rec, &sc);
    assert_eq!(summary.solver.fallbacks, 100);
    assert_eq!(summary.solver.deadline_us, 1e5);

    let mission = format!(
        "{text}[[mission_item]]\nkind = \"loiter_unlimited\"\nlat_deg = 47.397742\nlon_deg = 8.545594\naltitude_m = 5000.0\nradius_m = 500.0\n"
    );
    let sc = Scenario::from_toml_str(&mission, "mission.toml").unwrap();
    let setup = FlightSetup::new(&sc, &aircraft, 1, Preset::Default).unwrap();
    let rec = setup.fly(ControllerKind::Mpc).unwrap();
    assert!(rec.emergency, "declared");
    assert_eq!(rec.fallbacks, 20, "CTRL_FB_MAX samples, then the LQR");
    assert!(matches!(rec.ending, morphsim::flight::Ending::Completed));
}
