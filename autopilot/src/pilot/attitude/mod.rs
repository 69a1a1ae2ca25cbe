//! The inner loops under the guidance and the manual modes: ArduPlane's roll
//! attitude controller (AP_RollController) turns a bank demand into aileron, its
//! yaw damper and turn coordinator (AP_YawController) and the rudder mix
//! (`KFF_RDDRMIX`) into rudder; its pitch attitude controller (AP_PitchController,
//! [`pitch`]) flies FBWA's and STABILIZE's pitch. In the automatic modes the
//! longitudinal controllers (the paper's MPC family, the takeoff and landing laws)
//! command the elevator themselves.
//!
//! ```text
//! roll:  p_dem = sat((phi_dem - phi) / RLL2SRV_TCONST, RLL2SRV_RMAX)
//!        out   = FF p_dem s / eas2tas + (P e + I int e dt + D e') s^2 ,  e = p_dem - p
//! yaw:   r_off = g sin(phi) / V YAW2SRV_RLL,   r_hp = washout(r - r_off, 0.2 rad/s)
//!        int  += -YAW2SRV_INT (YAW2SRV_SLIP a_y + r_hp) dt  (within YAW2SRV_IMAX)
//!        out   = YAW2SRV_DAMP (int - r_hp) s^2 + KFF_RDDRMIX out_roll
//! ```
//! with `s` ArduPlane's speed scaler `SCALING_SPEED / EAS` and outputs in
//! ArduPlane's units (45 = full travel), rates in deg/s as its parameters are
//! written (Plane::calc_speed_scaler, AP_RollController::_get_rate_out,
//! AP_YawController::get_servo_out, ArduPlane 4.5). The roll rate PID's target
//! and derivative filters are `RLL_RATE_FLTT` and `RLL_RATE_FLTD`.

pub mod pitch;
pub mod rate_pid;

use interface::names;
use interface::params::ParamTable;
use sim::atmosphere::G0;

use self::rate_pid::{RateGains, RatePid, FULL_TRAVEL};
/// The yaw damper's washout, rad/s (AP_YawController's 0.2 rad/s high-pass).
const YAW_WASHOUT_RADPS: f64 = 0.2;

/// What the inner loops read each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeInput {
    pub bank_rad: f64,
    /// Body roll and yaw rates, rad/s.
    pub roll_rate_radps: f64,
    pub yaw_rate_radps: f64,
    /// Body lateral specific force, m/s^2 (positive right).
    pub lateral_accel_mps2: f64,
    /// Equivalent and true airspeed, m/s.
    pub eas_mps: f64,
    pub tas_mps: f64,
    /// The gains' scale at the wing's shape now ([`GainSchedule`]).
    pub schedule: GainSchedule,
}

/// The morph changes roll and yaw power several-fold: the gains are written for
/// the short wing (xi = 0) and scaled by the ratio of what the surfaces must do at
/// the shape flown to what they must do at xi = 0, from the lateral derivatives and
/// inertias ([`sim::lateral_derivatives`]): aileron per roll rate b (-C_l_p) /
/// C_l_da (the roll mode's steady state), rudder per yaw acceleration I_zz / (S b
/// C_n_dr), and rudder per aileron for the adverse yaw C_n_da / C_n_dr.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainSchedule {
    pub roll: f64,
    pub yaw: f64,
    pub mix: f64,
}

impl Default for GainSchedule {
    fn default() -> Self {
        Self { roll: 1.0, yaw: 1.0, mix: 1.0 }
    }
}

impl GainSchedule {
    /// The schedule at shape `xi` and angle of attack `alpha_rad`.
    pub fn at(aircraft: &sim::Aircraft, xi: f64, alpha_rad: f64) -> Self {
        use sim::lateral_derivatives::{derivatives, inertia};
        let needs = |xi: f64| {
            let d = derivatives(aircraft, xi, alpha_rad);
            let izz = inertia(aircraft, xi).izz;
            let b = aircraft.span(xi);
            (b * -d.cl_p / d.cl_aileron, izz / (aircraft.wing_area(xi) * b * -d.cn_rudder), d.cn_aileron / d.cn_rudder)
        };
        let (now, short) = (needs(xi.clamp(0.0, 1.0)), needs(0.0));
        let ratio = |a: f64, b: f64| if (a / b).is_finite() && a / b > 0.0 { a / b } else { 1.0 };
        Self { roll: ratio(now.0, short.0), yaw: ratio(now.1, short.1), mix: ratio(now.2, short.2) }
    }
}

/// The gains, as the parameters hold them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Gains {
    tconst_s: f64,
    rmax_dps: f64,
    rate: RateGains,
    yaw_slip: f64,
    yaw_int: f64,
    yaw_damp: f64,
    yaw_rll: f64,
    yaw_imax: f64,
    rudder_mix: f64,
    scaling_speed_mps: f64,
    airspeed_min_mps: f64,
    airspeed_max_mps: f64,
}

impl Gains {
    fn read(params: &ParamTable) -> Self {
        let r = |n: &str| params.get(n).unwrap_or_else(|| ParamTable::default_of(n));
        Self {
            tconst_s: r(names::RLL2SRV_TCONST).max(0.05),
            rmax_dps: r(names::RLL2SRV_RMAX),
            rate: RateGains::read(
                params,
                [
                    names::RLL_RATE_P,
                    names::RLL_RATE_I,
                    names::RLL_RATE_D,
                    names::RLL_RATE_FF,
                    names::RLL_RATE_IMAX,
                    names::RLL_RATE_FLTT,
                    names::RLL_RATE_FLTD,
                ],
            ),
            yaw_slip: r(names::YAW2SRV_SLIP),
            yaw_int: r(names::YAW2SRV_INT),
            yaw_damp: r(names::YAW2SRV_DAMP),
            yaw_rll: r(names::YAW2SRV_RLL),
            yaw_imax: r(names::YAW2SRV_IMAX),
            rudder_mix: r(names::KFF_RDDRMIX),
            scaling_speed_mps: r(names::SCALING_SPEED),
            airspeed_min_mps: r(names::AIRSPEED_MIN),
            airspeed_max_mps: r(names::AIRSPEED_MAX),
        }
    }
}

/// ArduPlane's speed scaler (Plane::calc_speed_scaler): `SCALING_SPEED / EAS` inside
/// its limits, from the airspeed limits.
pub fn speed_scaler(scaling_speed_mps: f64, airspeed_min_mps: f64, airspeed_max_mps: f64, eas_mps: f64) -> f64 {
    let lo = (0.5f64).min(scaling_speed_mps / (2.0 * airspeed_max_mps));
    let hi = (2.0f64).max(scaling_speed_mps / (0.7 * airspeed_min_mps));
    if eas_mps > 0.0001 {
        (scaling_speed_mps / eas_mps).clamp(lo, hi)
    } else {
        hi
    }
}

/// The equivalent airspeed of true airspeed `tas_mps` in air of `density_kgpm3`, m/s.
pub fn eas_mps(tas_mps: f64, density_kgpm3: f64) -> f64 {
    let sea_level = sim::atmosphere::P0 / (sim::atmosphere::R_AIR * sim::atmosphere::T0);
    tas_mps * (density_kgpm3 / sea_level).max(0.0).sqrt()
}

/// The schedule is evaluated again when xi or alpha has moved this much since.
const SCHEDULE_XI_STEP: f64 = 0.01;
const SCHEDULE_ALPHA_STEP_RAD: f64 = 0.25 * std::f64::consts::PI / 180.0;

/// The roll and yaw loops' memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeLoops {
    gains: Gains,
    /// The gain schedule and the xi and alpha it was evaluated at.
    schedule: Option<(GainSchedule, f64, f64)>,
    roll: RatePid,
    yaw_integrator: f64,
    rate_hp_in_dps: f64,
    rate_hp_out_dps: f64,
    fresh: bool,
}

/// Aileron and rudder in ArduPlane's units (45 = full travel either way).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SurfaceDemand {
    pub aileron: f64,
    pub rudder: f64,
}

impl SurfaceDemand {
    /// The demand as the airframe's aileron and rudder, rad, inside their travel.
    /// ArduPlane's positive rudder yaws the nose right, the airframe's left.
    pub fn to_radians(self, aileron_max_deg: f64, rudder_max_deg: f64) -> (f64, f64) {
        let scale = |out: f64, max_deg: f64| (out / FULL_TRAVEL).clamp(-1.0, 1.0) * max_deg.to_radians();
        (scale(self.aileron, aileron_max_deg), -scale(self.rudder, rudder_max_deg))
    }
}

impl AttitudeLoops {
    pub fn new(params: &ParamTable) -> Self {
        Self::new_with(Gains::read(params))
    }

    /// Takes the gains from `params` (a PARAM_SET); the loops' memory stays.
    pub fn read_params(&mut self, params: &ParamTable) {
        self.gains = Gains::read(params);
    }

    /// Forgets the integrators and filters (on the ground, or a new flight).
    pub fn reset(&mut self) {
        *self = Self { schedule: self.schedule, ..Self::new_with(self.gains) };
    }

    /// [`GainSchedule::at`], evaluated again only when xi or alpha has moved since.
    pub fn schedule_at(&mut self, aircraft: &sim::Aircraft, xi: f64, alpha_rad: f64) -> GainSchedule {
        match self.schedule {
            Some((s, at_xi, at_alpha))
                if (xi - at_xi).abs() < SCHEDULE_XI_STEP && (alpha_rad - at_alpha).abs() < SCHEDULE_ALPHA_STEP_RAD =>
            {
                s
            }
            _ => {
                let s = GainSchedule::at(aircraft, xi, alpha_rad);
                self.schedule = Some((s, xi, alpha_rad));
                s
            }
        }
    }

    fn new_with(gains: Gains) -> Self {
        Self {
            gains,
            schedule: None,
            roll: RatePid::default(),
            yaw_integrator: 0.0,
            rate_hp_in_dps: 0.0,
            rate_hp_out_dps: 0.0,
            fresh: true,
        }
    }

    fn speed_scaler(&self, eas_mps: f64) -> f64 {
        speed_scaler(self.gains.scaling_speed_mps, self.gains.airspeed_min_mps, self.gains.airspeed_max_mps, eas_mps)
    }

    /// One step of `dt` s toward `bank_demand_rad` with the rudder coordinating
    /// (`rudder_override`: a rudder the caller flies itself, in ArduPlane units).
    pub fn step(&mut self, bank_demand_rad: f64, rudder_override: Option<f64>, x: &AttitudeInput, dt: f64) -> SurfaceDemand {
        let g = self.gains;
        let scaler = self.speed_scaler(x.eas_mps);
        let eas2tas = if x.eas_mps > 0.0 { (x.tas_mps / x.eas_mps).max(1.0) } else { 1.0 };
        // Roll: angle error to a rate demand, then the rate PID with feed-forward.
        let mut desired_dps = (bank_demand_rad - x.bank_rad).to_degrees() / g.tconst_s;
        if g.rmax_dps > 0.0 {
            // The limit is the short wing's: the longer wing rolls as much slower as it needs more aileron.
            let rmax_dps = g.rmax_dps / x.schedule.roll.max(1.0);
            desired_dps = desired_dps.clamp(-rmax_dps, rmax_dps);
        }
        let hold_i = x.eas_mps <= g.airspeed_min_mps;
        let scaling = (scaler, eas2tas, x.schedule.roll);
        let aileron = self.roll.step(&g.rate, desired_dps, x.roll_rate_radps.to_degrees(), scaling, hold_i, dt);
        let s2 = scaler * scaler;
        // Yaw: the yaw rate less the coordinated turn's, washed out, damped.
        let rudder = match rudder_override {
            Some(r) => r,
            None => {
                let speed = x.tas_mps.max(g.airspeed_min_mps.max(1.0));
                let rate_offset_dps = (G0 / speed * x.bank_rad.sin() * g.yaw_rll).to_degrees();
                let hp_in = x.yaw_rate_radps.to_degrees() - rate_offset_dps;
                let hp_out = if self.fresh {
                    0.0
                } else {
                    (1.0 - YAW_WASHOUT_RADPS * dt) * self.rate_hp_out_dps + hp_in - self.rate_hp_in_dps
                };
                (self.rate_hp_in_dps, self.rate_hp_out_dps) = (hp_in, hp_out);
                let integ_in = -g.yaw_int * (g.yaw_slip * x.lateral_accel_mps2 + hp_out);
                let imax = g.yaw_imax / 100.0;
                if g.yaw_int > 0.0 {
                    self.yaw_integrator = (self.yaw_integrator + integ_in * dt).clamp(-imax, imax);
                } else {
                    self.yaw_integrator = 0.0;
                }
                let damper = x.schedule.yaw * g.yaw_damp * (self.yaw_integrator - hp_out) * s2;
                (damper + x.schedule.mix * g.rudder_mix * aileron).clamp(-FULL_TRAVEL, FULL_TRAVEL)
            }
        };
        self.fresh = false;
        SurfaceDemand { aileron, rudder }
    }
}

/// What the roll and yaw axes are flown to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LateralDemand {
    /// A bank, with the rudder coordinating, or flown by the caller (ArduPlane units).
    Bank { bank_rad: f64, rudder: Option<f64> },
    /// Surfaces straight from the sticks (MANUAL), ArduPlane units.
    Direct { aileron: f64, rudder: f64 },
}

impl LateralDemand {
    pub fn bank(bank_rad: f64) -> Self {
        Self::Bank { bank_rad, rudder: None }
    }

    /// The bank demanded (MANUAL's: none, 0).
    pub fn bank_rad(&self) -> f64 {
        match self {
            Self::Bank { bank_rad, .. } => *bank_rad,
            Self::Direct { .. } => 0.0,
        }
    }

    /// Aileron and rudder, rad of the airframe's travel, after one step of `loops`.
    pub fn fly(&self, loops: &mut AttitudeLoops, aircraft: &sim::Aircraft, obs: &super::Observation, dt: f64) -> (f64, f64) {
        let act = &aircraft.actuators;
        let demand = match *self {
            Self::Direct { aileron, rudder } => {
                loops.reset();
                SurfaceDemand { aileron, rudder }
            }
            Self::Bank { bank_rad, rudder } => {
                let tas_mps = obs.state.airspeed;
                let input = AttitudeInput {
                    bank_rad: obs.state.bank,
                    roll_rate_radps: obs.imu.gyro_radps[0],
                    yaw_rate_radps: obs.imu.gyro_radps[2],
                    lateral_accel_mps2: obs.imu.accel_mps2[1],
                    eas_mps: eas_mps(tas_mps, obs.air_density_kgpm3),
                    tas_mps,
                    schedule: loops.schedule_at(aircraft, obs.xi, obs.state.alpha),
                };
                loops.step(bank_rad, rudder, &input, dt)
            }
        };
        demand.to_radians(act.aileron_max_deg, act.rudder_max_deg)
    }
}
