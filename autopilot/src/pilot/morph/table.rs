//! The span of least power against altitude and airspeed, from the aircraft's own
//! level trims ([`sim::trim`]) at its mass.
//!
//! At a given airspeed and altitude the thrust is linear in the throttle and the
//! electrical power grows with the thrust, so the span of least throttle is the one
//! of least power, of least energy per km over the ground whatever the wind, and of
//! most excess thrust: the best rate (and, at the climb-out's airspeed, the best
//! angle) of climb to first order in the climb angle.
//!
//! The grid is [`ALTITUDE_BAND_M`] by [`AIRSPEED_STEP_MPS`]. A node is filled the
//! first time a lookup needs it (level trims at [`XI_NODES`] shapes, the minimum
//! refined by a parabola through its neighbours), so no flight pays for nodes it
//! never flies near and no step runs more than four nodes' trims. Between nodes the
//! best xi is interpolated bilinearly (or taken from the nearest node that trims).

use sim::{trim, Aircraft};

/// Altitude spacing of the nodes, m.
pub const ALTITUDE_BAND_M: f64 = 250.0;
/// Airspeed spacing of the nodes, m/s.
pub const AIRSPEED_STEP_MPS: f64 = 2.5;
/// Lowest and highest airspeed node, m/s (the trims refuse what the aircraft cannot fly).
const AIRSPEED_LO_MPS: f64 = 15.0;
const AIRSPEED_HI_MPS: f64 = 90.0;
/// Shapes trimmed at a node, evenly over 0..1.
pub const XI_NODES: usize = 11;

/// A node not filled yet.
const UNKNOWN: f64 = f64::NAN;
/// A node where no shape trims.
const NO_TRIM: f64 = -1.0;

#[derive(Clone, Debug)]
pub struct MinPowerTable {
    floor_m: f64,
    altitudes: usize,
    airspeeds: usize,
    /// Best xi per node, altitude-major; [`UNKNOWN`] or [`NO_TRIM`].
    best_xi: Vec<f64>,
}

impl MinPowerTable {
    /// An empty table over `floor_m..ceiling_m` (allocated here, filled by lookups).
    pub fn new(floor_m: f64, ceiling_m: f64) -> Self {
        let altitudes = (((ceiling_m - floor_m) / ALTITUDE_BAND_M).ceil().max(0.0) as usize) + 1;
        let airspeeds = ((AIRSPEED_HI_MPS - AIRSPEED_LO_MPS) / AIRSPEED_STEP_MPS).round() as usize + 1;
        Self { floor_m, altitudes, airspeeds, best_xi: vec![UNKNOWN; altitudes * airspeeds] }
    }

    /// The xi of least level-flight throttle at `altitude_m` and `airspeed_mps`;
    /// None where no shape trims near there.
    pub fn best_xi(&mut self, aircraft: &Aircraft, altitude_m: f64, airspeed_mps: f64) -> Option<f64> {
        if !(altitude_m.is_finite() && airspeed_mps.is_finite()) {
            return None;
        }
        let fh = ((altitude_m - self.floor_m) / ALTITUDE_BAND_M).clamp(0.0, (self.altitudes - 1) as f64);
        let fv = ((airspeed_mps - AIRSPEED_LO_MPS) / AIRSPEED_STEP_MPS).clamp(0.0, (self.airspeeds - 1) as f64);
        let (h0, v0) = (fh.floor() as usize, fv.floor() as usize);
        let (h1, v1) = ((h0 + 1).min(self.altitudes - 1), (v0 + 1).min(self.airspeeds - 1));
        let (th, tv) = (fh - h0 as f64, fv - v0 as f64);
        let corners =
            [(h0, v0, (1.0 - th) * (1.0 - tv)), (h0, v1, (1.0 - th) * tv), (h1, v0, th * (1.0 - tv)), (h1, v1, th * tv)];
        let mut sum = 0.0;
        let mut nearest: Option<(f64, f64)> = None;
        let mut all = true;
        for (h, v, w) in corners {
            let xi = self.node(aircraft, h, v);
            if xi == NO_TRIM {
                all = false;
                continue;
            }
            sum += w * xi;
            if nearest.is_none_or(|(best_w, _)| w > best_w) {
                nearest = Some((w, xi));
            }
        }
        if all {
            Some(sum.clamp(0.0, 1.0))
        } else {
            nearest.map(|(_, xi)| xi)
        }
    }

    fn node(&mut self, aircraft: &Aircraft, h: usize, v: usize) -> f64 {
        let i = h * self.airspeeds + v;
        if self.best_xi[i].is_nan() {
            let altitude_m = self.floor_m + h as f64 * ALTITUDE_BAND_M;
            let airspeed_mps = AIRSPEED_LO_MPS + v as f64 * AIRSPEED_STEP_MPS;
            self.best_xi[i] = least_throttle_xi(aircraft, altitude_m, airspeed_mps).unwrap_or(NO_TRIM);
        }
        self.best_xi[i]
    }
}

/// Level-flight throttle at each of the [`XI_NODES`] shapes (NaN where it does not trim).
pub fn level_throttles(aircraft: &Aircraft, altitude_m: f64, airspeed_mps: f64) -> [f64; XI_NODES] {
    let mut throttle = [f64::NAN; XI_NODES];
    for (k, t) in throttle.iter_mut().enumerate() {
        if let Ok(trim) = trim(aircraft, airspeed_mps, altitude_m, xi_node(k), 0.0) {
            *t = trim.controls.throttle;
        }
    }
    throttle
}

fn xi_node(k: usize) -> f64 {
    k as f64 / (XI_NODES - 1) as f64
}

/// The xi of least level throttle: the best node, moved to the vertex of the parabola
/// through it and its neighbours when both trim.
pub fn least_throttle_xi(aircraft: &Aircraft, altitude_m: f64, airspeed_mps: f64) -> Option<f64> {
    let t = level_throttles(aircraft, altitude_m, airspeed_mps);
    let k = (0..XI_NODES).filter(|&k| t[k].is_finite()).min_by(|&a, &b| t[a].total_cmp(&t[b]))?;
    if k == 0 || k == XI_NODES - 1 || !t[k - 1].is_finite() || !t[k + 1].is_finite() {
        return Some(xi_node(k));
    }
    let curvature = t[k + 1] - 2.0 * t[k] + t[k - 1];
    if curvature <= 0.0 {
        return Some(xi_node(k));
    }
    let step = 1.0 / (XI_NODES - 1) as f64;
    let offset = (-0.5 * step * (t[k + 1] - t[k - 1]) / curvature).clamp(-step, step);
    Some((xi_node(k) + offset).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At 1000 m the long wing costs least at 40 m/s and a middle span at 60 m/s
    /// (the trims of `morphsim trim`); the table agrees with a direct scan.
    #[test]
    fn the_best_span_shortens_with_airspeed() {
        let a = Aircraft::default_aircraft();
        let mut table = MinPowerTable::new(sim::atmosphere::FLOOR_M, 8000.0);
        let slow = table.best_xi(&a, 1000.0, 40.0).unwrap();
        let fast = table.best_xi(&a, 1000.0, 60.0).unwrap();
        assert!(slow > 0.9, "{slow}");
        assert!((0.3..0.8).contains(&fast), "{fast}");
        for (v, xi) in [(40.0, slow), (60.0, fast)] {
            let lowest = level_throttles(&a, 1000.0, v).iter().copied().filter(|t| t.is_finite()).fold(f64::INFINITY, f64::min);
            let chosen = trim(&a, v, 1000.0, xi, 0.0).unwrap().controls.throttle;
            assert!(chosen <= lowest * 1.005, "{v} m/s: xi {xi:.3} needs {chosen:.4}, a node {lowest:.4}");
        }
        assert_eq!(table.best_xi(&a, 1000.0, f64::NAN), None);
    }
}
