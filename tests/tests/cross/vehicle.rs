//! The served vehicle without the network: plant + autopilot through the
//! same `Vehicle` contract the MAVLink bridge drives.

use autopilot::vehicle::{names, CommandOutcome, FlightMode, GuidedTarget, Vehicle, VehicleCommand};
use morphsim::vehicle::{SimVehicle, VehicleSetup, STEP_S};
use sim::Aircraft;

fn vehicle() -> SimVehicle {
    SimVehicle::new(VehicleSetup::paper(Aircraft::default_aircraft())).unwrap()
}

/// Steps `seconds`, returning the largest |altitude - target| seen.
fn fly(v: &mut SimVehicle, seconds: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for _ in 0..(seconds / STEP_S).round() as usize {
        v.step();
        let t = v.telemetry();
        worst = worst.max((t.altitude_amsl_m - t.setpoints.altitude_amsl_m).abs());
    }
    worst
}

fn param(v: &SimVehicle, name: &str) -> usize {
    v.params().index_of(name).unwrap()
}

#[test]
fn guided_climb_speed_change_and_morph() {
    let mut v = vehicle();
    assert_eq!(v.telemetry().mode, FlightMode::Cruise);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Guided)), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetAltitudeAmsl { altitude_m: 5050.0 }), CommandOutcome::Accepted);
    fly(&mut v, 90.0);
    let t = v.telemetry();
    assert!((t.altitude_amsl_m - 5050.0).abs() < 1.0, "altitude {}", t.altitude_amsl_m);
    assert!((t.airspeed_mps - 40.0).abs() < 0.5);

    assert_eq!(v.command(VehicleCommand::SetAirspeed { airspeed_mps: 45.0 }), CommandOutcome::Accepted);
    fly(&mut v, 60.0);
    let t = v.telemetry();
    assert!((t.airspeed_mps - 45.0).abs() < 0.5, "airspeed {}", t.airspeed_mps);
    assert!((t.altitude_amsl_m - 5050.0).abs() < 1.0);

    assert_eq!(v.command(VehicleCommand::SetXi { xi: 1.0 }), CommandOutcome::Accepted);
    let worst = fly(&mut v, 40.0);
    let t = v.telemetry();
    assert!((t.xi - 1.0).abs() < 1e-9, "xi {}", t.xi);
    assert!(worst < 2.0, "altitude stayed within {worst} m of its setpoint through the morph");
    assert_eq!(t.ctrl_fail_count, 0);
    assert!(t.ctrl_fast_path_share > 0.5, "share of steps on the fast path {}", t.ctrl_fast_path_share);
}

fn guided(lat_deg: f64, lon_deg: f64) -> GuidedTarget {
    GuidedTarget { lat_deg, lon_deg, altitude_amsl_m: None, loiter_radius_m: None, enter_guided: true }
}

fn fly_to(lat_deg: f64, lon_deg: f64, altitude_amsl_m: Option<f64>, enter_guided: bool) -> VehicleCommand {
    VehicleCommand::FlyTo(GuidedTarget { altitude_amsl_m, enter_guided, ..guided(lat_deg, lon_deg) })
}

#[test]
fn refusals_name_the_limit_and_change_nothing() {
    let mut v = vehicle();
    let before = v.telemetry().setpoints;
    for cmd in [
        VehicleCommand::SetAltitudeAmsl { altitude_m: 50_000.0 },
        VehicleCommand::SetAltitudeAmsl { altitude_m: f64::NAN },
        VehicleCommand::SetAirspeed { airspeed_mps: 30.0 },
        VehicleCommand::SetAirspeed { airspeed_mps: f64::INFINITY },
        VehicleCommand::SetXi { xi: 1.5 },
        VehicleCommand::SetMode(FlightMode::Auto),
        fly_to(47.4, 8.58, Some(50_000.0), true),
        fly_to(47.4, 8.58, Some(f64::NAN), true),
        fly_to(f64::NAN, 8.58, None, true),
        fly_to(91.0, 8.58, None, true),
        fly_to(47.4, 181.0, None, true),
        // 150 km east of home: beyond GUIDED_DISTANCE_MAX_M.
        fly_to(47.4, 10.55, None, true),
        fly_to(47.4, 8.58, None, false),
        VehicleCommand::FlyTo(GuidedTarget { loiter_radius_m: Some(1e6), ..guided(47.4, 8.58) }),
        VehicleCommand::FlyTo(GuidedTarget { loiter_radius_m: Some(f64::NAN), ..guided(47.4, 8.58) }),
    ] {
        let outcome = v.command(cmd.clone());
        assert!(outcome.reason().is_some_and(|r| !r.is_empty()), "{cmd:?} -> {outcome:?}");
        assert_eq!(v.telemetry().setpoints, before, "{cmd:?} changed the setpoints");
        assert_eq!(v.telemetry().mode, FlightMode::Cruise, "{cmd:?} changed the mode");
    }
    // 8000 m needs more than the 40 m/s flown: said of the altitude.
    let outcome = v.command(VehicleCommand::SetAltitudeAmsl { altitude_m: 8000.0 });
    let why = outcome.reason().unwrap();
    assert!(why.starts_with("Altitude refused: 8000 m needs") && why.contains("the airspeed target is 40.0 m/s"), "{why}");
    // 30 m/s is below the short wing's stall at 5000 m; the reason says so.
    let outcome = v.command(VehicleCommand::SetAirspeed { airspeed_mps: 30.0 });
    assert!(outcome.reason().unwrap().contains("stall"), "{outcome:?}");
    assert!(
        matches!(v.command(VehicleCommand::Arm { arm: false, force: false }), CommandOutcome::Failed { .. }),
        "no disarm in the air"
    );
    assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
}

#[test]
fn controllers_switch_at_run_time_and_keep_flying() {
    let mut v = vehicle();
    let ctrl = param(&v, names::CTRL_TYPE);
    for (value, name) in [(0.0, "mpc"), (3.0, "lqr"), (1.0, "rmpc"), (2.0, "tube")] {
        assert_eq!(v.command(VehicleCommand::SetParam { index: ctrl, value }), CommandOutcome::Accepted);
        assert_eq!(v.telemetry().controller.as_str(), name);
        fly(&mut v, 5.0);
        let t = v.telemetry();
        assert!((t.altitude_amsl_m - 5000.0).abs() < 1.0 && (t.airspeed_mps - 40.0).abs() < 0.5, "{name}: {t:?}");
    }
    assert!(matches!(v.command(VehicleCommand::SetParam { index: ctrl, value: 7.0 }), CommandOutcome::Denied { .. }));
    assert_eq!(v.params().value(ctrl), Some(2.0), "a refused write keeps the old value");
}

#[test]
fn morph_param_and_injected_disturbance() {
    let mut v = vehicle();
    let xi = param(&v, names::MORPH_XI);
    assert_eq!(v.command(VehicleCommand::SetParam { index: xi, value: 0.5 }), CommandOutcome::Accepted);
    assert_eq!(v.telemetry().xi_cmd, 0.5);
    let dist = param(&v, "SIM_DIST_ENABLE");
    assert_eq!(v.command(VehicleCommand::SetParam { index: dist, value: 1.0 }), CommandOutcome::Accepted);
    let worst = fly(&mut v, 30.0);
    assert!(worst > 0.05, "the disturbance moves the aircraft ({worst} m)");
    assert!(worst < 2.5, "and the controller holds it ({worst} m)");
    assert!((v.telemetry().xi - 0.5).abs() < 1e-9);
}

#[test]
fn ground_link_failsafe_follows_fs_gcs_enabl_and_fs_long_actn() {
    // (FS_GCS_ENABL, FS_LONG_ACTN) -> the mode after the loss, from GUIDED.
    for ((enabled, action), expected) in
        [((0.0, 1.0), FlightMode::Guided), ((1.0, 0.0), FlightMode::Guided), ((1.0, 1.0), FlightMode::Rtl)]
    {
        let mut v = vehicle();
        let fs = param(&v, names::FS_GCS_ENABL);
        assert_eq!(v.command(VehicleCommand::SetParam { index: fs, value: enabled }), CommandOutcome::Accepted);
        let act = param(&v, names::FS_LONG_ACTN);
        assert_eq!(v.command(VehicleCommand::SetParam { index: act, value: action }), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Guided)), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::GroundLink { lost: true }), CommandOutcome::Accepted);
        fly(&mut v, 0.1);
        assert_eq!(v.telemetry().mode, expected, "FS_GCS_ENABL {enabled}, FS_LONG_ACTN {action}");
        let mut notices = Vec::new();
        while let Some(n) = v.poll_notice() {
            notices.push(n.text);
        }
        // ArduPlane says nothing with the failsafe off.
        assert_eq!(notices.iter().any(|t| t.contains("GCS link lost")), enabled == 1.0, "{notices:?}");
        assert_eq!(v.command(VehicleCommand::GroundLink { lost: false }), CommandOutcome::Accepted);
        fly(&mut v, 5.0);
        assert_eq!(v.telemetry().mode, expected, "recovery leaves the failsafe mode to the operator");
        let t = v.telemetry();
        if expected == FlightMode::Rtl {
            // Home at RTL_ALTITUDE (100 m) above it, as ArduPlane: on the way down.
            let home = v.autopilot().expect("the autopilot flies").home().altitude_amsl_m;
            assert_eq!(v.autopilot().expect("the autopilot flies").tracked_setpoints().altitude_amsl_m, home + 100.0);
            assert!(t.altitude_amsl_m < 5000.0 && (t.airspeed_mps - 40.0).abs() < 1.0, "{t:?}");
        } else {
            assert!((t.altitude_amsl_m - 5000.0).abs() < 1.0 && (t.airspeed_mps - 40.0).abs() < 0.5);
        }
    }
}

/// A scenario's `[wind]` becomes SIM_WIND_SPD / SIM_WIND_DIR on the served vehicle
/// (so a ground station sees it), and the ground position drifts with it: 10 m/s
/// from the west carries the aircraft 100 m east in 10 s beyond its air track.
#[test]
fn scenario_wind_sets_the_wind_parameters_and_drifts_the_ground_track() {
    let text = "name = \"windy\"\nduration_s = 60.0\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n\
                [[mission_item]]\nkind = \"loiter_unlimited\"\nlat_deg = 47.40\nlon_deg = 8.55\naltitude_m = 5000.0\nradius_m = 0.0\n\
                [wind]\nspeed_mps = 10.0\nfrom_deg = 270.0\n";
    let sc = missions::Scenario::from_toml_str(text, "windy.toml").unwrap();
    let mut v = SimVehicle::new(VehicleSetup::from_scenario(Aircraft::default_aircraft(), &sc)).unwrap();
    assert_eq!(v.params().get("SIM_WIND_SPD"), Some(10.0));
    assert_eq!(v.params().get("SIM_WIND_DIR"), Some(270.0));
    let t0 = v.telemetry();
    fly(&mut v, 10.0);
    let t1 = v.telemetry();
    let s = v.plant().state();
    // Telemetry reports the ground position; the plant flies in the air mass.
    let home = t1.home;
    let (ground_n, ground_e) = home.tangent_plane().to_local(t1.lat_deg, t1.lon_deg);
    assert!(
        (ground_e - s.east - 100.0).abs() < 1.0 && (ground_n - s.north).abs() < 1.0,
        "drift {} {}",
        ground_n - s.north,
        ground_e - s.east
    );
    assert!((t1.velocity_east_mps - (s.velocity_ne().1 + 10.0)).abs() < 1e-6, "{t0:?}");
}

/// A stall is the world's typed event: served, it sends a CRITICAL notice (a
/// STATUSTEXT) and the vehicle reports MAV_STATE_CRITICAL while it lasts.
#[test]
fn a_stall_is_a_critical_notice_and_critical_health() {
    let mut setup = VehicleSetup::paper(Aircraft::default_aircraft());
    // A nose-up moment just beyond what the elevator can hold (its authority at
    // 40 m/s is about 2.4 kN m): the aircraft pitches past the stall, slowly enough
    // not to depart.
    setup.disturbances.push(sim::disturbance::DisturbanceSpec::Step {
        lift_n: 0.0,
        drag_n: 0.0,
        moment_nm: 2600.0,
        start_s: 1.0,
        end_s: 6.0,
    });
    let mut v = SimVehicle::new(setup).unwrap();
    assert_eq!(v.telemetry().health, autopilot::vehicle::SystemHealth::Nominal);
    let (mut critical_notice, mut critical_health) = (None, false);
    for _ in 0..(6.0 / STEP_S) as usize {
        v.step();
        while let Some(n) = v.poll_notice() {
            if n.text.contains("STALL") && critical_notice.is_none() {
                critical_notice = Some(n);
            }
        }
        critical_health |= v.world().stalled() && v.telemetry().health == autopilot::vehicle::SystemHealth::Critical;
    }
    let n = critical_notice.expect("a stall notice");
    assert_eq!(n.severity, autopilot::vehicle::Severity::Critical, "{n:?}");
    assert!(critical_health, "MAV_STATE_CRITICAL while stalled");
}

/// The envelope morphing opens is flown: on the long wing (xi = 1, stall 28 m/s at
/// 5000 m) a served DO_CHANGE_SPEED to 30 m/s is flown without an LPV refit failure,
/// since the model is fitted over the xi range that trims at the operating point.
#[test]
fn long_wing_flies_slow_without_a_refit_failure() {
    let mut setup = VehicleSetup::paper(Aircraft::default_aircraft());
    setup.xi = 1.0;
    let mut v = SimVehicle::new(setup).unwrap();
    assert_eq!(v.command(VehicleCommand::SetAirspeed { airspeed_mps: 30.0 }), CommandOutcome::Accepted);
    let mut notices = Vec::new();
    for _ in 0..(120.0 / STEP_S) as usize {
        v.step();
        while let Some(n) = v.poll_notice() {
            notices.push(n.text);
        }
    }
    let t = v.telemetry();
    assert!((t.airspeed_mps - 30.0).abs() < 0.5, "{} m/s; {notices:?}", t.airspeed_mps);
    assert!((t.altitude_amsl_m - 5000.0).abs() < 5.0, "{} m", t.altitude_amsl_m);
    assert!(!notices.iter().any(|n| n.contains("refit failed") || n.contains("STALL")), "{notices:?}");
}

/// GUIDED to a point 3 km away (at 45 m/s, where the stall margin leaves the bank for
/// WP_LOITER_RAD's 400 m circle): there within 4 min, then circling it within 60 m of
/// the radius; POSITION_TARGET's telemetry names the point.
#[test]
fn guided_flies_to_a_point_and_circles_it() {
    let mut v = vehicle();
    assert_eq!(v.command(VehicleCommand::SetAirspeed { airspeed_mps: 45.0 }), CommandOutcome::Accepted);
    let home = v.telemetry().home;
    let (lat_deg, lon_deg) = home.position_ne(1000.0, 2800.0);
    let target = VehicleCommand::FlyTo(GuidedTarget { altitude_amsl_m: Some(5020.0), ..guided(lat_deg, lon_deg) });
    assert_eq!(v.command(target), CommandOutcome::Accepted);
    let t = v.telemetry();
    assert_eq!(t.mode, FlightMode::Guided);
    let g = t.guided_target.unwrap();
    assert!((g.lat_deg - lat_deg).abs() < 1e-9 && (g.altitude_amsl_m - 5020.0).abs() < 1e-9);
    let radius = v.params().get(names::WP_LOITER_RAD).unwrap();
    let plane = home.tangent_plane();
    let (mut arrived, mut range_after) = (None, (f64::MAX, 0.0f64));
    for k in 0..(240.0 / STEP_S) as usize {
        v.step();
        let t = v.telemetry();
        let (n, e) = plane.to_local(t.lat_deg, t.lon_deg);
        let d = (n - 1000.0).hypot(e - 2800.0);
        if arrived.is_none() && d <= radius + 60.0 {
            arrived = Some(k as f64 * STEP_S);
        }
        // One lap (about 60 s) after the capture, judge the circle.
        if arrived.is_some_and(|a| k as f64 * STEP_S > a + 60.0) {
            range_after = (range_after.0.min(d), range_after.1.max(d));
        }
    }
    let arrived = arrived.expect("never reached the circle");
    assert!(arrived < 120.0, "arrived after {arrived} s");
    assert!(range_after.0 > radius - 60.0 && range_after.1 < radius + 60.0, "circled {range_after:?} m from the point");
    assert!((v.telemetry().altitude_amsl_m - 5020.0).abs() < 2.0);
}

/// QGroundControl's survey plan with camera and gimbal items (`missions/examples/survey.plan`:
/// the survey's generated transects with DO_SET_CAM_TRIGG_DIST, mount, gimbal, ROI and
/// capture items) loads whole and is flown to its end: every item reached once, each
/// payload item skipped with one INFO notice naming it.
#[test]
fn a_qgc_survey_with_camera_items_flies_to_the_end() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../missions/examples/survey.plan");
    let file = missions::file::MissionFile::from_file(&path).unwrap();
    let items = file.mission.items.len();
    let payload = file.mission.items.iter().filter(|c| matches!(c, missions::MissionCommand::Payload { .. })).count();
    assert_eq!((items, payload), (18, 11));
    let mut v = vehicle();
    assert_eq!(v.command(VehicleCommand::SetMission(file.mission)), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Auto)), CommandOutcome::Accepted);
    let (mut reached, mut skipped) = (Vec::new(), Vec::new());
    for _ in 0..(400.0 / STEP_S) as usize {
        v.step();
        while let Some(seq) = v.poll_reached() {
            reached.push(seq);
        }
        while let Some(n) = v.poll_notice() {
            if n.text.contains("skipped") {
                assert_eq!(n.severity, autopilot::vehicle::Severity::Info);
                skipped.push(n.text);
            }
        }
    }
    assert_eq!(reached, (0..18).collect::<Vec<u16>>(), "every item once, in order");
    assert_eq!(skipped.len(), payload, "{skipped:?}");
    assert!(skipped.iter().any(|t| t.starts_with("DO_SET_CAM_TRIGG_DIST")), "{skipped:?}");
    assert!(v.telemetry().mission_complete);
}

/// Great-circle distance between two points, m (spherical, mean radius).
fn great_circle_m(a: (f64, f64), b: (f64, f64)) -> f64 {
    let (p1, p2) = (a.0.to_radians(), b.0.to_radians());
    let dlon = (b.1 - a.1).to_radians();
    let h = ((p2 - p1) / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dlon / 2.0).sin().powi(2);
    2.0 * 6_371_000.0 * h.sqrt().asin()
}

/// North from 89.999 deg over the pole (112 m away) and down the far side: the
/// position telemetry sends (GLOBAL_POSITION_INT) is the one timeseries.csv writes
/// (the plane's point through home's map), its latitude never passes 90 deg, and
/// the track has no jump.
#[test]
fn over_the_pole_the_position_stays_on_the_globe_and_agrees_with_the_csv() {
    let text =
        "name = \"pole\"\nduration_s = 10.0\nhome = \"89.999,20,0,0\"\n[initial]\naltitude_m = 5000.0\nairspeed_mps = 40.0\n";
    let sc = missions::Scenario::from_toml_str(text, "pole.toml").unwrap();
    let mut v = SimVehicle::new(VehicleSetup::from_scenario(Aircraft::default_aircraft(), &sc)).unwrap();
    let ltp = v.telemetry().home.tangent_plane();
    let mut last = (v.telemetry().lat_deg, v.telemetry().lon_deg);
    let mut top: f64 = 0.0;
    for _ in 0..100 {
        fly(&mut v, 0.1);
        let t = v.telemetry();
        let s = v.world().truth();
        assert_eq!((t.lat_deg, t.lon_deg), ltp.to_geodetic(s.north, s.east), "telemetry and the CSV agree");
        assert!(t.lat_deg <= 90.0 && (-180.0..=180.0).contains(&t.lon_deg), "{t:?}");
        let step_m = great_circle_m(last, (t.lat_deg, t.lon_deg));
        assert!((step_m - 4.0).abs() < 0.5, "a {step_m} m step in 0.1 s at {:?}", (t.lat_deg, t.lon_deg));
        top = top.max(t.lat_deg);
        last = (t.lat_deg, t.lon_deg);
    }
    assert!(top > 89.9999, "passed close to the pole: {top}");
    assert!((last.1 + 160.0).abs() < 0.5 && last.0 < 89.998, "down the far side's meridian: {last:?}");
}

#[test]
fn thr_min_and_thr_max_bound_the_throttle_as_on_arduplane() {
    let mut v = vehicle();
    fly(&mut v, 5.0);
    let cruise = v.telemetry().throttle;
    // A climb wants more than the cruise throttle; THR_MAX 5 % above cruise caps it.
    let max_pct = (cruise * 100.0).round() + 5.0;
    assert_eq!(
        v.command(VehicleCommand::SetParam { index: param(&v, names::THR_MAX), value: max_pct }),
        CommandOutcome::Accepted
    );
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Guided)), CommandOutcome::Accepted);
    assert_eq!(v.command(VehicleCommand::SetAltitudeAmsl { altitude_m: 5100.0 }), CommandOutcome::Accepted);
    let mut highest: f64 = 0.0;
    for _ in 0..(30.0 / STEP_S) as usize {
        v.step();
        highest = highest.max(v.telemetry().throttle);
    }
    assert!(
        highest <= max_pct / 100.0 + 1e-9 && highest > max_pct / 100.0 - 0.01,
        "throttle peaked at {highest}, THR_MAX {max_pct} %"
    );
    // A descent wants less; THR_MIN 5 % below cruise holds it up.
    let min_pct = (cruise * 100.0).round() - 5.0;
    assert_eq!(v.command(VehicleCommand::SetParam { index: param(&v, names::THR_MAX), value: 100.0 }), CommandOutcome::Accepted);
    assert_eq!(
        v.command(VehicleCommand::SetParam { index: param(&v, names::THR_MIN), value: min_pct }),
        CommandOutcome::Accepted
    );
    assert_eq!(v.command(VehicleCommand::SetAltitudeAmsl { altitude_m: 4900.0 }), CommandOutcome::Accepted);
    let mut lowest: f64 = 1.0;
    for _ in 0..(40.0 / STEP_S) as usize {
        v.step();
        lowest = lowest.min(v.telemetry().throttle);
    }
    assert!(
        lowest >= min_pct / 100.0 - 1e-9 && lowest < min_pct / 100.0 + 0.01,
        "throttle fell to {lowest}, THR_MIN {min_pct} %"
    );
    let crossed = v.command(VehicleCommand::SetParam { index: param(&v, names::THR_MAX), value: min_pct });
    assert_eq!(crossed.reason(), Some(format!("THR_MAX refused: THR_MIN {min_pct}% must be below THR_MAX {min_pct}%").as_str()));
}

/// ArduPlane's THR_MIN range includes reverse thrust (-100..100): a negative value is
/// stored as sent (a .parm from a reversing aircraft loads) and flies as 0, so the
/// flight is THR_MIN 0's to the bit.
#[test]
fn a_negative_thr_min_is_stored_as_sent_and_flies_as_zero() {
    let descent = |thr_min_pct: f64| {
        let mut v = vehicle();
        fly(&mut v, 5.0);
        let set = VehicleCommand::SetParam { index: param(&v, names::THR_MIN), value: thr_min_pct };
        assert_eq!(v.command(set), CommandOutcome::Accepted);
        assert_eq!(v.params().get(names::THR_MIN), Some(thr_min_pct));
        assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Guided)), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::SetAltitudeAmsl { altitude_m: 4700.0 }), CommandOutcome::Accepted);
        (0..(20.0 / STEP_S) as usize)
            .map(|_| {
                v.step();
                v.telemetry().throttle
            })
            .collect::<Vec<f64>>()
    };
    assert_eq!(descent(-20.0), descent(0.0));
}

/// RTL from 300 m above home, 4 km out, descends as ArduPlane's glide slope: on a
/// straight line from where it began to RTL_ALTITUDE (100 m) over home, not at the
/// sink limit from the start.
#[test]
fn rtl_descends_on_a_slope_to_rtl_altitude_over_home() {
    let home = autopilot::vehicle::Home { lat_deg: 47.397742, lon_deg: 8.545594, altitude_amsl_m: 700.0, heading_rad: 0.0 };
    let mut v =
        SimVehicle::new(VehicleSetup { home, altitude_m: 1000.0, ..VehicleSetup::paper(Aircraft::default_aircraft()) }).unwrap();
    fly(&mut v, 100.0);
    let out_m = v.world().truth().north.hypot(v.world().truth().east);
    assert!(out_m > 3500.0, "{out_m:.0} m out");
    assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Rtl)), CommandOutcome::Accepted);
    let (mut halfway_m, mut over_home_m) = (None, None);
    for _ in 0..(200.0 / STEP_S) as usize {
        v.step();
        let s = v.world().truth();
        let to_go = s.north.hypot(s.east);
        let above_home = s.altitude - 700.0;
        if halfway_m.is_none() && to_go < out_m / 2.0 {
            halfway_m = Some(above_home);
        }
        if over_home_m.is_none() && to_go < 100.0 {
            over_home_m = Some(above_home);
        }
    }
    // Halfway down the slope: 200 m; at the sink limit from the start it would be at 100 m.
    let halfway_m = halfway_m.expect("halfway");
    assert!((halfway_m - 200.0).abs() < 25.0, "{halfway_m:.1} m above home halfway");
    // Over home a little above it (the reference lags the slope; ArduPlane: 109 m), then
    // on the circle at it.
    let over_home_m = over_home_m.expect("over home");
    assert!((100.0..130.0).contains(&over_home_m), "{over_home_m:.1} m above home over it");
    let circling_m = v.world().truth().altitude - 700.0;
    assert!((circling_m - 100.0).abs() < 3.0, "{circling_m:.1} m above home circling");
}

/// A fly-to point outside an enabled fence is DENIED, as ArduPlane's; inside it, or with
/// the fence off, it is flown.
#[test]
fn a_fly_to_point_outside_an_enabled_fence_is_denied() {
    use missions::{Fence, FenceZone, GeoPoint};
    let mut v = vehicle();
    let home = *v.autopilot().expect("the autopilot flies").home();
    let center = GeoPoint { lat_deg: home.lat_deg, lon_deg: home.lon_deg };
    let fence = Fence { zones: vec![FenceZone::Circle { inclusion: true, center, radius_m: 2000.0 }], return_point: None };
    assert_eq!(v.command(VehicleCommand::SetFence(fence)), CommandOutcome::Accepted);
    let (far_lat, far_lon) = home.tangent_plane().to_geodetic(3000.0, 0.0);
    let (near_lat, near_lon) = home.tangent_plane().to_geodetic(1000.0, 0.0);
    assert_eq!(v.command(fly_to(far_lat, far_lon, None, true)), CommandOutcome::Accepted, "the fence is off");
    let enable = param(&v, names::FENCE_ENABLE);
    assert_eq!(v.command(VehicleCommand::SetParam { index: enable, value: 1.0 }), CommandOutcome::Accepted);
    let refused = v.command(fly_to(far_lat, far_lon, None, true));
    assert!(matches!(refused, CommandOutcome::Denied { ref reason } if reason.contains("Polygon fence")), "{refused:?}");
    assert_eq!(v.command(fly_to(near_lat, near_lon, None, true)), CommandOutcome::Accepted);
}

/// GUIDED at 5000 m and the paper's 40 m/s (xi 0): the circle is ArduPlane's L1
/// `loiter_radius` rule with the bank the stall margin leaves as its bank limit
/// (acos(m^2 C_L,level / C_Lmax), the circle 10 % wider than that turn): the sea-level
/// radius R_sl = V_EAS^2 / (g tan bank); R = WP_LOITER_RAD x EAS2TAS^2 if R_sl is wider
/// than WP_LOITER_RAD, else max(R_sl EAS2TAS^2, WP_LOITER_RAD); and never tighter than
/// that turn. Recomputed here from the ISA and the airframe. Once settled (two minutes
/// after the capture) the orbit stays centred on the point at that radius (distance
/// spread below 100 m) in still air, in a 4 m/s wind (the guidance flies the ground
/// velocity) and with 1 m/s of airspeed noise (the bank limit is judged on the
/// filtered airspeed: on the raw one it cut in and out and the orbit wandered).
#[test]
fn guided_orbit_at_altitude_is_centred_at_the_rule_radius() {
    for (wind_mps, airspeed_noise_mps) in [(0.0, 0.0), (4.0, 0.0), (0.0, 1.0)] {
        guided_orbit_at_5000_m(wind_mps, airspeed_noise_mps);
    }
}

fn guided_orbit_at_5000_m(wind_mps: f64, airspeed_noise_mps: f64) {
    let mut v = vehicle();
    assert_eq!(
        v.command(VehicleCommand::SetParam { index: param(&v, names::SIM_ARSPD_RND), value: airspeed_noise_mps }),
        CommandOutcome::Accepted
    );
    assert_eq!(
        v.command(VehicleCommand::SetParam { index: param(&v, names::SIM_WIND_SPD), value: wind_mps }),
        CommandOutcome::Accepted
    );
    let home = v.telemetry().home;
    let (north, east) = (1500.0, 1500.0);
    let (lat_deg, lon_deg) = home.position_ne(north, east);
    assert_eq!(v.command(VehicleCommand::FlyTo(guided(lat_deg, lon_deg))), CommandOutcome::Accepted);
    let (airspeed, altitude) = (40.0, 5000.0);
    let aircraft = Aircraft::default_aircraft();
    let asked = v.params().get(names::WP_LOITER_RAD).unwrap();
    let margin = v.params().get(names::STALL_MARGIN).unwrap();
    let roll_limit = v.params().get(names::ROLL_LIMIT_DEG).unwrap().to_radians();
    let cl_level = sim::stall::level_lift_coefficient(&aircraft, airspeed, altitude, 0.0);
    // The guidance's bank limit: the stall margin's and the controller's alpha bound's
    // (less the roll loop's overbank), inside ROLL_LIMIT_DEG and the airframe's.
    let alpha_max = sim::stall::stall_alpha(&aircraft, 0.0) - v.params().get(names::CTRL_STALL_MRG).unwrap().to_radians();
    let alpha_bank = sim::stall::alpha_limited_bank_rad(&aircraft, airspeed, altitude, 0.0, alpha_max);
    let tconst = v.params().get(names::RLL2SRV_TCONST).unwrap();
    let controller_bank = alpha_bank - autopilot::pilot::navigation::overbank_rad(tconst, airspeed, alpha_bank, alpha_max);
    let bank =
        (margin * margin * cl_level / aircraft.aero.cl_max).acos().min(controller_bank).min(roll_limit).min(aircraft.bank_max());
    let g = sim::atmosphere::G0;
    let tightest = 1.1 * airspeed * airspeed / (g * bank.tan());
    let eas2tas_sq = sim::atmosphere::sea_level_density() / sim::atmosphere::isa(altitude).unwrap().density;
    let sea_level_radius = tightest / eas2tas_sq;
    let rule = if sea_level_radius > asked { asked * eas2tas_sq } else { (sea_level_radius * eas2tas_sq).max(asked) };
    let expected = rule.max(tightest);
    let plane = home.tangent_plane();
    let (mut captured, mut range, mut sum, mut n) = (None, (f64::MAX, 0.0f64), 0.0, 0usize);
    for k in 0..(480.0 / STEP_S) as usize {
        v.step();
        let t = v.telemetry();
        let (pn, pe) = plane.to_local(t.lat_deg, t.lon_deg);
        let d = (pn - north).hypot(pe - east);
        let time_s = k as f64 * STEP_S;
        if captured.is_none() && (d - expected).abs() < 50.0 {
            captured = Some(time_s);
        }
        if captured.is_some_and(|c| time_s > c + 120.0) {
            range = (range.0.min(d), range.1.max(d));
            sum += d;
            n += 1;
        }
    }
    let captured = captured.expect("never reached the circle");
    let mean = sum / n as f64;
    println!(
        "wind {wind_mps} m/s, airspeed noise {airspeed_noise_mps} m/s: bank limit {:.1} deg; rule {rule:.0} m, tightest {tightest:.0} m; captured at {captured:.0} s; {:.1}..{:.1} m (mean {mean:.1})",
        bank.to_degrees(),
        range.0,
        range.1
    );
    // With 1 m/s of airspeed noise the bank limit (12 deg here, at 1.036 x the stall
    // speed: the controller's alpha bound leaves little) moves with the measured
    // airspeed; the orbit spreads more (measured 179 m).
    let spread_max = if airspeed_noise_mps == 0.0 { 100.0 } else { 200.0 };
    assert!(n > 0 && range.1 - range.0 < spread_max, "wind {wind_mps} m/s: orbit spread {range:?} m");
    assert!((mean - expected).abs() < 30.0, "wind {wind_mps} m/s: orbit radius {mean:.0} m, the rule's {expected:.0} m");
    let h = v.plant().state().altitude;
    println!("altitude at the end {h:.1} m");
    // The noisy airspeed moves the longitudinal loop too; the altitude is judged without it.
    if airspeed_noise_mps == 0.0 {
        assert!((h - altitude).abs() < 5.0, "wind {wind_mps} m/s: altitude {h:.1} m");
    }
}

#[test]
fn the_day_is_served_as_sim_isa_offset_and_set_at_start() {
    // At 3000 m: the paper's 5000 m and 40 m/s cannot be trimmed on an ISA+20 day.
    let setup = || VehicleSetup { altitude_m: 3000.0, ..VehicleSetup::paper(Aircraft::default_aircraft()) };
    let mut hot_setup = setup();
    hot_setup.params.push((names::SIM_ISA_OFFSET.into(), 20.0));
    let mut hot = SimVehicle::new(hot_setup).unwrap();
    let standard = SimVehicle::new(setup()).unwrap();
    assert_eq!(hot.params().get(names::SIM_ISA_OFFSET), Some(20.0));
    assert_eq!(standard.params().get(names::SIM_ISA_OFFSET), Some(0.0));
    assert_eq!(hot.world().aircraft().isa_offset_k, 20.0, "the plant flies the day");
    // The same true airspeed in thinner air needs more power: the trims differ.
    let (thr_hot, thr_std) = (hot.telemetry().throttle, standard.telemetry().throttle);
    assert!(thr_hot > thr_std + 0.005, "trim throttle {thr_std:.4} at ISA, {thr_hot:.4} at ISA+20");
    let day = param(&hot, names::SIM_ISA_OFFSET);
    let outcome = hot.command(VehicleCommand::SetParam { index: day, value: 0.0 });
    assert!(
        matches!(&outcome, CommandOutcome::Denied { reason } if reason.contains("start condition")),
        "a change of the day in flight is refused with its reason: {outcome:?}"
    );
    assert_eq!(hot.params().get(names::SIM_ISA_OFFSET), Some(20.0));
    fly(&mut hot, 2.0);
}
