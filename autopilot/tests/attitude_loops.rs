//! The roll and yaw inner loops with their default parameters fly the rigid body
//! through bank reversals at both ends of the morph: the bank follows its demand,
//! the turn is coordinated (small sideslip), nothing diverges.

use autopilot::pilot::attitude::{AttitudeInput, AttitudeLoops, GainSchedule};
use autopilot::vehicle::params::ParamTable;
use sim::{ActuatorCommand, Aircraft, World};

const DT_S: f64 = 0.01;

/// What the inner loops read of `world`: the truth, the IMU's rates and accelerations.
fn measured(world: &World, aircraft: &Aircraft, xi: f64) -> AttitudeInput {
    let s = world.plant().state();
    let imu = world.imu();
    AttitudeInput {
        bank_rad: s.bank,
        roll_rate_radps: imu.gyro_radps[0],
        yaw_rate_radps: imu.gyro_radps[2],
        lateral_accel_mps2: imu.accel_mps2[1],
        eas_mps: autopilot::pilot::attitude::eas_mps(s.airspeed, world.air_density_kgpm3()),
        tas_mps: s.airspeed,
        schedule: GainSchedule::at(aircraft, xi, s.alpha),
    }
}

struct Flown {
    /// Largest |sideslip|, deg, and largest bank beyond the demand, deg.
    sideslip_max_deg: f64,
    overshoot_deg: f64,
    /// Largest |bank - demand| from 7 s after each step on, deg (the long wing rolls at a
    /// quarter of the short wing's rate: a 90 deg reversal takes it about 5 s).
    settled_error_deg: f64,
}

fn reversals(xi: f64, airspeed: f64, altitude: f64) -> Flown {
    let aircraft = Aircraft::default_aircraft();
    let trim = sim::trim(&aircraft, airspeed, altitude, xi, 0.0).unwrap();
    let mut world = World::at_trim(aircraft.clone(), &trim, DT_S, &[], 1).unwrap();
    let params = ParamTable::new(autopilot::vehicle::defaults::default_params()).unwrap();
    let mut loops = AttitudeLoops::new(&params);
    let (mut sideslip_max_deg, mut overshoot_deg, mut settled_error_deg): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 0..4000 {
        let t = k as f64 * DT_S;
        let demand = match (t / 10.0) as u32 {
            0 => 0.0,
            1 | 3 => 45f64.to_radians(),
            _ => -45f64.to_radians(),
        };
        let s = *world.plant().state();
        let out = loops.step(demand, None, &measured(&world, &aircraft, xi), DT_S);
        let (aileron, rudder) = out.to_radians(aircraft.actuators.aileron_max_deg, aircraft.actuators.rudder_max_deg);
        // The longitudinal axis held at the banked trim's elevator and throttle.
        let turn = sim::trim_in_turn(&aircraft, airspeed, altitude, xi, 0.0, s.bank.clamp(-1.2, 1.2)).unwrap_or(trim);
        let cmd = ActuatorCommand { elevator: turn.controls.elevator, throttle: turn.controls.throttle, xi, aileron, rudder };
        world.step(&cmd).unwrap();
        let s = world.plant().state();
        sideslip_max_deg = sideslip_max_deg.max(world.plant().lateral().sideslip_rad.abs().to_degrees());
        if demand != 0.0 {
            overshoot_deg = overshoot_deg.max((s.bank.abs() - demand.abs()).to_degrees());
        }
        if t % 10.0 >= 7.0 {
            settled_error_deg = settled_error_deg.max((s.bank - demand).abs().to_degrees());
        }
    }
    Flown { sideslip_max_deg, overshoot_deg, settled_error_deg }
}

#[test]
fn bank_reversals_are_coordinated_and_settle_at_both_spans() {
    for (xi, airspeed, altitude) in
        [(0.0, 40.0, 5000.0), (1.0, 40.0, 5000.0), (0.5, 45.0, 5000.0), (1.0, 35.0, 300.0), (0.0, 35.0, 300.0)]
    {
        let f = reversals(xi, airspeed, altitude);
        println!(
            "xi {xi} {airspeed} m/s {altitude} m: sideslip max {:.2} deg, overshoot {:.2} deg, settled error {:.2} deg",
            f.sideslip_max_deg, f.overshoot_deg, f.settled_error_deg
        );
        assert!(f.sideslip_max_deg < 15.0 && f.overshoot_deg < 6.0 && f.settled_error_deg < 3.0, "xi {xi} {airspeed} m/s");
    }
}

/// The pitch attitude controller (FBWA's and STABILIZE's) with its defaults: a 5 deg
/// pitch-up step from the trim's pitch settles within 0.5 deg by 5 s at both ends of
/// the morph, wings level and at 30 deg of bank (the turn's own pitch rate fed forward).
#[test]
fn pitch_steps_settle_at_both_spans_level_and_banked() {
    use autopilot::pilot::attitude::pitch::PitchController;
    let params = ParamTable::new(autopilot::vehicle::defaults::default_params()).unwrap();
    for xi in [0.0, 1.0] {
        for bank_deg in [0.0f64, 30.0] {
            let aircraft = Aircraft::default_aircraft();
            let trim = sim::trim(&aircraft, 45.0, 3000.0, xi, 0.0).unwrap();
            let mut world = World::at_trim(aircraft.clone(), &trim, DT_S, &[], 1).unwrap();
            let (mut pitch, mut roll) = (PitchController::new(&params), AttitudeLoops::new(&params));
            let demand = trim.state.theta + 5f64.to_radians();
            let mut worst_late: f64 = 0.0;
            for k in 0..800 {
                let (s, rho) = (*world.plant().state(), world.air_density_kgpm3());
                let (aileron, rudder) = roll
                    .step(bank_deg.to_radians(), None, &measured(&world, &aircraft, xi), DT_S)
                    .to_radians(aircraft.actuators.aileron_max_deg, aircraft.actuators.rudder_max_deg);
                let elevator = pitch.step(&aircraft, xi, &s, rho, demand, DT_S);
                world.step(&ActuatorCommand { elevator, throttle: 1.0, xi, aileron, rudder }).unwrap();
                if k >= 500 {
                    worst_late = worst_late.max((world.plant().state().theta - demand).abs().to_degrees());
                }
            }
            println!("pitch step xi {xi}, bank {bank_deg} deg: error after 5 s within {worst_late:.2} deg");
            assert!(worst_late < 0.5, "xi {xi} bank {bank_deg}: {worst_late:.2} deg");
        }
    }
}
