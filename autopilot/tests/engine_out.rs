//! The autopilot (CRUISE, MPC) on the nonlinear plant when the engine quits and
//! comes back: the failure is announced, the reference becomes the zero-thrust
//! glide at the best-glide airspeed and keeps moving down with the aircraft,
//! and the targets come back with the engine.

use autopilot::pilot::{Autopilot, Observation};
use autopilot::vehicle::{names, ParamTable, Severity};
use sim::{ActuatorFaults, Aircraft, Disturbance, Plant};

const DT: f64 = 0.01;

struct Run {
    pilot: Autopilot,
    plant: Plant,
    notices: Vec<(Severity, String)>,
}

impl Run {
    fn new(stall_prevention: f64) -> Self {
        let a = Aircraft::default_aircraft();
        let trim = sim::trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let mut params = ParamTable::with_defaults();
        params.set_by_name(names::STALL_PREVENTION, stall_prevention).unwrap();
        let pilot = Autopilot::new(a.clone(), params, &trim).unwrap();
        Self { pilot, plant: Plant::at_trim(a, &trim), notices: Vec::new() }
    }

    fn fly(&mut self, seconds: f64) {
        for _ in 0..(seconds / DT).round() as usize {
            let obs = Observation {
                time_s: self.plant.time_s(),
                state: *self.plant.state(),
                xi: self.plant.xi(),
                throttle_applied: self.plant.controls().throttle,
                elevator_applied: self.plant.controls().elevator,
                on_ground: false,
            };
            let out = self.pilot.step(&obs, DT);
            self.plant.step(&out.command, &Disturbance::default(), DT).unwrap();
            while let Some(n) = self.pilot.poll_notice() {
                self.notices.push((n.severity, n.text));
            }
        }
    }
}

#[test]
fn engine_failure_glides_and_recovers() {
    let a = Aircraft::default_aircraft();
    let mut r = Run::new(1.0);
    r.fly(5.0);
    assert!(!r.pilot.engine_failed() && r.notices.is_empty(), "{:?}", r.notices);
    r.plant.set_faults(ActuatorFaults { throttle_max: 0.0, ..Default::default() });
    r.fly(0.3);
    assert!(!r.pilot.engine_failed(), "the dwell has not passed");
    r.fly(0.3);
    assert!(r.pilot.engine_failed());
    assert!(r.notices.iter().any(|(s, t)| *s == Severity::Critical && t.starts_with("Engine failure")), "{:?}", r.notices);
    assert!(r.notices.iter().any(|(s, t)| *s == Severity::Warning && t.starts_with("Altitude not held")), "{:?}", r.notices);
    assert!(r.notices.iter().all(|(_, t)| t.len() <= 50), "{:?}", r.notices);
    // The reference throttle follows what the engine still gives as it spools down.
    r.fly(1.5);
    let reference = *r.pilot.reference();
    assert!(reference.controls.throttle < 1e-3, "the reference flies on the thrust there is");
    assert!(reference.flight_path_angle < -0.05);
    let best = sim::stall::best_glide_airspeed(&a, r.plant.state().altitude, 0.0);
    assert!((reference.state.airspeed - best).abs() < 0.5, "{} vs {best}", reference.state.airspeed);
    // The reference moves down with the aircraft, never far from it.
    let mut last_ref = reference.state.altitude;
    for _ in 0..30 {
        r.fly(1.0);
        let h_ref = r.pilot.reference().state.altitude;
        assert!(h_ref < last_ref - 1.0, "reference moving: {h_ref} after {last_ref}");
        assert!((h_ref - r.plant.state().altitude).abs() <= autopilot::energy::GLIDE_ALTITUDE_BAND_M + 1e-6);
        assert!(r.plant.state().alpha < sim::stall::stall_alpha(&a, 0.0));
        last_ref = h_ref;
    }
    let h_restart = r.plant.state().altitude;
    r.plant.set_faults(ActuatorFaults::default());
    r.fly(1.5);
    assert!(!r.pilot.engine_failed());
    assert!(r.notices.iter().any(|(s, t)| *s == Severity::Notice && t.starts_with("Engine restored")), "{:?}", r.notices);
    // Back to the targets: the altitude held before the failure, 40 m/s.
    assert_eq!(r.pilot.tracked_setpoints().altitude_amsl_m, 5000.0);
    r.fly(60.0);
    let s = r.plant.state();
    assert!(s.altitude > h_restart + 50.0, "climbing back: {} from {h_restart}", s.altitude);
    assert!(r.plant.controls().throttle > 0.5);
}

/// With `STALL_PREVENTION = 0` the failure is announced and nothing else changes:
/// the reference holds the altitude it cannot.
#[test]
fn without_stall_prevention_the_failure_is_only_announced() {
    let mut r = Run::new(0.0);
    r.fly(5.0);
    r.plant.set_faults(ActuatorFaults { throttle_max: 0.0, ..Default::default() });
    r.fly(10.0);
    assert!(r.pilot.engine_failed());
    assert!(r.notices.iter().any(|(_, t)| t.contains("STALL_PREVENTION 0")), "{:?}", r.notices);
    assert_eq!(r.pilot.reference().state.altitude, 5000.0);
}
