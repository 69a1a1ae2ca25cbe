//! Turn geometry and the flight's plane: the formulas of a coordinated turn the
//! guidance and the trims use, and position on the plane around home reported as
//! WGS-84 latitude and longitude.
//!
//! ```text
//! psi'   = g tan(phi) / V                           coordinated turn (no sideslip)
//! R      = V^2 / (g tan(phi)),  n = 1 / cos(phi)    level turn
//! ```
//!
//! The aircraft itself turns as the rigid body does ([`crate::rigid_body`]):
//! these are what a coordinated turn at bank phi comes to, not a model of it.
//! Heading psi is radians clockwise from true north; bank phi is positive
//! right wing down (a right turn).

use crate::atmosphere::G0;

/// Largest bank the model accepts anywhere (tan(phi) and 1/cos(phi) stay tame), rad.
pub const BANK_ABS_MAX_RAD: f64 = 75.0 * std::f64::consts::PI / 180.0;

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

/// The flight's plane (north, east from home) and WGS-84 latitude and longitude.
///
/// The plane is mapped by the azimuthal equidistant projection about home: a point
/// `d` m from home at bearing `a` in the plane is the point at that distance and
/// initial bearing along the great circle from home. Distances are measured with
/// the WGS-84 radii of curvature at home (meridian M north, prime vertical N east),
/// so that near home this is the tangent plane's linearisation of the
/// geodetic-to-ENU map (the two agree to centimetres over a mission's few km);
/// unlike it, the map stays valid everywhere: across the antimeridian (longitude
/// wraps), over a pole (latitude never passes 90 deg and the track is continuous
/// through it) and from a home at a pole. Far from home the sphere the great
/// circles run on differs from the ellipsoid by up to N / M - 1, 0.7 % of the
/// distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalTangentPlane {
    /// Origin latitude, degrees.
    pub lat0_deg: f64,
    /// Origin longitude, degrees.
    pub lon0_deg: f64,
    /// Meridian radius of curvature at the origin, m.
    meridian_m: f64,
    /// Prime-vertical radius of curvature at the origin, m.
    prime_vertical_m: f64,
    /// At the origin, on the unit sphere: the point itself and its north and east
    /// directions (at a pole, north points along the meridian 180 deg from `lon0_deg`).
    up: [f64; 3],
    north: [f64; 3],
    east: [f64; 3],
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Longitude wrapped into [-180, 180), degrees.
fn wrap_lon_deg(lon: f64) -> f64 {
    (lon + 180.0).rem_euclid(360.0) - 180.0
}

impl LocalTangentPlane {
    /// The plane tangent at (`lat0_deg`, `lon0_deg`).
    pub fn new(lat0_deg: f64, lon0_deg: f64) -> Self {
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let (sp, cp) = lat0_deg.to_radians().sin_cos();
        let (sl, cl) = lon0_deg.to_radians().sin_cos();
        let w = (1.0 - e2 * sp * sp).sqrt();
        let prime_vertical_m = WGS84_A_M / w;
        let meridian_m = WGS84_A_M * (1.0 - e2) / (w * w * w);
        Self {
            lat0_deg,
            lon0_deg,
            meridian_m,
            prime_vertical_m,
            up: [cp * cl, cp * sl, sp],
            north: [-sp * cl, -sp * sl, cp],
            east: [-sl, cl, 0.0],
        }
    }

    /// Latitude and longitude, degrees, of the point `north_m`, `east_m` from the origin.
    pub fn to_geodetic(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        // Great-circle arc, rad, split along the origin's north and east.
        let (x, y) = (north_m / self.meridian_m, east_m / self.prime_vertical_m);
        let arc = x.hypot(y);
        if arc == 0.0 {
            return (self.lat0_deg, wrap_lon_deg(self.lon0_deg));
        }
        let (sa, ca) = arc.sin_cos();
        let (cn, ce) = (x / arc * sa, y / arc * sa);
        let p: [f64; 3] = std::array::from_fn(|i| self.up[i] * ca + self.north[i] * cn + self.east[i] * ce);
        let lat = p[2].atan2(p[0].hypot(p[1])).to_degrees();
        (lat, wrap_lon_deg(p[1].atan2(p[0]).to_degrees()))
    }

    /// North and east offsets, m, of (`lat_deg`, `lon_deg`) from the origin (the
    /// inverse of [`Self::to_geodetic`]; the origin's antipode is put due north).
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let (sp, cp) = lat_deg.to_radians().sin_cos();
        let (sl, cl) = lon_deg.to_radians().sin_cos();
        let p = [cp * cl, cp * sl, sp];
        let (c, n, e) = (dot(&self.up, &p), dot(&self.north, &p), dot(&self.east, &p));
        let s = n.hypot(e);
        let arc = s.atan2(c);
        let (x, y) = if s > 0.0 { (arc * n / s, arc * e / s) } else { (arc, 0.0) };
        (x * self.meridian_m, y * self.prime_vertical_m)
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
        let (_, lon) = date_line.to_geodetic(0.0, 2226.4);
        assert!((lon + 179.99).abs() < 1e-4, "east across the antimeridian: {lon}");
    }

    /// Great-circle angle between two points, rad.
    fn angle(a: (f64, f64), b: (f64, f64)) -> f64 {
        let v = |(lat, lon): (f64, f64)| {
            let (sp, cp) = f64::to_radians(lat).sin_cos();
            let (sl, cl) = f64::to_radians(lon).sin_cos();
            [cp * cl, cp * sl, sp]
        };
        let (p, q) = (v(a), v(b));
        let cross = [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
        (cross[0].hypot(cross[1]).hypot(cross[2])).atan2(dot(&p, &q))
    }

    /// A straight line over the pole from 89.99 deg: latitude never passes 90, the
    /// track has no jump (each 10 m step is 10 m on the globe) and comes down the
    /// far side's meridian; the map inverts along it; a home at a pole works too.
    #[test]
    fn over_the_pole_the_track_stays_on_the_globe_and_continuous() {
        for (lat0, heading_deg) in [(89.99, 0.0), (89.99, 30.0), (-89.99, 180.0), (90.0, 45.0), (-90.0, 0.0)] {
            let ltp = LocalTangentPlane::new(lat0, 20.0);
            let (sh, ch) = f64::to_radians(heading_deg).sin_cos();
            let mut last = ltp.to_geodetic(0.0, 0.0);
            for k in 1..=500 {
                let d = 10.0 * f64::from(k);
                let (n, e) = (d * ch, d * sh);
                let p = ltp.to_geodetic(n, e);
                assert!(p.0.abs() <= 90.0 && (-180.0..180.0).contains(&p.1), "{lat0} {heading_deg}: {p:?}");
                let step_m = angle(last, p) * ltp.meridian_m;
                assert!((step_m - 10.0).abs() < 0.1, "{lat0} {heading_deg}: a {step_m} m step at {d} m, {p:?}");
                let (n2, e2) = ltp.to_local(p.0, p.1);
                assert!((n2 - n).hypot(e2 - e) < 1e-3, "{lat0} {heading_deg}: {n2} {e2} for {n} {e}");
                last = p;
            }
        }
        // Due north from 89.99 deg for 5 km: over the pole (1.1 km on) and down
        // the meridian on the far side.
        let (lat, lon) = LocalTangentPlane::new(89.99, 20.0).to_geodetic(5000.0, 0.0);
        assert!((lat - 89.9652).abs() < 1e-3 && (lon + 160.0).abs() < 1e-6, "{lat} {lon}");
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
