//! Moving air at the aircraft: the local air's velocity relative to the steady
//! wind's air mass (in which the plant's airspeed and alpha are defined), and
//! the aerodynamic velocity it makes.
//!
//! - Shear: the mean wind falls off toward the ground with the logarithmic
//!   profile of MIL-F-8785C 3.7.3.2, `W(h) = W20 ln(h / z0) / ln(20 ft / z0)`,
//!   z0 = 0.15 ft (the landing phase, category C). The steady wind a scenario
//!   or `SIM_WIND_SPD` sets is W20, the wind 20 ft (6.1 m) above the runway
//!   (the wind a tower reports); above 20 ft it is held at W20, so wind aloft is
//!   the wind stated. [`shear_factor`] is W(h) / W20.
//! - Turbulence: Dryden spectra with the scales and intensities of
//!   MIL-F-8785C 3.7.2 (MIL-HDBK-1797 appendix A, 4.9.1): below 1000 ft AGL
//!   `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`, `sigma_w = 0.1 W20`,
//!   `sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4` (h in ft,
//!   W20 = 15, 30, 45 kt for light, moderate, severe); above 2000 ft
//!   `L = 1750 ft` and sigma from the probability-of-exceedance curves of
//!   figure 7 (light 10^-2, moderate 10^-3, severe 10^-5; the table as
//!   JSBSim's FGWinds.cpp carries it); between, linear in h. The filters are
//!   `H_u = sigma_u sqrt(2 L_u / (pi V)) / (1 + T_u s)` and
//!   `H_v,w = sigma sqrt(L / (pi V)) (1 + sqrt(3) T s) / (1 + T s)^2`,
//!   `T = L / V`, driven by seeded white noise of unit one-sided spectrum.
//!
//! The aerodynamic velocity is the air-mass velocity less the local air's:
//! along the path `V - u_g`, normal to it (up) `-w_g`, sideways `-v_g`, so an
//! updraft raises the wing's angle by `atan(w_g / (V - u_g))` and the forces
//! follow at that angle and that airspeed ([`crate::dynamics::forces`]).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::disturbance::standard_normal;

const FT_M: f64 = 0.3048;
const KT_MPS: f64 = 1852.0 / 3600.0;
/// Height of the reference wind W20, m (20 ft).
pub const WIND_REFERENCE_HEIGHT_M: f64 = 20.0 * FT_M;
/// Surface roughness length of the shear profile, m (0.15 ft, MIL-F-8785C category C).
pub const SHEAR_ROUGHNESS_M: f64 = 0.15 * FT_M;
/// Lowest height the turbulence scales are evaluated at, m (MIL-F-8785C's 10 ft).
const TURBULENCE_FLOOR_M: f64 = 10.0 * FT_M;
const LOW_TOP_M: f64 = 1000.0 * FT_M;
const HIGH_BOTTOM_M: f64 = 2000.0 * FT_M;
/// Length scale above 2000 ft, m (1750 ft).
const HIGH_LENGTH_M: f64 = 1750.0 * FT_M;
/// Altitudes of the probability-of-exceedance curves, ft.
const POE_ALTITUDES_FT: [f64; 12] =
    [500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0, 75000.0, 80000.0];
const POE_LIGHT_FTPS: [f64; 12] = [6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0];
const POE_MODERATE_FTPS: [f64; 12] = [8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0];
const POE_SEVERE_FTPS: [f64; 12] = [15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1];

/// The local air's velocity relative to the steady wind's air mass, in the
/// flight path's frame, m/s.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AirMotion {
    /// Along the air-mass velocity (a tail gust, positive forward).
    pub along_mps: f64,
    /// Horizontal, to the right of the path.
    pub side_mps: f64,
    /// Normal to the path in the vertical plane, positive up (an updraft).
    pub up_mps: f64,
}

impl AirMotion {
    pub fn is_still(&self) -> bool {
        self.along_mps == 0.0 && self.side_mps == 0.0 && self.up_mps == 0.0
    }
}

/// The velocity the wing meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AeroVelocity {
    /// Airspeed relative to the local air, m/s.
    pub airspeed_mps: f64,
    /// The flow's tilt from the air-mass path, rad: the wing's angle of attack is
    /// alpha plus this.
    pub flow_angle_rad: f64,
}

/// The aerodynamic velocity at airspeed `v` (relative to the air mass) in `air`.
pub fn aero_velocity(airspeed_mps: f64, air: &AirMotion) -> AeroVelocity {
    let along = airspeed_mps - air.along_mps;
    let airspeed = (along * along + air.up_mps * air.up_mps + air.side_mps * air.side_mps).sqrt();
    AeroVelocity { airspeed_mps: airspeed, flow_angle_rad: air.up_mps.atan2(along) }
}

/// W(h) / W20 of the logarithmic shear profile, 0 at and below the roughness
/// height, 1 from 20 ft up.
pub fn shear_factor(height_agl_m: f64) -> f64 {
    if height_agl_m <= SHEAR_ROUGHNESS_M {
        return 0.0;
    }
    ((height_agl_m / SHEAR_ROUGHNESS_M).ln() / (WIND_REFERENCE_HEIGHT_M / SHEAR_ROUGHNESS_M).ln()).min(1.0)
}

/// Turbulence severity, MIL-F-8785C 3.7.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    Light,
    #[default]
    Moderate,
    Severe,
}

impl Severity {
    /// Wind at 20 ft that sets the low-altitude intensity, m/s.
    fn w20_mps(self) -> f64 {
        KT_MPS
            * match self {
                Severity::Light => 15.0,
                Severity::Moderate => 30.0,
                Severity::Severe => 45.0,
            }
    }

    fn exceedance_curve(self) -> &'static [f64; 12] {
        match self {
            Severity::Light => &POE_LIGHT_FTPS,
            Severity::Moderate => &POE_MODERATE_FTPS,
            Severity::Severe => &POE_SEVERE_FTPS,
        }
    }

    /// sigma above 2000 ft at `height_m`, m/s (the curve, linear between its points).
    fn high_altitude_sigma_mps(self, height_m: f64) -> f64 {
        let h_ft = height_m / FT_M;
        let curve = self.exceedance_curve();
        let i = POE_ALTITUDES_FT.iter().rposition(|&a| a <= h_ft).unwrap_or(0).min(POE_ALTITUDES_FT.len() - 2);
        let (a0, a1) = (POE_ALTITUDES_FT[i], POE_ALTITUDES_FT[i + 1]);
        let s = ((h_ft - a0) / (a1 - a0)).clamp(0.0, 1.0);
        FT_M * (curve[i] + s * (curve[i + 1] - curve[i]))
    }
}

/// Dryden intensities (m/s) and length scales (m) at one height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenScales {
    pub sigma_u_mps: f64,
    pub sigma_v_mps: f64,
    pub sigma_w_mps: f64,
    pub length_u_m: f64,
    pub length_v_m: f64,
    pub length_w_m: f64,
}

impl DrydenScales {
    fn low(height_m: f64, severity: Severity) -> Self {
        let h_ft = height_m.max(TURBULENCE_FLOOR_M) / FT_M;
        let k = 0.177 + 0.000823 * h_ft;
        let sigma_w = 0.1 * severity.w20_mps();
        let length_uv = FT_M * h_ft / k.powf(1.2);
        let sigma_uv = sigma_w / k.powf(0.4);
        Self {
            sigma_u_mps: sigma_uv,
            sigma_v_mps: sigma_uv,
            sigma_w_mps: sigma_w,
            length_u_m: length_uv,
            length_v_m: length_uv,
            length_w_m: FT_M * h_ft,
        }
    }

    fn high(height_m: f64, severity: Severity) -> Self {
        let sigma = severity.high_altitude_sigma_mps(height_m);
        Self {
            sigma_u_mps: sigma,
            sigma_v_mps: sigma,
            sigma_w_mps: sigma,
            length_u_m: HIGH_LENGTH_M,
            length_v_m: HIGH_LENGTH_M,
            length_w_m: HIGH_LENGTH_M,
        }
    }

    /// The scales at `height_agl_m` for `severity`; see the module docs.
    pub fn at(height_agl_m: f64, severity: Severity) -> Self {
        if height_agl_m <= LOW_TOP_M {
            return Self::low(height_agl_m, severity);
        }
        if height_agl_m >= HIGH_BOTTOM_M {
            return Self::high(height_agl_m, severity);
        }
        let (lo, hi) = (Self::low(LOW_TOP_M, severity), Self::high(HIGH_BOTTOM_M, severity));
        let s = (height_agl_m - LOW_TOP_M) / (HIGH_BOTTOM_M - LOW_TOP_M);
        let mix = |a: f64, b: f64| a + s * (b - a);
        Self {
            sigma_u_mps: mix(lo.sigma_u_mps, hi.sigma_u_mps),
            sigma_v_mps: mix(lo.sigma_v_mps, hi.sigma_v_mps),
            sigma_w_mps: mix(lo.sigma_w_mps, hi.sigma_w_mps),
            length_u_m: mix(lo.length_u_m, hi.length_u_m),
            length_v_m: mix(lo.length_v_m, hi.length_v_m),
            length_w_m: mix(lo.length_w_m, hi.length_w_m),
        }
    }

    /// These scales with the intensities times `factor`.
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            sigma_u_mps: factor * self.sigma_u_mps,
            sigma_v_mps: factor * self.sigma_v_mps,
            sigma_w_mps: factor * self.sigma_w_mps,
            ..self
        }
    }
}

/// The Dryden filters' state and their seeded noise.
#[derive(Clone, Debug)]
pub struct Dryden {
    rng: ChaCha8Rng,
    /// First-order stage of u; the two stages of v and of w.
    u: f64,
    v: [f64; 2],
    w: [f64; 2],
}

/// One step of a first-order lag `T z' = input - z` with the input held, exact.
fn lag(z: &mut f64, input: f64, dt: f64, time_constant_s: f64) {
    let phi = (-dt / time_constant_s).exp();
    *z = phi * *z + (1.0 - phi) * input;
}

impl Dryden {
    /// Filters at rest drawing from the stream `(seed, stream)`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Self { rng, u: 0.0, v: [0.0; 2], w: [0.0; 2] }
    }

    /// Advances the filters by `dt` at airspeed `airspeed_mps` and returns the
    /// turbulence velocity (u along, v right, w up), m/s.
    pub fn step(&mut self, scales: &DrydenScales, airspeed_mps: f64, dt: f64) -> AirMotion {
        let v = airspeed_mps.max(1.0);
        // White noise of unit one-sided spectrum, held over the step: variance pi / dt.
        let gain = (std::f64::consts::PI / dt).sqrt();
        let mut noise = || gain * standard_normal(&mut self.rng);
        let (nu, nv, nw) = (noise(), noise(), noise());
        let sqrt3 = 3f64.sqrt();
        let second_order = |z: &mut [f64; 2], n: f64, length_m: f64, sigma: f64| {
            let t = length_m / v;
            lag(&mut z[0], n, dt, t);
            let first = z[0];
            lag(&mut z[1], first, dt, t);
            sigma * (length_m / (std::f64::consts::PI * v)).sqrt() * (sqrt3 * z[0] + (1.0 - sqrt3) * z[1])
        };
        lag(&mut self.u, nu, dt, scales.length_u_m / v);
        let along = scales.sigma_u_mps * (2.0 * scales.length_u_m / (std::f64::consts::PI * v)).sqrt() * self.u;
        let side = second_order(&mut self.v, nv, scales.length_v_m, scales.sigma_v_mps);
        let up = second_order(&mut self.w, nw, scales.length_w_m, scales.sigma_w_mps);
        AirMotion { along_mps: along, side_mps: side, up_mps: up }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MIL-HDBK-1797's moderate and light sigma_w at 5000 m (16 404 ft): 7.8 and
    /// 4.33 ft/s from figure 7; at 100 ft moderate: sigma_w 3 kt, L_w 100 ft.
    #[test]
    fn scales_follow_the_handbook() {
        let m = DrydenScales::at(5000.0, Severity::Moderate);
        assert!((m.sigma_w_mps - 2.38).abs() < 0.01 && m.length_w_m == HIGH_LENGTH_M, "{m:?}");
        assert!((DrydenScales::at(5000.0, Severity::Light).sigma_w_mps - 1.32).abs() < 0.01);
        let low = DrydenScales::at(100.0 * FT_M, Severity::Moderate);
        assert!((low.sigma_w_mps - 3.0 * KT_MPS).abs() < 1e-9 && (low.length_w_m - 100.0 * FT_M).abs() < 1e-9);
        assert!(low.sigma_u_mps > low.sigma_w_mps && low.length_u_m > low.length_w_m, "{low:?}");
        let mid = DrydenScales::at(1500.0 * FT_M, Severity::Moderate);
        let (a, b) = (DrydenScales::at(LOW_TOP_M, Severity::Moderate), DrydenScales::at(HIGH_BOTTOM_M, Severity::Moderate));
        assert!((mid.sigma_w_mps - 0.5 * (a.sigma_w_mps + b.sigma_w_mps)).abs() < 1e-9);
    }

    /// The filters' stationary standard deviations are the sigmas, and a run
    /// replays bit for bit from its seed.
    #[test]
    fn filters_have_the_stated_intensity() {
        let scales = DrydenScales::at(300.0, Severity::Moderate);
        let run = |seed| {
            let mut d = Dryden::new(seed, 0);
            (0..400_000).map(|_| d.step(&scales, 30.0, 0.01)).collect::<Vec<_>>()
        };
        let (a, b) = (run(3), run(3));
        assert!(a.iter().zip(&b).all(|(x, y)| x.up_mps.to_bits() == y.up_mps.to_bits()));
        let rms = |f: fn(&AirMotion) -> f64| (a.iter().map(|m| f(m).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        for (got, want) in [
            (rms(|m| m.along_mps), scales.sigma_u_mps),
            (rms(|m| m.side_mps), scales.sigma_v_mps),
            (rms(|m| m.up_mps), scales.sigma_w_mps),
        ] {
            assert!((got / want - 1.0).abs() < 0.1, "rms {got} against sigma {want}");
        }
    }

    #[test]
    fn shear_is_logarithmic_below_twenty_feet() {
        assert_eq!(shear_factor(0.0), 0.0);
        assert_eq!(shear_factor(WIND_REFERENCE_HEIGHT_M), 1.0);
        assert_eq!(shear_factor(500.0), 1.0);
        let half = (SHEAR_ROUGHNESS_M * WIND_REFERENCE_HEIGHT_M).sqrt();
        assert!((shear_factor(half) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn an_updraft_raises_the_wing_angle_and_a_head_gust_the_airspeed() {
        let up = aero_velocity(40.0, &AirMotion { up_mps: 4.0, ..AirMotion::default() });
        assert!((up.flow_angle_rad - 0.1f64.atan()).abs() < 1e-12 && up.airspeed_mps > 40.0);
        let head = aero_velocity(40.0, &AirMotion { along_mps: -3.0, ..AirMotion::default() });
        assert!((head.airspeed_mps - 43.0).abs() < 1e-12 && head.flow_angle_rad == 0.0);
    }
}
