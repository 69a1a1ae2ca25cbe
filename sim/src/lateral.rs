//! Lateral-directional model the longitudinal plant carries: bank angle with a
//! first-order response to a bank command, coordinated turns, and position on
//! a local tangent plane around home reported as WGS-84 latitude and longitude.
//!
//! ```text
//! phi'   = (sat(phi_cmd, phi_max) - phi) / tau_phi   first-order roll loop
//! psi'   = g tan(phi) / V                           coordinated turn (no sideslip)
//! north' = V cos(gamma) cos(psi),  east' = V cos(gamma) sin(psi)
//! n      = 1 / cos(phi)                             load factor of a level turn
//! ```
//!
//! The roll loop is lumped: aileron, roll damping and the inner roll
//! controller of a real autopilot become one lag, as in the kinematic models
//! guidance laws are designed on (Beard and McLain, *Small Unmanned Aircraft*,
//! 2012, ch. 9). In the longitudinal equations lift acts in the banked
//! symmetric plane, so only (L + T sin a) cos(phi) holds the flight path up
//! (see [`crate::dynamics`]): a turn at fixed controls sinks or slows, and
//! the longitudinal loop must produce the load factor n.
//!
//! Heading psi is radians clockwise from true north; bank phi is positive
//! right wing down (a right turn). No wind: the plane's velocity is the air's.

use crate::atmosphere::G0;

/// Largest bank the model accepts anywhere (tan(phi) and 1/cos(phi) stay tame), rad.
pub const BANK_ABS_MAX_RAD: f64 = 75.0 * std::f64::consts::PI / 180.0;

/// Rate of the first-order roll loop toward the (saturated) command, rad/s.
pub fn bank_rate(bank: f64, bank_command: f64, time_constant_s: f64) -> f64 {
    (bank_command - bank) / time_constant_s
}

/// Heading rate of a coordinated turn, psi' = g tan(phi) / V, rad/s.
pub fn turn_rate(airspeed: f64, bank: f64) -> f64 {
    G0 * bank.tan() / airspeed
}

/// Radius of a level coordinated turn, R = V^2 / (g tan(phi)), m (infinite wings level).
pub fn turn_radius(airspeed: f64, bank: f64) -> f64 {
    airspeed * airspeed / (G0 * bank.tan().abs())
}

/// Load factor of a level turn at bank phi, n = 1 / cos(phi).
pub fn load_factor(bank: f64) -> f64 {
    1.0 / bank.cos()
}

/// Bank that makes lateral acceleration `a` (m/s^2, positive to the right) in a level
/// coordinated turn: phi = atan(a / g).
pub fn bank_for_lateral_acceleration(lateral_acceleration: f64) -> f64 {
    (lateral_acceleration / G0).atan()
}

/// Angle wrapped into (-pi, pi], rad.
pub fn wrap_pi(angle: f64) -> f64 {
    let a = angle.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else {
        a
    }
}

/// WGS-84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// A local tangent plane (north, east) with its origin at a geodetic point.
///
/// Offsets use the WGS-84 radii of curvature at the origin (meridian M and prime
/// vertical N), the linearisation of the geodetic-to-ENU map: the error grows with
/// the square of the distance, about 1 m at 100 km, far beyond a mission's extent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalTangentPlane {
    /// Origin latitude, degrees.
    pub lat0_deg: f64,
    /// Origin longitude, degrees.
    pub lon0_deg: f64,
    /// Meridian radius of curvature at the origin, m.
    meridian_m: f64,
    /// Radius of the origin's parallel, N cos(lat), m (kept away from zero at the poles).
    parallel_m: f64,
}

impl LocalTangentPlane {
    /// The plane tangent at (`lat0_deg`, `lon0_deg`).
    pub fn new(lat0_deg: f64, lon0_deg: f64) -> Self {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let (s, c) = lat0_deg.to_radians().sin_cos();
        let w = (1.0 - e2 * s * s).sqrt();
        let prime_vertical_m = WGS84_A_M / w;
        let meridian_m = WGS84_A_M * (1.0 - e2) / (w * w * w);
        // Guard the pole: a parallel of zero radius would make east offsets infinite.
        let parallel_m = (prime_vertical_m * c).max(1.0);
        Self { lat0_deg, lon0_deg, meridian_m, parallel_m }
    }

    /// Latitude and longitude, degrees, of the point `north_m`, `east_m` from the origin.
    pub fn to_geodetic(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let lat = self.lat0_deg + (north_m / self.meridian_m).to_degrees();
        let lon = self.lon0_deg + (east_m / self.parallel_m).to_degrees();
        // Longitude wraps at the antimeridian.
        (lat, (lon + 180.0).rem_euclid(360.0) - 180.0)
    }

    /// North and east offsets, m, of (`lat_deg`, `lon_deg`) from the origin.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let dlon = (lon_deg - self.lon0_deg + 180.0).rem_euclid(360.0) - 180.0;
        ((lat_deg - self.lat0_deg).to_radians() * self.meridian_m, dlon.to_radians() * self.parallel_m)
    }
}

/// A steady wind over the local tangent plane. The plant flies in the air mass, so
/// its north/east are air-relative; the ground position is that plus the drift the
/// wind has carried the air mass since the start, and the ground velocity is the air
/// velocity plus the wind's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindDrift {
    /// Velocity of the air mass over the ground, north and east, m/s.
    pub velocity_ne_mps: (f64, f64),
    /// How far the air mass has moved since the start, north and east, m.
    pub drift_ne_m: (f64, f64),
}

impl WindDrift {
    /// Wind of `speed_mps` blowing from the direction `from_rad` (clockwise from north,
    /// as weather reports give it), drift kept.
    pub fn set_from(&mut self, speed_mps: f64, from_rad: f64) {
        self.velocity_ne_mps = (-speed_mps * from_rad.cos(), -speed_mps * from_rad.sin());
    }

    /// Carries the air mass on by `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        self.drift_ne_m.0 += self.velocity_ne_mps.0 * dt;
        self.drift_ne_m.1 += self.velocity_ne_mps.1 * dt;
    }

    /// Ground position of an air-relative one, m.
    pub fn ground_position(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        (north_m + self.drift_ne_m.0, east_m + self.drift_ne_m.1)
    }

    /// Ground velocity of an air-relative one, m/s.
    pub fn ground_velocity(&self, air_ne_mps: (f64, f64)) -> (f64, f64) {
        (air_ne_mps.0 + self.velocity_ne_mps.0, air_ne_mps.1 + self.velocity_ne_mps.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_formulas() {
        let phi = 30f64.to_radians();
        // 40 m/s at 30 deg: R = 1600 / (9.80665 * 0.57735) = 282.6 m, n = 1.1547.
        assert!((turn_radius(40.0, phi) - 282.59).abs() < 0.01);
        assert!((load_factor(phi) - 1.154_700_5).abs() < 1e-6);
        assert!((turn_rate(40.0, phi) * turn_radius(40.0, phi) - 40.0).abs() < 1e-9, "V = omega R");
        assert!((bank_for_lateral_acceleration(G0 * phi.tan()) - phi).abs() < 1e-12);
        assert!(turn_radius(40.0, 0.0).is_infinite());
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-0.5) + 0.5).abs() < 1e-12);
    }

    #[test]
    fn tangent_plane_round_trip_and_radii() {
        let ltp = LocalTangentPlane::new(47.397742, 8.545594);
        // 1 km north at 47.4 deg: the WGS-84 meridian radius there is 6 370 064 m, so
        // one degree of latitude is 111.18 km (110.57 km at the equator).
        let (lat, lon) = ltp.to_geodetic(1000.0, 0.0);
        assert!(((lat - 47.397742) * 111_178.6 - 1000.0).abs() < 0.01, "{lat}");
        assert!((lon - 8.545594).abs() < 1e-12);
        // One degree of longitude there is N cos(lat) pi / 180 = 75.49 km.
        let (_, lon) = ltp.to_geodetic(0.0, 1000.0);
        assert!(((lon - 8.545594) * 75_489.74 - 1000.0).abs() < 0.01, "{lon}");
        let (n, e) = ltp.to_local(47.41, 8.53);
        let (lat, lon) = ltp.to_geodetic(n, e);
        assert!((lat - 47.41).abs() < 1e-12 && (lon - 8.53).abs() < 1e-12);
        // Across the antimeridian the offset is short, not 360 degrees long.
        let date_line = LocalTangentPlane::new(0.0, 179.99);
        let (_, e) = date_line.to_local(0.0, -179.99);
        assert!((e - 2226.4).abs() < 1.0, "{e}");
    }

    #[test]
    fn wind_from_the_north_drifts_south() {
        let mut w = WindDrift::default();
        w.set_from(10.0, 0.0);
        for _ in 0..100 {
            w.step(0.1);
        }
        let (n, e) = w.ground_position(0.0, 0.0);
        assert!((n + 100.0).abs() < 1e-9 && e.abs() < 1e-9, "{n} {e}");
        let (vn, ve) = w.ground_velocity((40.0, 0.0));
        assert!((vn - 30.0).abs() < 1e-12 && ve.abs() < 1e-12, "a head wind from the north slows a northbound aircraft");
    }
}
