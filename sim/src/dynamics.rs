//! Longitudinal rigid-body dynamics, paper eq. (5), with the aerodynamics of
//! eq. (2), (3), (6), carrying the coordinated-turn kinematics of
//! [`crate::lateral`], as a pipeline of pure functions:
//! atmosphere -> aerodynamic coefficients -> forces -> state derivative.
//! The coefficients hold past the stall ([`crate::poststall`]).
//!
//! ```text
//! V'     = (T cos a - D) / m - g sin(theta - a)
//! a'     = q - (T sin a + L) cos(phi) / (m V) + g cos(theta - a) / V
//! theta' = q
//! q'     = M / I_y
//! h'     = V sin(theta - a)
//! s'     = V cos(theta - a)          (distance flown over the ground)
//! north' = s' cos(psi),  east' = s' sin(psi)
//! psi'   = g tan(phi) / V            (coordinated turn)
//! ```
//! With bank phi the lift (and the thrust's normal part) act in the banked
//! symmetric plane: only their cos(phi) share curves the flight path in the
//! vertical plane, the rest turns the aircraft. Wings level (phi = 0) this is
//! exactly the paper's eq. (5). Here phi' = 0: this is the point-mass model the
//! trims, the LPV models and the ground roll use; in the air the plant flies the
//! rigid body ([`crate::rigid_body`]), which reduces to it wings level.
//! Moving air enters through [`forces_in_air`] ([`crate::air`]).
//! Flat earth, constant g and mass, thrust along the body axis
//! through the c.g. SI units and radians throughout.

use nalgebra::SVector;

use crate::air::{self, AirMotion};
use crate::aircraft::Aircraft;
use crate::atmosphere::{self, G0};
use crate::lateral;
use crate::poststall;

/// Number of states in the paper's model, x = [V, alpha, theta, q, h].
pub const N_LON: usize = 5;
/// The paper's state vector [V (m/s), alpha (rad), theta (rad), q (rad/s), h (m)].
pub type LonVector = SVector<f64, N_LON>;
/// The full integrated state: the paper's five, then distance flown (m), north (m),
/// east (m), heading psi (rad) and bank phi (rad).
pub type StateVector = SVector<f64, 10>;
/// Input vector [elevator (rad), throttle (fraction 0..1)].
pub type InputVector = SVector<f64, 2>;
/// Disturbance vector [lift (N), drag (N), pitching moment (N m)].
pub type DisturbanceVector = SVector<f64, 3>;

/// Index of each state in [`LonVector`] and [`StateVector`].
pub mod idx {
    pub const AIRSPEED: usize = 0;
    pub const ALPHA: usize = 1;
    pub const THETA: usize = 2;
    pub const PITCH_RATE: usize = 3;
    pub const ALTITUDE: usize = 4;
    pub const DOWNRANGE: usize = 5;
    pub const NORTH: usize = 6;
    pub const EAST: usize = 7;
    pub const HEADING: usize = 8;
    pub const BANK: usize = 9;
    pub const ELEVATOR: usize = 0;
    pub const THROTTLE: usize = 1;
}

/// Truth state of the aircraft.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// True airspeed V, m/s.
    pub airspeed: f64,
    /// Angle of attack, rad.
    pub alpha: f64,
    /// Pitch angle, rad.
    pub theta: f64,
    /// Pitch rate q, rad/s.
    pub pitch_rate: f64,
    /// Altitude above mean sea level, m.
    pub altitude: f64,
    /// Distance flown over the ground along the track, m.
    pub downrange: f64,
    /// Position north of home on the local tangent plane, m.
    pub north: f64,
    /// Position east of home on the local tangent plane, m.
    pub east: f64,
    /// Heading psi (track: no wind, no sideslip), rad clockwise from north.
    pub heading: f64,
    /// Bank angle phi, rad, positive right wing down.
    pub bank: f64,
}

impl State {
    pub fn to_vector(&self) -> StateVector {
        StateVector::from_column_slice(&[
            self.airspeed,
            self.alpha,
            self.theta,
            self.pitch_rate,
            self.altitude,
            self.downrange,
            self.north,
            self.east,
            self.heading,
            self.bank,
        ])
    }

    pub fn from_vector(x: &StateVector) -> Self {
        Self {
            airspeed: x[0],
            alpha: x[1],
            theta: x[2],
            pitch_rate: x[3],
            altitude: x[4],
            downrange: x[5],
            north: x[6],
            east: x[7],
            heading: x[8],
            bank: x[9],
        }
    }

    /// The paper's five states.
    pub fn lon(&self) -> LonVector {
        LonVector::new(self.airspeed, self.alpha, self.theta, self.pitch_rate, self.altitude)
    }

    /// This state with the paper's five replaced (position, heading and bank kept).
    pub fn with_lon(&self, x: &LonVector) -> Self {
        Self { airspeed: x[0], alpha: x[1], theta: x[2], pitch_rate: x[3], altitude: x[4], ..*self }
    }

    /// Ground velocity (north, east), m/s: still air, so the air-relative velocity.
    pub fn velocity_ne(&self) -> (f64, f64) {
        let horizontal = self.airspeed * self.flight_path_angle().cos();
        let (s, c) = self.heading.sin_cos();
        (horizontal * c, horizontal * s)
    }

    /// Flight-path angle through the air mass, rad: gamma = theta - alpha wings
    /// level; banked, sin(gamma) = cos(a) sin(theta) - cos(phi) cos(theta) sin(a)
    /// (Euler pitch theta and bank phi, no sideslip: Stevens & Lewis eq. 2.4-?).
    pub fn flight_path_angle(&self) -> f64 {
        if self.bank == 0.0 {
            return self.theta - self.alpha;
        }
        let (sa, ca) = self.alpha.sin_cos();
        let (st, ct) = self.theta.sin_cos();
        (ca * st - self.bank.cos() * ct * sa).clamp(-1.0, 1.0).asin()
    }

    /// Vertical speed V sin(gamma), m/s (positive up; still air).
    pub fn climb_rate_mps(&self) -> f64 {
        self.airspeed * self.flight_path_angle().sin()
    }

    pub fn is_finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }
}

/// Actuator positions the airframe feels.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Controls {
    /// Elevator deflection de, rad (positive trailing edge down).
    pub elevator: f64,
    /// Throttle, fraction 0..1 (the paper's dt in percent divided by 100).
    pub throttle: f64,
}

impl Controls {
    pub fn to_vector(&self) -> InputVector {
        InputVector::new(self.elevator, self.throttle)
    }

    pub fn from_vector(u: &InputVector) -> Self {
        Self { elevator: u[0], throttle: u[1] }
    }
}

/// External forces and moment added to the aerodynamic ones: the paper's
/// disturbance channel w.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Disturbance {
    /// Added to lift, N (positive up, normal to the airspeed).
    pub lift: f64,
    /// Added to drag, N (positive opposing the airspeed).
    pub drag: f64,
    /// Added to the pitching moment, N m (positive nose up).
    pub pitch_moment: f64,
}

impl Disturbance {
    pub fn to_vector(&self) -> DisturbanceVector {
        DisturbanceVector::new(self.lift, self.drag, self.pitch_moment)
    }

    pub fn from_vector(w: &DisturbanceVector) -> Self {
        Self { lift: w[0], drag: w[1], pitch_moment: w[2] }
    }
}

/// Aerodynamic coefficients at one flight condition, paper eq. (2), (3), (6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub lift: f64,
    pub drag: f64,
    pub pitch_moment: f64,
}

/// Forces and moment on the airframe, N and N m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forces {
    pub lift: f64,
    pub drag: f64,
    pub pitch_moment: f64,
    pub thrust: f64,
}

/// C_L, C_D, C_m at (alpha, q, elevator) for shape xi: the wing's coefficients
/// over the whole alpha range ([`poststall::wing_coefficients`], the paper's
/// linear fits below the stall's break onset), plus the elevator and pitch-rate
/// terms of eq. (2), (6), which stay additive at every alpha.
pub fn coefficients(aircraft: &Aircraft, xi: f64, airspeed: f64, alpha: f64, pitch_rate: f64, elevator: f64) -> Coefficients {
    let c = aircraft.aero_at(xi);
    let wing = poststall::wing_coefficients(&c, &poststall::StallBreaks::from_aero(aircraft, &c), alpha);
    let q_hat = aircraft.mean_chord_m * pitch_rate / (2.0 * airspeed);
    Coefficients {
        lift: wing.lift + c.cl_elevator * elevator + c.cl_pitch_rate * q_hat,
        drag: wing.drag,
        pitch_moment: wing.pitch_moment + c.cm_elevator * elevator + c.cm_pitch_rate * q_hat,
    }
}

/// Air density the aircraft meets: ISA on its day ([`Aircraft::isa_offset_k`]), with
/// the altitude clamped into the model's range so that `f` is total; the plant
/// reports leaving the range.
pub fn density(aircraft: &Aircraft, altitude: f64) -> f64 {
    let h = altitude.clamp(atmosphere::FLOOR_M, atmosphere::CEILING_M);
    atmosphere::isa_offset(h, aircraft.isa_offset_k).map(|air| air.density).unwrap_or(f64::NAN)
}

/// Thrust at a throttle fraction, N: the fraction of the thrust available at full
/// power at this airspeed and altitude ([`crate::propulsion`]; the paper's
/// `max_thrust_n` x throttle at its trim point).
pub fn thrust(aircraft: &Aircraft, throttle: f64, airspeed: f64, altitude: f64) -> f64 {
    aircraft.available_thrust_n(airspeed, altitude) * throttle
}

/// Aerodynamic forces plus disturbance, and thrust, in still air.
pub fn forces(aircraft: &Aircraft, xi: f64, x: &StateVector, u: &InputVector, w: &DisturbanceVector) -> Forces {
    let (v, alpha, q) = (x[idx::AIRSPEED], x[idx::ALPHA], x[idx::PITCH_RATE]);
    let rho = density(aircraft, x[idx::ALTITUDE]);
    let qbar_s = 0.5 * rho * v * v * aircraft.wing_area(xi);
    let c = coefficients(aircraft, xi, v, alpha, q, u[idx::ELEVATOR]);
    Forces {
        lift: qbar_s * c.lift + w[0],
        drag: qbar_s * c.drag + w[1],
        pitch_moment: qbar_s * aircraft.mean_chord_m * c.pitch_moment + w[2],
        // `thrust` at the density already computed.
        thrust: aircraft.available_thrust_at_density_n(v, rho) * u[idx::THROTTLE],
    }
}

/// Forces in moving air ([`crate::air`]): the coefficients at the wing's angle
/// (alpha plus the flow's tilt, through the post-stall curve, so lift is capped
/// at the gust's angle), the dynamic pressure at the aerodynamic airspeed and
/// the wing's current area; lift and drag, normal and along the local flow,
/// turned back by the flow's tilt into the air-mass path's axes the state
/// equations use. Thrust at the aerodynamic airspeed.
pub fn forces_in_air(
    aircraft: &Aircraft,
    xi: f64,
    x: &StateVector,
    u: &InputVector,
    w: &DisturbanceVector,
    air: &AirMotion,
) -> Forces {
    if air.is_still() {
        return forces(aircraft, xi, x, u, w);
    }
    let aero = air::aero_velocity(x[idx::AIRSPEED], air);
    let v = aero.airspeed_mps.max(crate::ground::AERO_MIN_AIRSPEED_MPS);
    let qbar_s = 0.5 * density(aircraft, x[idx::ALTITUDE]) * v * v * aircraft.wing_area(xi);
    let c = coefficients(aircraft, xi, v, x[idx::ALPHA] + aero.flow_angle_rad, x[idx::PITCH_RATE], u[idx::ELEVATOR]);
    let (lift, drag) = (qbar_s * c.lift, qbar_s * c.drag);
    let (s, cs) = aero.flow_angle_rad.sin_cos();
    Forces {
        lift: lift * cs + drag * s + w[0],
        drag: drag * cs - lift * s + w[1],
        pitch_moment: qbar_s * aircraft.mean_chord_m * c.pitch_moment + w[2],
        thrust: thrust(aircraft, u[idx::THROTTLE], v, x[idx::ALTITUDE]),
    }
}

/// x_dot = f(x, u, xi, w), paper eq. (5) in a banked plane, plus the horizontal
/// kinematics; the bank's own rate is zero here (the plant's roll loop adds it).
pub fn derivative(aircraft: &Aircraft, xi: f64, x: &StateVector, u: &InputVector, w: &DisturbanceVector) -> StateVector {
    derivative_in_air(aircraft, xi, x, u, w, &AirMotion::default())
}

/// [`derivative`] in moving air: the forces of [`forces_in_air`]; V, alpha and the
/// path stay relative to the steady wind's air mass.
pub fn derivative_in_air(
    aircraft: &Aircraft,
    xi: f64,
    x: &StateVector,
    u: &InputVector,
    w: &DisturbanceVector,
    air: &AirMotion,
) -> StateVector {
    let (v, alpha, theta, q) = (x[idx::AIRSPEED], x[idx::ALPHA], x[idx::THETA], x[idx::PITCH_RATE]);
    let (heading, bank) = (x[idx::HEADING], x[idx::BANK]);
    let m = aircraft.mass_kg;
    let f = forces_in_air(aircraft, xi, x, u, w, air);
    let gamma = theta - alpha;
    let (sa, ca) = alpha.sin_cos();
    let (sg, cg) = gamma.sin_cos();
    let (spsi, cpsi) = heading.sin_cos();
    let ground = v * cg;
    StateVector::from_column_slice(&[
        (f.thrust * ca - f.drag) / m - G0 * sg,
        q - (f.thrust * sa + f.lift) * bank.cos() / (m * v) + G0 * cg / v,
        q,
        f.pitch_moment / aircraft.pitch_inertia_kg_m2,
        v * sg,
        ground,
        ground * cpsi,
        ground * spsi,
        lateral::turn_rate(v, bank),
        0.0,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_flight_kinematics() {
        let a = Aircraft::default_aircraft();
        let x = level(0.0);
        let xd = derivative(&a, 0.0, &x, &InputVector::new(-0.25, 0.55), &DisturbanceVector::zeros());
        assert!(xd[idx::ALTITUDE].abs() < 1e-12, "gamma = 0 gives no climb");
        assert!((xd[idx::DOWNRANGE] - 40.0).abs() < 1e-12);
        assert!((xd[idx::NORTH] - 40.0).abs() < 1e-12 && xd[idx::EAST].abs() < 1e-12, "heading north");
        assert_eq!(xd[idx::THETA], 0.0);
        assert_eq!(xd[idx::HEADING], 0.0, "wings level holds the heading");
    }

    fn level(bank: f64) -> StateVector {
        State { airspeed: 40.0, alpha: 0.1, theta: 0.1, altitude: 5000.0, bank, ..State::default() }.to_vector()
    }

    /// Bank tilts lift out of the vertical plane: the path curves down (alpha rises
    /// relative to wings level) by exactly L (1 - cos phi) / (m V), and the heading
    /// turns at g tan(phi) / V.
    #[test]
    fn bank_takes_lift_out_of_the_vertical_plane() {
        let a = Aircraft::default_aircraft();
        let u = InputVector::new(-0.25, 0.55);
        let w = DisturbanceVector::zeros();
        let phi = 30f64.to_radians();
        let flat = derivative(&a, 0.0, &level(0.0), &u, &w);
        let banked = derivative(&a, 0.0, &level(phi), &u, &w);
        let f = forces(&a, 0.0, &level(0.0), &u, &w);
        let lost = (f.thrust * 0.1f64.sin() + f.lift) * (1.0 - phi.cos()) / (a.mass_kg * 40.0);
        assert!((banked[idx::ALPHA] - flat[idx::ALPHA] - lost).abs() < 1e-12);
        assert_eq!(banked[idx::AIRSPEED], flat[idx::AIRSPEED], "bank does no work");
        assert!((banked[idx::HEADING] - G0 * phi.tan() / 40.0).abs() < 1e-12);
    }

    #[test]
    fn disturbance_enters_with_the_right_sign() {
        let a = Aircraft::default_aircraft();
        let x = level(0.0);
        let u = InputVector::new(-0.25, 0.55);
        let base = derivative(&a, 0.0, &x, &u, &DisturbanceVector::zeros());
        let up = derivative(&a, 0.0, &x, &u, &DisturbanceVector::new(100.0, 0.0, 0.0));
        assert!(up[idx::ALPHA] < base[idx::ALPHA], "more lift curves the path up, so alpha falls");
        let drag = derivative(&a, 0.0, &x, &u, &DisturbanceVector::new(0.0, 100.0, 0.0));
        assert!((base[0] - drag[0] - 100.0 / a.mass_kg).abs() < 1e-12);
        let nose_up = derivative(&a, 0.0, &x, &u, &DisturbanceVector::new(0.0, 0.0, 100.0));
        assert!((nose_up[3] - base[3] - 100.0 / a.pitch_inertia_kg_m2).abs() < 1e-12);
    }

    /// Moving air: an updraft tilts the flow by atan(w / V) and the coefficients
    /// follow at the wing's angle; past the stall the post-stall curve caps the
    /// lift (a linear lift would keep growing), and the force scales with the
    /// wing's current area (the morph doubles it).
    #[test]
    fn an_updraft_acts_at_the_wings_angle_on_the_current_area() {
        let a = Aircraft::default_aircraft();
        let x = level(0.0);
        let u = InputVector::new(-0.25, 0.55);
        let w = DisturbanceVector::zeros();
        let still = forces_in_air(&a, 0.0, &x, &u, &w, &AirMotion::default());
        assert_eq!(still, forces(&a, 0.0, &x, &u, &w), "still air is the paper's model");
        let lift_at = |xi: f64, up_mps: f64| {
            let air = AirMotion { up_mps, ..AirMotion::default() };
            let f = forces_in_air(&a, xi, &x, &u, &w, &air);
            let aero = air::aero_velocity(40.0, &air);
            let qbar_s = 0.5 * density(&a, 5000.0) * aero.airspeed_mps.powi(2) * a.wing_area(xi);
            let c = coefficients(&a, xi, aero.airspeed_mps, 0.1 + aero.flow_angle_rad, 0.0, -0.25);
            let (s, cs) = aero.flow_angle_rad.sin_cos();
            assert!((f.lift - qbar_s * (c.lift * cs + c.drag * s)).abs() < 1e-9 * f.lift.abs());
            (f.lift, c.lift)
        };
        let (small, _) = lift_at(0.0, 1.0);
        assert!(small > still.lift, "an updraft lifts");
        let stall = crate::stall::stall_alpha(&a, 0.0);
        let deep = 40.0 * (stall + 0.35 - 0.1).tan(); // 20 deg past the stall
        let (_, cl_deep) = lift_at(0.0, deep);
        let linear = a.aero_at(0.0).cl_alpha * (stall + 0.35);
        assert!(cl_deep < a.aero.cl_max && cl_deep < 0.7 * linear, "capped past the stall: {cl_deep} vs linear {linear}");
        let (gust0, _) = lift_at(0.0, 2.0);
        let (gust1, _) = lift_at(1.0, 2.0);
        let (base0, base1) = (still.lift, forces(&a, 1.0, &x, &u, &w).lift);
        let ratio = (gust1 - base1) / (gust0 - base0);
        assert!(ratio > 1.5, "the long wing feels the gust more: {ratio}");
    }
}
