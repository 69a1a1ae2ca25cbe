//! The autopilot (CRUISE, MPC) on the nonlinear plant when the engine quits and
//! comes back: the failure is announced, the morph goes to the long wing, the
//! reference becomes the zero-thrust glide (at the minimum-sink airspeed: home is
//! in reach) and keeps moving down with the aircraft, and the targets come back
//! with the engine.

use autopilot::pilot::protection::glide::GlideSpeed;
use autopilot::pilot::Autopilot;
use autopilot::vehicle::{names, Severity, Vehicle};
use sim::Aircraft;
use vehicle::{SimVehicle, VehicleSetup};

/// The autopilot in CRUISE on the one vehicle, at the paper's point.
struct Run {
    vehicle: SimVehicle,
    notices: Vec<(Severity, String)>,
}

impl Run {
    fn new(stall_prevention: f64) -> Self {
        let mut setup = VehicleSetup::paper(Aircraft::default_aircraft());
        setup.params.push((names::STALL_PREVENTION.to_owned(), stall_prevention));
        Self { vehicle: SimVehicle::new(setup).unwrap(), notices: Vec::new() }
    }

    fn pilot(&self) -> &Autopilot {
        self.vehicle.autopilot().expect("the autopilot flies")
    }

    /// The engine delivers at most `throttle_max` (SIM_FLT_THR_MAX, as a ground station injects it).
    fn throttle_max(&mut self, throttle_max: f64) {
        self.vehicle.set_param_by_name(names::SIM_FLT_THR_MAX, throttle_max).unwrap();
    }

    fn fly(&mut self, seconds: f64) {
        for _ in 0..(seconds / self.vehicle.step_s()).round() as usize {
            self.vehicle.step();
            while let Some(n) = self.vehicle.poll_notice() {
                // The fault injection's own notice is the simulator's, not the autopilot's.
                if !n.text.starts_with("SIM faults") {
                    self.notices.push((n.severity, n.text));
                }
            }
        }
    }

    fn state(&self) -> sim::State {
        self.vehicle.world().truth()
    }
}

#[test]
fn engine_failure_glides_and_recovers() {
    let a = Aircraft::default_aircraft();
    let mut r = Run::new(1.0);
    r.fly(5.0);
    assert!(!r.pilot().engine_failed() && r.notices.is_empty(), "{:?}", r.notices);
    r.throttle_max(0.0);
    r.fly(0.3);
    assert!(!r.pilot().engine_failed(), "the dwell has not passed");
    r.fly(0.3);
    assert!(r.pilot().engine_failed());
    assert!(r.notices.iter().any(|(s, t)| *s == Severity::Critical && t.starts_with("Engine failure")), "{:?}", r.notices);
    assert!(r.notices.iter().any(|(s, t)| *s == Severity::Warning && t.starts_with("Altitude not held")), "{:?}", r.notices);
    assert!(r.notices.iter().all(|(_, t)| t.len() <= 50), "{:?}", r.notices);
    // The reference throttle follows what the engine still gives as it spools down.
    r.fly(1.5);
    let reference = *r.pilot().reference();
    assert!(reference.controls.throttle < 1e-3, "the reference flies on the thrust there is");
    assert!(reference.flight_path_angle < -0.05);
    // Home is under it, in reach: the minimum-sink airspeed of the shape it has (morphing to the long wing).
    assert_eq!(r.pilot().xi_command(), 1.0);
    let (h, xi) = (r.state().altitude, r.vehicle.plant().xi());
    let margin = r.pilot().params().read(names::STALL_MARGIN);
    let slow = autopilot::pilot::protection::glide::airspeed_for(&a, h, xi, margin, GlideSpeed::MinSink);
    assert!((reference.state.airspeed - slow).abs() < 0.5, "{} vs {slow}", reference.state.airspeed);
    // The reference moves down with the aircraft, never far from it.
    let mut last_ref = reference.state.altitude;
    for _ in 0..30 {
        r.fly(1.0);
        let h_ref = r.pilot().reference().state.altitude;
        assert!(h_ref < last_ref - 1.0, "reference moving: {h_ref} after {last_ref}");
        assert!((h_ref - r.state().altitude).abs() <= autopilot::pilot::protection::energy::GLIDE_ALTITUDE_BAND_M + 1e-6);
        assert!(r.state().alpha < sim::stall::stall_alpha(&a, r.vehicle.plant().xi()));
        last_ref = h_ref;
    }
    let h_restart = r.state().altitude;
    r.throttle_max(1.0);
    r.fly(1.5);
    assert!(!r.pilot().engine_failed());
    assert!(r.notices.iter().any(|(s, t)| *s == Severity::Notice && t.starts_with("Engine restored")), "{:?}", r.notices);
    // Back to the targets: the altitude held before the failure, 40 m/s.
    assert_eq!(r.pilot().tracked_setpoints().altitude_amsl_m, 5000.0);
    r.fly(60.0);
    let s = r.state();
    assert!(s.altitude > h_restart + 50.0, "climbing back: {} from {h_restart}", s.altitude);
    assert!(r.vehicle.plant().controls().throttle > 0.5);
}

/// With `STALL_PREVENTION = 0` the failure is announced and nothing else changes:
/// the reference holds the altitude it cannot.
#[test]
fn without_stall_prevention_the_failure_is_only_announced() {
    let mut r = Run::new(0.0);
    r.fly(5.0);
    r.throttle_max(0.0);
    r.fly(10.0);
    assert!(r.pilot().engine_failed());
    assert!(r.notices.iter().any(|(_, t)| t.contains("STALL_PREVENTION 0")), "{:?}", r.notices);
    assert_eq!(r.pilot().reference().state.altitude, 5000.0);
}
