//! The inertial measurement unit's truth: body-axis angular rates and specific
//! force, from the motion the world flew over the last step. They are found from
//! the attitude (Euler angles bank phi, pitch theta, the nose's heading psi) and
//! the velocity over the ground at the step's two ends, so they hold whatever the
//! plant's model is, on the wheels as in the air:
//!
//! ```text
//! p = phi' - psi' sin(theta)
//! q = theta' cos(phi) + psi' cos(theta) sin(phi)
//! r = psi' cos(theta) cos(phi) - theta' sin(phi)
//! f = C_bn (a_ned - g_ned),   g_ned = (0, 0, g)        (what an accelerometer reads)
//! ```
//! (Stevens, Lewis & Johnson, *Aircraft Control and Simulation*, eq. 1.4-4 and
//! sec. 1.3). The rates and the acceleration are the step's means, referred to the
//! attitude at the step's middle. At rest, or in steady straight flight, the
//! accelerometer reads 1 g up the aircraft's vertical; in a coordinated turn it
//! reads n g along the body z axis and nothing sideways.

use crate::atmosphere::G0;
use crate::lateral::wrap_pi;

/// One IMU reading: body axes x forward, y right, z down.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ImuReading {
    /// Body angular rates p, q, r, rad/s.
    pub gyro_radps: [f64; 3],
    /// Specific force (non-gravitational acceleration), m/s^2.
    pub accel_mps2: [f64; 3],
}

impl ImuReading {
    /// The specific force in units of standard gravity (an accelerometer's g).
    pub fn accel_g(&self) -> [f64; 3] {
        self.accel_mps2.map(|a| a / G0)
    }

    /// The reading of an aircraft not accelerating and not rotating at bank `phi`
    /// and pitch `theta` (rad): gravity's reaction alone.
    pub fn unaccelerated(bank_rad: f64, pitch_rad: f64) -> Self {
        Self { gyro_radps: [0.0; 3], accel_mps2: body_from_ned(bank_rad, pitch_rad, 0.0, [0.0, 0.0, -G0]) }
    }
}

/// The world's attitude and ground velocity at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Bank phi, pitch theta, heading psi, rad.
    pub attitude_rad: [f64; 3],
    /// Velocity over the ground north, east, down, m/s.
    pub velocity_ned_mps: [f64; 3],
}

/// A vector in north-east-down axes turned into body axes at (phi, theta, psi).
fn body_from_ned(phi: f64, theta: f64, psi: f64, v: [f64; 3]) -> [f64; 3] {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sy, cy) = psi.sin_cos();
    [
        ct * cy * v[0] + ct * sy * v[1] - st * v[2],
        (sp * st * cy - cp * sy) * v[0] + (sp * st * sy + cp * cy) * v[1] + sp * ct * v[2],
        (cp * st * cy + sp * sy) * v[0] + (cp * st * sy - sp * cy) * v[1] + cp * ct * v[2],
    ]
}

/// The IMU: the last motion and the reading it gave.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Imu {
    last: Option<Motion>,
    reading: ImuReading,
}

impl Imu {
    /// The reading after the world has moved to `now` over `dt_s` seconds. The first
    /// motion after a start (or [`Imu::reset`]) has nothing to differ from: it reads
    /// as unaccelerated.
    pub fn update(&mut self, now: Motion, dt_s: f64) -> ImuReading {
        let [phi, theta, psi] = now.attitude_rad;
        self.reading = match self.last {
            Some(last) if dt_s > 0.0 => {
                let [phi0, theta0, psi0] = last.attitude_rad;
                let rate = |a: f64, b: f64| wrap_pi(a - b) / dt_s;
                let (dphi, dtheta, dpsi) = (rate(phi, phi0), rate(theta, theta0), rate(psi, psi0));
                let (phi_m, theta_m) = (phi0 + 0.5 * wrap_pi(phi - phi0), theta0 + 0.5 * wrap_pi(theta - theta0));
                let psi_m = psi0 + 0.5 * wrap_pi(psi - psi0);
                let (sp, cp) = phi_m.sin_cos();
                let (st, ct) = theta_m.sin_cos();
                let a: [f64; 3] = std::array::from_fn(|i| (now.velocity_ned_mps[i] - last.velocity_ned_mps[i]) / dt_s);
                ImuReading {
                    gyro_radps: [dphi - dpsi * st, dtheta * cp + dpsi * ct * sp, dpsi * ct * cp - dtheta * sp],
                    accel_mps2: body_from_ned(phi_m, theta_m, psi_m, [a[0], a[1], a[2] - G0]),
                }
            }
            _ => ImuReading::unaccelerated(phi, theta),
        };
        self.last = Some(now);
        self.reading
    }

    /// The frame the velocities are measured in moves by `dv_ned_mps` (a new steady
    /// wind under an aircraft flying in the air mass): no acceleration is felt.
    pub fn carry(&mut self, dv_ned_mps: [f64; 3]) {
        if let Some(last) = &mut self.last {
            for (v, dv) in last.velocity_ned_mps.iter_mut().zip(dv_ned_mps) {
                *v += dv;
            }
        }
    }

    /// Forgets the last motion (the aircraft was put somewhere new).
    pub fn reset(&mut self) {
        self.last = None;
    }

    pub fn reading(&self) -> ImuReading {
        self.reading
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuators::ActuatorCommand;
    use crate::dynamics::Disturbance;
    use crate::plant::Plant;

    fn motion_of(p: &Plant) -> Motion {
        let s = p.state();
        let (vn, ve) = s.velocity_ne();
        Motion { attitude_rad: [s.bank, s.theta, s.heading], velocity_ned_mps: [vn, ve, -s.climb_rate_mps()] }
    }

    /// Straight and level at the paper's trim: no rotation, and the accelerometer
    /// reads gravity's reaction, g sin(theta) forward and -g cos(theta) along z.
    #[test]
    fn steady_straight_flight_reads_one_g_up() {
        let a = crate::Aircraft::default_aircraft();
        let t = crate::trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let mut p = Plant::at_trim(a, &t);
        let cmd = ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, ..ActuatorCommand::default() };
        let mut imu = Imu::default();
        imu.update(motion_of(&p), 0.01);
        for _ in 0..100 {
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
            imu.update(motion_of(&p), 0.01);
        }
        let r = imu.reading();
        let theta = t.state.theta;
        let expected = [G0 * theta.sin(), 0.0, -G0 * theta.cos()];
        for i in 0..3 {
            assert!(r.gyro_radps[i].abs() < 1e-9, "{r:?}");
            assert!((r.accel_mps2[i] - expected[i]).abs() < 1e-6, "{r:?} vs {expected:?}");
        }
        assert_eq!(ImuReading::unaccelerated(0.0, theta).accel_mps2, body_from_ned(0.0, theta, 0.0, [0.0, 0.0, -G0]));
    }

    /// A steady coordinated turn at 30 deg of bank: the heading turns at
    /// g tan(phi) / V, seen by the gyros as p = -psi' sin(theta) (the nose is up),
    /// q = psi' sin(phi) cos(theta) and r = psi' cos(phi) cos(theta); the accelerometer
    /// reads the load factor 1 / cos(phi) and next to no side force (the ball centred;
    /// the turn model banks about the air velocity, the Euler angles about the body
    /// x axis, which leaves a side force below 0.3 % of g at this alpha).
    #[test]
    fn a_coordinated_turn_reads_its_rates_and_load_factor() {
        let a = crate::Aircraft::default_aircraft();
        let phi = 30f64.to_radians();
        let t = crate::trim_in_turn(&a, 40.0, 5000.0, 1.0, 0.0, phi).unwrap();
        let mut p = Plant::at_trim(a, &t);
        let mut imu = Imu::default();
        imu.update(motion_of(&p), 0.01);
        for _ in 0..3000 {
            // The test's own bank hold and yaw damper keep the turn steady and coordinated.
            let (st, l) = (*p.state(), p.lateral());
            let cmd = ActuatorCommand {
                elevator: t.controls.elevator,
                throttle: t.controls.throttle,
                xi: 1.0,
                aileron: 2.0 * (phi - st.bank) - 0.5 * l.roll_rate_radps,
                rudder: 3.0 * (l.yaw_rate_radps - G0 * st.bank.sin() / st.airspeed),
            };
            p.step(&cmd, &Disturbance::default(), 0.01).unwrap();
            imu.update(motion_of(&p), 0.01);
        }
        let r = imu.reading();
        let truth = p.body_rates_radps();
        for axis in 0..3 {
            assert!((r.gyro_radps[axis] - truth[axis]).abs() < 2e-3, "axis {axis}: {r:?} vs {truth:?}");
        }
        let psi_dot = G0 * p.state().bank.tan() / p.state().airspeed;
        assert!((r.gyro_radps[2] / (psi_dot * p.state().bank.cos() * p.state().theta.cos()) - 1.0).abs() < 0.05, "{r:?}");
        let f = r.accel_mps2;
        let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / G0;
        assert!((n * phi.cos() - 1.0).abs() < 0.03, "load factor {n}");
        assert!(f[1].abs() < 0.05 * G0, "a coordinated turn has next to no side force: {f:?}");
    }

    /// Across north (heading 359 -> 1 deg) the rates do not jump by 2 pi / dt; after a
    /// reset the first reading is the unaccelerated one.
    #[test]
    fn headings_wrap_and_a_reset_forgets() {
        let mut imu = Imu::default();
        let at = |psi_deg: f64| Motion { attitude_rad: [0.0, 0.0, psi_deg.to_radians()], velocity_ned_mps: [40.0, 0.0, 0.0] };
        imu.update(at(359.0), 0.1);
        let r = imu.update(at(1.0), 0.1);
        assert!((r.gyro_radps[2] - 2f64.to_radians() / 0.1).abs() < 1e-9, "{r:?}");
        imu.reset();
        assert_eq!(imu.update(at(90.0), 0.1), ImuReading::unaccelerated(0.0, 0.0));
    }
}
