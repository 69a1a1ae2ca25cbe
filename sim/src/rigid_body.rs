//! The six-degree-of-freedom rigid body: the paper's longitudinal states plus
//! sideslip beta, roll rate p, yaw rate r, with bank phi and heading psi as
//! Euler angles, driven by ailerons and rudder through the derivatives of
//! [`crate::lateral_derivatives`].
//!
//! Stevens, Lewis & Johnson, *Aircraft Control and Simulation*, 3rd ed., 2016,
//! sec. 2.5 (flat earth, V/alpha/beta form, body-axis rates, Euler angles),
//! with the forces of lift L, drag D (the paper's, [`crate::dynamics`]) and side
//! force Y, thrust T along the body x axis:
//!
//! ```text
//! V'     = (T cos a cos b - D) / m + g1
//! a'     = q - (p cos a + r sin a) tan b - (L + T sin a) / (m V cos b) + g3 / (V cos b)
//! b'     = p sin a - r cos a + (Y - T cos a sin b) / (m V) + g2 / V
//! g1 = g (-cos a cos b sin theta + sin b sin phi cos theta + sin a cos b cos phi cos theta)
//! g2 = g ( cos b sin phi cos theta + sin b (cos a sin theta - sin a cos phi cos theta))
//! g3 = g ( cos a cos phi cos theta + sin a sin theta)
//! p'     = (c1 r + c2 p) q + c3 Lr + c4 N
//! q'     = M / I_y + c5 p r - c6 (p^2 - r^2)
//! r'     = (c8 p - c2 r) q + c4 Lr + c9 N
//! phi'   = p + tan(theta) (q sin phi + r cos phi)
//! theta' = q cos phi - r sin phi
//! psi'   = (q sin phi + r cos phi) / cos(theta)
//! [north', east', -h'] = C_nb(phi, theta, psi) V (cos a cos b, sin b, sin a cos b)
//! ```
//! (c1..c9 from I_xx, I_y, I_zz, I_xz as in Stevens & Lewis eq. 1.8-?; Lr, N the rolling
//! and yawing moments in body axes). In symmetric flight (beta = p = r = phi = 0, no
//! aileron or rudder) every lateral term vanishes and the longitudinal rows are the
//! paper's eq. (5) term for term: the rigid body flies the paper's model to rounding.
//!
//! The lateral coefficients are the stability-axis derivatives at the wing's angle
//! (alpha plus the gust's tilt), turned into body axes by alpha; the side force is
//! taken as the wind-axis cross force (small beta). Moving air ([`crate::air`]):
//! the gust's side component tilts the flow as its vertical one tilts alpha, so the
//! fin and the dihedral meet beta_aero = beta - atan(v_g / (V - u_g)); longitudinal
//! forces are those of [`crate::dynamics::forces_in_air`] (their sideslip
//! dependence is neglected). Ailerons and rudder move at their rates inside their
//! travel ([`SurfaceActuators`]).
//!
//! Here the heading psi is the nose's; the track differs from it by the sideslip.

use nalgebra::SVector;

use crate::actuators::{ActuatorCommand, ActuatorFaults, Actuators};
use crate::air::{self, AirMotion};
use crate::aircraft::Aircraft;
use crate::atmosphere::{CEILING_M, FLOOR_M, G0};
use crate::dynamics::{self, idx, Disturbance, DisturbanceVector, InputVector, StateVector};
use crate::integrator::rk4_step;
use crate::lateral_derivatives::{self, LateralInertia};
use crate::plant::{PlantError, MIN_VALID_AIRSPEED_MPS};
use crate::poststall::ALPHA_LIMIT_RAD;
use crate::trim::Trim;

/// The rigid body's state: [`StateVector`]'s ten, then sideslip beta (rad), roll
/// rate p and yaw rate r (rad/s, body axes).
pub type RigidBodyVector = SVector<f64, 13>;

/// Index of the lateral states in [`RigidBodyVector`] (the first ten are [`idx`]'s).
pub mod lat_idx {
    pub const SIDESLIP: usize = 10;
    pub const ROLL_RATE: usize = 11;
    pub const YAW_RATE: usize = 12;
}

/// Aileron and rudder deflections, rad (positive aileron rolls right, positive
/// rudder yaws the nose left: trailing edge left).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Surfaces {
    pub aileron: f64,
    pub rudder: f64,
}

/// The aileron and rudder servos: each slews toward its command at its rate,
/// inside its travel; a non-finite command holds the surface.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SurfaceActuators {
    pub position: Surfaces,
}

impl SurfaceActuators {
    pub fn step(&mut self, aircraft: &Aircraft, cmd: &Surfaces, dt: f64) {
        let lim = &aircraft.actuators;
        let slew = |from: f64, to: f64, max_deg: f64, rate_dps: f64| {
            if !to.is_finite() {
                return from;
            }
            let target = to.clamp(-max_deg.to_radians(), max_deg.to_radians());
            let step = rate_dps.to_radians() * dt;
            from + (target - from).clamp(-step, step)
        };
        self.position.aileron = slew(self.position.aileron, cmd.aileron, lim.aileron_max_deg, lim.aileron_rate_max_dps);
        self.position.rudder = slew(self.position.rudder, cmd.rudder, lim.rudder_max_deg, lim.rudder_rate_max_dps);
    }
}

/// The inertia coefficients c1..c9 of the moment equations (Stevens & Lewis).
#[derive(Clone, Copy, Debug, PartialEq)]
struct InertiaCoefficients {
    c: [f64; 10],
}

impl InertiaCoefficients {
    fn new(i: &LateralInertia, iy: f64) -> Self {
        let (ix, iz, ixz) = (i.ixx, i.izz, i.ixz);
        let gamma = ix * iz - ixz * ixz;
        Self {
            c: [
                0.0,
                ((iy - iz) * iz - ixz * ixz) / gamma,
                (ix - iy + iz) * ixz / gamma,
                iz / gamma,
                ixz / gamma,
                (iz - ix) / iy,
                ixz / iy,
                1.0 / iy,
                (ix * (ix - iy) + ixz * ixz) / gamma,
                ix / gamma,
            ],
        }
    }
}

/// The lateral forces and moments in body axes: side force (N), rolling and
/// yawing moments (N m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LateralLoads {
    pub side_force: f64,
    pub roll_moment: f64,
    pub yaw_moment: f64,
}

/// The lateral loads at state `x` with surfaces `s` in `air`, at shape xi.
pub fn lateral_loads(aircraft: &Aircraft, xi: f64, x: &RigidBodyVector, s: &Surfaces, air: &AirMotion) -> LateralLoads {
    let (v, alpha) = (x[idx::AIRSPEED], x[idx::ALPHA]);
    let (p, r) = (x[lat_idx::ROLL_RATE], x[lat_idx::YAW_RATE]);
    let aero = air::aero_velocity(v, air);
    let va = aero.airspeed_mps.max(crate::ground::AERO_MIN_AIRSPEED_MPS);
    let wing_alpha = alpha + aero.flow_angle_rad;
    let beta = x[lat_idx::SIDESLIP] - air.side_mps.atan2(v - air.along_mps);
    let d = lateral_derivatives::derivatives(aircraft, xi, wing_alpha);
    let (b, qs) = (aircraft.span(xi), 0.5 * dynamics::density(aircraft, x[idx::ALTITUDE]) * va * va * aircraft.wing_area(xi));
    let (sa, ca) = wing_alpha.sin_cos();
    // Body rates into stability axes, non-dimensional.
    let k = b / (2.0 * va);
    let (ps, rs) = ((p * ca + r * sa) * k, (r * ca - p * sa) * k);
    let cy = d.cy_beta * beta + d.cy_p * ps + d.cy_r * rs + d.cy_rudder * s.rudder;
    let cl = d.cl_beta * beta + d.cl_p * ps + d.cl_r * rs + d.cl_aileron * s.aileron + d.cl_rudder * s.rudder;
    let cn = d.cn_beta * beta + d.cn_p * ps + d.cn_r * rs + d.cn_aileron * s.aileron + d.cn_rudder * s.rudder;
    LateralLoads { side_force: qs * cy, roll_moment: qs * b * (cl * ca - cn * sa), yaw_moment: qs * b * (cl * sa + cn * ca) }
}

/// x' = f(x, u, s, xi, w, air) of the rigid body (module docs). Allocation-free.
pub fn derivative(
    aircraft: &Aircraft,
    xi: f64,
    x: &RigidBodyVector,
    u: &InputVector,
    s: &Surfaces,
    w: &DisturbanceVector,
    air: &AirMotion,
) -> RigidBodyVector {
    let lon = StateVector::from_fn(|i, _| x[i]);
    let f = dynamics::forces_in_air(aircraft, xi, &lon, u, w, air);
    let lat = lateral_loads(aircraft, xi, x, s, air);
    let (v, alpha, theta, q) = (x[idx::AIRSPEED], x[idx::ALPHA], x[idx::THETA], x[idx::PITCH_RATE]);
    let (psi, phi) = (x[idx::HEADING], x[idx::BANK]);
    let (beta, p, r) = (x[lat_idx::SIDESLIP], x[lat_idx::ROLL_RATE], x[lat_idx::YAW_RATE]);
    let m = aircraft.mass_kg;
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let (sy, cy) = psi.sin_cos();
    let g1 = G0 * (-ca * cb * st + sb * sp * ct + sa * cb * cp * ct);
    let g2 = G0 * (cb * sp * ct + sb * (ca * st - sa * cp * ct));
    let g3 = G0 * (ca * cp * ct + sa * st);
    let inertia = lateral_derivatives::inertia(aircraft, xi);
    let c = InertiaCoefficients::new(&inertia, aircraft.pitch_inertia_kg_m2).c;
    // Body velocity relative to the air mass, turned into north, east, down.
    let (u_b, v_b, w_b) = (v * ca * cb, v * sb, v * sa * cb);
    let vn = ct * cy * u_b + (sp * st * cy - cp * sy) * v_b + (cp * st * cy + sp * sy) * w_b;
    let ve = ct * sy * u_b + (sp * st * sy + cp * cy) * v_b + (cp * st * sy - sp * cy) * w_b;
    let vd = -st * u_b + sp * ct * v_b + cp * ct * w_b;
    let mut xd = RigidBodyVector::zeros();
    xd[idx::AIRSPEED] = (f.thrust * ca * cb - f.drag) / m + g1;
    xd[idx::ALPHA] = q - (p * ca + r * sa) * sb / cb - (f.thrust * sa + f.lift) / (m * v * cb) + g3 / (v * cb);
    xd[idx::THETA] = q * cp - r * sp;
    xd[idx::PITCH_RATE] = f.pitch_moment / aircraft.pitch_inertia_kg_m2 + c[5] * p * r - c[6] * (p * p - r * r);
    xd[idx::ALTITUDE] = -vd;
    xd[idx::DOWNRANGE] = vn.hypot(ve);
    xd[idx::NORTH] = vn;
    xd[idx::EAST] = ve;
    xd[idx::HEADING] = (q * sp + r * cp) / ct;
    xd[idx::BANK] = p + st / ct * (q * sp + r * cp);
    xd[lat_idx::SIDESLIP] = p * sa - r * ca + (lat.side_force - f.thrust * ca * sb) / (m * v) + g2 / v;
    xd[lat_idx::ROLL_RATE] = (c[1] * r + c[2] * p) * q + c[3] * lat.roll_moment + c[4] * lat.yaw_moment;
    xd[lat_idx::YAW_RATE] = (c[8] * p - c[2] * r) * q + c[4] * lat.roll_moment + c[9] * lat.yaw_moment;
    xd
}

/// The rigid body stepped as [`crate::plant::Plant`] steps the coordinated-turn
/// model: actuators first (their positions held over the step, the faults acting
/// between command and surface), then RK4 in the air (no ground contact).
#[derive(Clone, Debug)]
pub struct RigidBodyPlant {
    aircraft: Aircraft,
    x: RigidBodyVector,
    actuators: Actuators,
    surfaces: SurfaceActuators,
    faults: ActuatorFaults,
    time_s: f64,
}

impl RigidBodyPlant {
    /// In symmetric flight at a trim point, the surfaces neutral.
    pub fn at_trim(aircraft: Aircraft, trim: &Trim) -> Self {
        let actuators = Actuators { controls: trim.controls, xi: trim.xi, bank_command: 0.0 };
        Self {
            aircraft,
            x: symmetric(&trim.state.to_vector()),
            actuators,
            surfaces: SurfaceActuators::default(),
            faults: ActuatorFaults::default(),
            time_s: 0.0,
        }
    }

    /// Advances by `dt` s under `cmd` (elevator, throttle, xi; its bank and slip are
    /// the coordinated-turn model's and unused here) and the surface command `surfaces`.
    /// A step the model cannot take leaves the state as it was and says why.
    pub fn step(
        &mut self,
        cmd: &ActuatorCommand,
        surfaces: &Surfaces,
        disturbance: &Disturbance,
        air: &AirMotion,
        dt: f64,
    ) -> Result<(), PlantError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PlantError::InvalidStep(dt));
        }
        let (mut actuators, mut servos) = (self.actuators, self.surfaces);
        actuators.step(&self.aircraft, cmd, &self.faults, dt);
        servos.step(&self.aircraft, surfaces, dt);
        let (u, w, xi, s) = (actuators.controls.to_vector(), disturbance.to_vector(), actuators.xi, servos.position);
        let a = &self.aircraft;
        let x = rk4_step(|x: &RigidBodyVector| derivative(a, xi, x, &u, &s, &w, air), &self.x, dt);
        let time_s = self.time_s + dt;
        if !x.iter().all(|v| v.is_finite()) {
            return Err(PlantError::NonFinite { time_s });
        }
        if x[idx::AIRSPEED] < MIN_VALID_AIRSPEED_MPS {
            return Err(PlantError::AirspeedTooLow { airspeed_mps: x[idx::AIRSPEED], time_s });
        }
        if !(FLOOR_M..=CEILING_M).contains(&x[idx::ALTITUDE]) {
            return Err(PlantError::AltitudeOutOfRange { altitude_m: x[idx::ALTITUDE], time_s });
        }
        if x[idx::ALPHA].abs() > ALPHA_LIMIT_RAD || x[lat_idx::SIDESLIP].abs() > ALPHA_LIMIT_RAD {
            return Err(PlantError::AlphaBeyondModel { alpha_deg: x[idx::ALPHA].to_degrees(), time_s });
        }
        (self.x, self.actuators, self.surfaces, self.time_s) = (x, actuators, servos, time_s);
        Ok(())
    }

    /// The thirteen states ([`idx`], [`lat_idx`]).
    pub fn state(&self) -> &RigidBodyVector {
        &self.x
    }

    pub fn aircraft(&self) -> &Aircraft {
        &self.aircraft
    }

    /// Elevator, throttle and xi as the actuators hold them.
    pub fn actuators(&self) -> &Actuators {
        &self.actuators
    }

    /// Aileron and rudder as the servos hold them.
    pub fn surfaces(&self) -> Surfaces {
        self.surfaces.position
    }

    /// Injects (or clears) elevator, throttle and morph faults from the next step on.
    pub fn set_faults(&mut self, faults: ActuatorFaults) {
        self.faults = faults;
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }
}

/// The ten states of [`StateVector`] with zero sideslip and body rates p = r = 0.
pub fn symmetric(x: &StateVector) -> RigidBodyVector {
    RigidBodyVector::from_fn(|i, _| if i < 10 { x[i] } else { 0.0 })
}

#[cfg(test)]
mod tests;
