//! ArduPlane's pitch attitude controller (AP_PitchController), flying FBWA's and
//! STABILIZE's pitch target:
//!
//! ```text
//! q_dem = sat((theta_dem - theta) / PTCH2SRV_TCONST, -PTCH2SRV_RMAX_DN, PTCH2SRV_RMAX_UP)
//!         + (g / V) tan(phi) sin(phi) PTCH2SRV_RLL      (the level turn's own pitch rate)
//! out   = the rate loop on q_dem - q ([`super::rate_pid`], PTCH_RATE_*)
//! de    = de_trim(alpha) - out / 45 x the elevator's nose-up travel
//! ```
//! `de_trim(alpha)` is the elevator that balances the pitching moment at the
//! measured alpha ([`sim::stall::moment_trim_elevator`]): what a
//! rigger's `SERVO2_TRIM` and the rate loop's integrator find on an ArduPlane, here
//! from the aircraft model, so the integrator only takes up what the model misses.
//! ArduPlane's positive output pitches the nose up; this airframe's negative elevator does.

use interface::names;
use interface::params::ParamTable;
use sim::atmosphere::G0;
use sim::{Aircraft, State};

use super::rate_pid::{RateGains, RatePid, FULL_TRAVEL};

/// The bank the turn compensation is taken to at most, rad (ArduPlane's 60 deg).
const TURN_BANK_MAX_RAD: f64 = 60.0 * std::f64::consts::PI / 180.0;

#[derive(Clone, Copy, Debug, PartialEq)]
struct PitchGains {
    tconst_s: f64,
    rmax_up_dps: f64,
    rmax_dn_dps: f64,
    roll_ff: f64,
    rate: RateGains,
    scaling_speed_mps: f64,
    airspeed_min_mps: f64,
    airspeed_max_mps: f64,
}

impl PitchGains {
    fn read(params: &ParamTable) -> Self {
        let r = |n: &str| params.get(n).unwrap_or_else(|| ParamTable::default_of(n));
        Self {
            tconst_s: r(names::PTCH2SRV_TCONST).max(0.05),
            rmax_up_dps: r(names::PTCH2SRV_RMAX_UP),
            rmax_dn_dps: r(names::PTCH2SRV_RMAX_DN),
            roll_ff: r(names::PTCH2SRV_RLL),
            rate: RateGains::read(
                params,
                [
                    names::PTCH_RATE_P,
                    names::PTCH_RATE_I,
                    names::PTCH_RATE_D,
                    names::PTCH_RATE_FF,
                    names::PTCH_RATE_IMAX,
                    names::PTCH_RATE_FLTT,
                    names::PTCH_RATE_FLTD,
                ],
            ),
            scaling_speed_mps: r(names::SCALING_SPEED),
            airspeed_min_mps: r(names::AIRSPEED_MIN),
            airspeed_max_mps: r(names::AIRSPEED_MAX),
        }
    }
}

/// The pitch loop and its gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PitchController {
    gains: PitchGains,
    rate: RatePid,
}

impl PitchController {
    pub fn new(params: &ParamTable) -> Self {
        Self { gains: PitchGains::read(params), rate: RatePid::default() }
    }

    /// Takes the gains from `params` (a PARAM_SET); the loop's memory stays.
    pub fn read_params(&mut self, params: &ParamTable) {
        self.gains = PitchGains::read(params);
    }

    /// Forgets the integrator and filters.
    pub fn reset(&mut self) {
        self.rate = RatePid::default();
    }

    /// The elevator, rad, that flies `state` (measured; q the body pitch rate) at
    /// shape `xi` in air of `density_kgpm3` toward the pitch `pitch_demand_rad`.
    pub fn step(
        &mut self,
        aircraft: &Aircraft,
        xi: f64,
        state: &State,
        density_kgpm3: f64,
        pitch_demand_rad: f64,
        dt: f64,
    ) -> f64 {
        let g = self.gains;
        let tas = state.airspeed.max(1.0);
        let eas = super::eas_mps(tas, density_kgpm3);
        let scaler = super::speed_scaler(g.scaling_speed_mps, g.airspeed_min_mps, g.airspeed_max_mps, eas);
        let eas2tas = if eas > 0.0 { (tas / eas).max(1.0) } else { 1.0 };
        let mut desired_dps = (pitch_demand_rad - state.theta).to_degrees() / g.tconst_s;
        if g.rmax_up_dps > 0.0 {
            desired_dps = desired_dps.min(g.rmax_up_dps);
        }
        if g.rmax_dn_dps > 0.0 {
            desired_dps = desired_dps.max(-g.rmax_dn_dps);
        }
        let bank = state.bank.clamp(-TURN_BANK_MAX_RAD, TURN_BANK_MAX_RAD);
        desired_dps += (G0 / tas * bank.tan() * bank.sin() * g.roll_ff).to_degrees();
        let hold_i = eas <= g.airspeed_min_mps;
        let out = self.rate.step(&g.rate, desired_dps, state.pitch_rate.to_degrees(), (scaler, eas2tas, 1.0), hold_i, dt);
        let trim = sim::stall::moment_trim_elevator(aircraft, xi, state.alpha);
        (trim + out / FULL_TRAVEL * aircraft.elevator_min()).clamp(aircraft.elevator_min(), aircraft.elevator_max())
    }
}
