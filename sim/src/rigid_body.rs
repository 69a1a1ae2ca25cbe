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

use crate::air::{self, AirMotion};
use crate::aircraft::Aircraft;
use crate::atmosphere::G0;
use crate::dynamics::{self, idx, DisturbanceVector, InputVector, StateVector};
use crate::lateral_derivatives::{self, LateralInertia};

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
    let (beta, p, r) = (x[lat_idx::SIDESLIP], x[lat_idx::ROLL_RATE], x[lat_idx::YAW_RATE]);
    // Symmetric flight in symmetric air: every lateral load and coupling is zero (the
    // paper's sweeps fly here; the derivatives and inertias are not needed).
    let symmetric = beta == 0.0 && p == 0.0 && r == 0.0 && s.aileron == 0.0 && s.rudder == 0.0 && air.side_mps == 0.0;
    let (lat, c) = if symmetric {
        (LateralLoads { side_force: 0.0, roll_moment: 0.0, yaw_moment: 0.0 }, [0.0; 10])
    } else {
        let inertia = lateral_derivatives::inertia(aircraft, xi);
        (lateral_loads(aircraft, xi, x, s, air), InertiaCoefficients::new(&inertia, aircraft.pitch_inertia_kg_m2).c)
    };
    let (v, alpha, theta, q) = (x[idx::AIRSPEED], x[idx::ALPHA], x[idx::THETA], x[idx::PITCH_RATE]);
    let (psi, phi) = (x[idx::HEADING], x[idx::BANK]);
    let m = aircraft.mass_kg;
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let g1 = G0 * (-ca * cb * st + sb * sp * ct + sa * cb * cp * ct);
    let g2 = G0 * (cb * sp * ct + sb * (ca * st - sa * cp * ct));
    let g3 = G0 * (ca * cp * ct + sa * st);
    // Body velocity relative to the air mass, turned into north, east, down.
    let [vn, ve, vd] = ned_from_body(phi, theta, psi, [v * ca * cb, v * sb, v * sa * cb]);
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

/// The rigid body's lateral states beside [`StateVector`]'s ten.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LateralState {
    /// Sideslip beta of the air-mass velocity, rad (positive: the air from the right).
    pub sideslip_rad: f64,
    /// Body roll rate p, rad/s.
    pub roll_rate_radps: f64,
    /// Body yaw rate r, rad/s.
    pub yaw_rate_radps: f64,
}

impl LateralState {
    /// The rigid body in the steady coordinated turn of a point-mass state
    /// ([`crate::dynamics`]: theta = alpha + gamma, q = 0 in the banked plane): the
    /// Euler pitch theta with cos(a) sin(theta) - cos(phi) cos(theta) sin(a) =
    /// sin(gamma), and the body rates of the heading rate psi' = g tan(phi) / V,
    /// p = -psi' sin(theta), q = psi' sin(phi) cos(theta), r = psi' cos(phi) cos(theta).
    pub fn coordinated_turn(state: &dynamics::State) -> (dynamics::State, Self) {
        if state.bank == 0.0 {
            return (*state, Self::default());
        }
        let gamma = state.theta - state.alpha;
        let (a, b) = (state.alpha.cos(), state.bank.cos() * state.alpha.sin());
        let theta = b.atan2(a) + (gamma.sin() / a.hypot(b)).clamp(-1.0, 1.0).asin();
        let heading_rate = crate::lateral::turn_rate(state.airspeed, state.bank);
        let (st, ct) = theta.sin_cos();
        let rigid = dynamics::State { theta, pitch_rate: heading_rate * state.bank.sin() * ct, ..*state };
        let lateral =
            Self { sideslip_rad: 0.0, roll_rate_radps: -heading_rate * st, yaw_rate_radps: heading_rate * state.bank.cos() * ct };
        (rigid, lateral)
    }

    pub fn is_finite(&self) -> bool {
        self.sideslip_rad.is_finite() && self.roll_rate_radps.is_finite() && self.yaw_rate_radps.is_finite()
    }
}

/// The thirteen states from the ten and the lateral three.
pub fn joined(x: &StateVector, lateral: &LateralState) -> RigidBodyVector {
    let mut full = symmetric(x);
    full[lat_idx::SIDESLIP] = lateral.sideslip_rad;
    full[lat_idx::ROLL_RATE] = lateral.roll_rate_radps;
    full[lat_idx::YAW_RATE] = lateral.yaw_rate_radps;
    full
}

/// The ten states and the lateral three of the thirteen.
pub fn split(x: &RigidBodyVector) -> (StateVector, LateralState) {
    let lateral = LateralState {
        sideslip_rad: x[lat_idx::SIDESLIP],
        roll_rate_radps: x[lat_idx::ROLL_RATE],
        yaw_rate_radps: x[lat_idx::YAW_RATE],
    };
    (StateVector::from_fn(|i, _| x[i]), lateral)
}

/// Velocity through the air mass, north, east, down, m/s: the body velocity
/// V (cos a cos b, sin b, sin a cos b) turned by the attitude (phi, theta, psi).
pub fn air_velocity_ned(state: &dynamics::State, lateral: &LateralState) -> [f64; 3] {
    let (sa, ca) = state.alpha.sin_cos();
    let (sb, cb) = lateral.sideslip_rad.sin_cos();
    let v = state.airspeed;
    ned_from_body(state.bank, state.theta, state.heading, [v * ca * cb, v * sb, v * sa * cb])
}

/// A body-axis vector in north, east, down at Euler angles (phi, theta, psi).
fn ned_from_body(phi: f64, theta: f64, psi: f64, b: [f64; 3]) -> [f64; 3] {
    let (sp, cp) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sy, cy) = psi.sin_cos();
    [
        ct * cy * b[0] + (sp * st * cy - cp * sy) * b[1] + (cp * st * cy + sp * sy) * b[2],
        ct * sy * b[0] + (sp * st * sy + cp * cy) * b[1] + (cp * st * sy - sp * cy) * b[2],
        -st * b[0] + sp * ct * b[1] + cp * ct * b[2],
    ]
}

/// The ten states of [`StateVector`] with zero sideslip and body rates p = r = 0.
pub fn symmetric(x: &StateVector) -> RigidBodyVector {
    RigidBodyVector::from_fn(|i, _| if i < 10 { x[i] } else { 0.0 })
}

#[cfg(test)]
mod tests;
