//! The geofence, as ArduPilot's `AC_Fence` checks it: which fences are breached at a
//! position and height, and when a breach is new. Pure and allocation-free per check;
//! the zones are turned into north-east metres around home once, when loaded.
//!
//! Fence types are ArduPilot's `FENCE_TYPE` bits: 1 maximum altitude (`FENCE_ALT_MAX`
//! above home), 2 the circle of `FENCE_RADIUS` around home, 4 the uploaded zones
//! (inclusion and exclusion polygons and circles), 8 minimum altitude (`FENCE_ALT_MIN`).
//! The uploaded zones are breached outside any inclusion zone or inside any exclusion
//! zone (the intersection of the inclusion zones is the allowed area). Enabling the
//! fence enables every configured type but the floor, which arms itself once the
//! aircraft is `FENCE_MARGIN` above it ("Min Alt fence enabled (auto enable)").
//! A breach is new when its type was not breached at the last check; it clears when
//! the aircraft is back inside.

use missions::{Fence, FenceZone};
use sim::lateral::LocalTangentPlane;

use crate::pilot::navigation::l1::Ne;

pub use interface::fence::{fence_action, fence_type, FenceNames};

/// The fences named as ArduPilot's `get_fence_names` words them ([`FenceNames`]).
pub fn fence_names(fences: u8) -> String {
    FenceNames(fences).to_string()
}

/// Whether `p` is inside the polygon `vertices` (crossing number; a point on an edge
/// counts as whichever side the arithmetic puts it).
pub fn inside_polygon(p: Ne, vertices: &[Ne]) -> bool {
    let mut inside = false;
    let mut j = vertices.len().wrapping_sub(1);
    for (i, a) in vertices.iter().enumerate() {
        let b = vertices[j];
        if (a.north > p.north) != (b.north > p.north) {
            let east_at = a.east + (p.north - a.north) / (b.north - a.north) * (b.east - a.east);
            if p.east < east_at {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Whether `p` is inside (or on) the circle.
pub fn inside_circle(p: Ne, center: Ne, radius_m: f64) -> bool {
    (p.north - center.north).hypot(p.east - center.east) <= radius_m
}

/// One zone in north-east metres around home.
#[derive(Clone, Debug, PartialEq)]
enum LocalZone {
    Polygon { inclusion: bool, vertices: Vec<Ne> },
    Circle { inclusion: bool, center: Ne, radius_m: f64 },
}

/// The uploaded zones in north-east metres around home.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LocalFence {
    zones: Vec<LocalZone>,
    return_point: Option<Ne>,
}

impl LocalFence {
    pub fn new(fence: &Fence, plane: &LocalTangentPlane) -> Self {
        let local = |p: &missions::GeoPoint| {
            let (n, e) = plane.to_local(p.lat_deg, p.lon_deg);
            Ne::new(n, e)
        };
        let zones = fence
            .zones
            .iter()
            .map(|z| match z {
                FenceZone::Polygon { inclusion, vertices } => {
                    LocalZone::Polygon { inclusion: *inclusion, vertices: vertices.iter().map(local).collect() }
                }
                FenceZone::Circle { inclusion, center, radius_m } => {
                    LocalZone::Circle { inclusion: *inclusion, center: local(center), radius_m: *radius_m }
                }
            })
            .collect();
        Self { zones, return_point: fence.return_point.as_ref().map(local) }
    }

    /// Whether any zone is loaded (the polygon fence is then present).
    pub fn has_zones(&self) -> bool {
        !self.zones.is_empty()
    }

    /// Outside an inclusion zone or inside an exclusion zone.
    pub fn breached(&self, p: Ne) -> bool {
        self.zones.iter().any(|z| match z {
            LocalZone::Polygon { inclusion, vertices } => inside_polygon(p, vertices) != *inclusion,
            LocalZone::Circle { inclusion, center, radius_m } => inside_circle(p, *center, *radius_m) != *inclusion,
        })
    }

    /// Where the fence's GUIDED action flies, as ArduPilot picks it: the return point,
    /// else the middle of the first inclusion polygon's bounding box (None: home).
    pub fn return_point(&self) -> Option<Ne> {
        self.return_point.or_else(|| {
            self.zones.iter().find_map(|z| match z {
                LocalZone::Polygon { inclusion: true, vertices } => {
                    let (mut lo, mut hi) = (vertices[0], vertices[0]);
                    for v in vertices {
                        lo = Ne::new(lo.north.min(v.north), lo.east.min(v.east));
                        hi = Ne::new(hi.north.max(v.north), hi.east.max(v.east));
                    }
                    Some(Ne::new((lo.north + hi.north) / 2.0, (lo.east + hi.east) / 2.0))
                }
                _ => None,
            })
        })
    }
}

/// The fence parameters, read once per check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FenceSettings {
    /// `FENCE_TYPE` bits.
    pub types: u8,
    /// Highest altitude above home, m.
    pub alt_max_m: f64,
    /// Lowest altitude above home, m.
    pub alt_min_m: f64,
    /// Radius of the circle around home, m.
    pub radius_m: f64,
    /// Height above the floor at which the floor arms itself, m.
    pub margin_m: f64,
}

/// What one check found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FenceCheck {
    /// Types breached now that were not at the last check.
    pub new_breaches: u8,
    /// The floor armed itself at this check.
    pub floor_enabled: bool,
}

/// Which fences are on and breached, with ArduPilot's breach count and time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FenceMonitor {
    /// Enabled types (before masking with what is present).
    enabled: u8,
    breaches: u8,
    breach_count: u16,
    breach_time_s: f64,
    /// The floor was switched off by DO_FENCE_ENABLE 2: it does not arm itself again.
    floor_disabled: bool,
}

impl FenceMonitor {
    /// Types that can be checked: the configured ones, the zones only when loaded.
    pub fn present(settings: &FenceSettings, zones_loaded: bool) -> u8 {
        let mask = fence_type::ALT_MAX | fence_type::CIRCLE | fence_type::ALT_MIN;
        settings.types & if zones_loaded { mask | fence_type::POLYGON } else { mask }
    }

    /// Enables (every configured type but the floor) or disables the fence.
    pub fn enable(&mut self, on: bool, settings: &FenceSettings) {
        self.floor_disabled = false;
        if on {
            self.enabled = settings.types & !fence_type::ALT_MIN;
        } else {
            self.enabled = 0;
            self.breaches = 0;
        }
    }

    /// Switches the floor off (DO_FENCE_ENABLE 2) until the fence is enabled again.
    pub fn disable_floor(&mut self) {
        self.enabled &= !fence_type::ALT_MIN;
        self.breaches &= !fence_type::ALT_MIN;
        self.floor_disabled = true;
    }

    /// Whether any type is enabled (ArduPilot's `enabled()`).
    pub fn enabled(&self) -> bool {
        self.enabled != 0
    }

    pub fn breaches(&self) -> u8 {
        self.breaches
    }

    pub fn breach_count(&self) -> u16 {
        self.breach_count
    }

    /// Simulation time of the last breach that started from no breach, s.
    pub fn breach_time_s(&self) -> f64 {
        self.breach_time_s
    }

    /// The enabled and present types a point at `position` and `alt_rel_m` above home
    /// (None: its altitude not judged) is outside of; ArduPilot's
    /// `check_destination_within_fence` for a fly-to point.
    pub fn outside(&self, settings: &FenceSettings, fence: &LocalFence, position: Ne, alt_rel_m: Option<f64>) -> u8 {
        let active = self.enabled & settings.types & Self::present(settings, fence.has_zones());
        let from_home = position.north.hypot(position.east);
        let breached = [
            (fence_type::ALT_MAX, alt_rel_m.is_some_and(|a| a >= settings.alt_max_m)),
            (fence_type::CIRCLE, from_home >= settings.radius_m),
            (fence_type::POLYGON, fence.breached(position)),
            (fence_type::ALT_MIN, alt_rel_m.is_some_and(|a| a <= settings.alt_min_m)),
        ];
        breached.into_iter().filter(|(bit, out_of_bounds)| active & bit != 0 && *out_of_bounds).fold(0, |all, (bit, _)| all | bit)
    }

    /// Checks the aircraft at `position` and `alt_rel_m` above home at `time_s`.
    pub fn check(
        &mut self,
        settings: &FenceSettings,
        fence: &LocalFence,
        position: Ne,
        alt_rel_m: f64,
        time_s: f64,
    ) -> FenceCheck {
        let mut out = FenceCheck::default();
        let configured = settings.types;
        // A type no longer configured can be neither enabled nor breached.
        self.enabled &= configured;
        self.breaches &= configured;
        if self.enabled == 0 {
            self.breaches = 0;
            return out;
        }
        let floor = fence_type::ALT_MIN;
        if configured & floor != 0
            && self.enabled & floor == 0
            && !self.floor_disabled
            && alt_rel_m >= settings.alt_min_m + settings.margin_m
        {
            self.enabled |= floor;
            out.floor_enabled = true;
        }
        let now = self.outside(settings, fence, position, Some(alt_rel_m));
        out.new_breaches = now & !self.breaches;
        if out.new_breaches != 0 {
            if self.breaches == 0 {
                self.breach_time_s = time_s;
            }
            self.breach_count = self.breach_count.saturating_add(out.new_breaches.count_ones() as u16).min(65500);
        }
        self.breaches = now;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use missions::GeoPoint;

    fn square(half_m: f64) -> Vec<Ne> {
        vec![Ne::new(-half_m, -half_m), Ne::new(-half_m, half_m), Ne::new(half_m, half_m), Ne::new(half_m, -half_m)]
    }

    #[test]
    fn point_in_polygon_and_circle() {
        let sq = square(100.0);
        assert!(inside_polygon(Ne::new(0.0, 0.0), &sq));
        assert!(inside_polygon(Ne::new(99.0, -99.0), &sq));
        assert!(!inside_polygon(Ne::new(101.0, 0.0), &sq));
        assert!(!inside_polygon(Ne::new(0.0, -100.5), &sq));
        // A concave "L": the notch is outside.
        let l = [
            Ne::new(0.0, 0.0),
            Ne::new(0.0, 200.0),
            Ne::new(100.0, 200.0),
            Ne::new(100.0, 100.0),
            Ne::new(200.0, 100.0),
            Ne::new(200.0, 0.0),
        ];
        assert!(inside_polygon(Ne::new(50.0, 150.0), &l));
        assert!(inside_polygon(Ne::new(150.0, 50.0), &l));
        assert!(!inside_polygon(Ne::new(150.0, 150.0), &l));
        assert!(inside_circle(Ne::new(30.0, 40.0), Ne::default(), 50.0));
        assert!(!inside_circle(Ne::new(30.0, 40.1), Ne::default(), 50.0));
    }

    #[test]
    fn inclusion_and_exclusion_zones_from_geodetic() {
        let plane = LocalTangentPlane::new(47.4, 8.5);
        let at = |n: f64, e: f64| {
            let (lat_deg, lon_deg) = plane.to_geodetic(n, e);
            GeoPoint { lat_deg, lon_deg }
        };
        let fence = Fence {
            zones: vec![
                FenceZone::Polygon { inclusion: true, vertices: square(1000.0).iter().map(|p| at(p.north, p.east)).collect() },
                FenceZone::Circle { inclusion: false, center: at(500.0, 0.0), radius_m: 100.0 },
            ],
            return_point: None,
        };
        let local = LocalFence::new(&fence, &plane);
        assert!(!local.breached(Ne::new(0.0, 0.0)));
        assert!(local.breached(Ne::new(1001.0, 0.0)), "outside the inclusion polygon");
        assert!(local.breached(Ne::new(550.0, 0.0)), "inside the exclusion circle");
        let rp = local.return_point().expect("centre of the inclusion polygon");
        assert!(rp.north.abs() < 0.01 && rp.east.abs() < 0.01, "{rp:?}");
    }

    fn settings() -> FenceSettings {
        FenceSettings { types: fence_type::POLYGON, alt_max_m: 100.0, alt_min_m: -10.0, radius_m: 300.0, margin_m: 2.0 }
    }

    #[test]
    fn breach_is_new_once_and_clears_inside() {
        let s = settings();
        let fence =
            LocalFence { zones: vec![LocalZone::Polygon { inclusion: true, vertices: square(100.0) }], return_point: None };
        let mut m = FenceMonitor::default();
        let out = Ne::new(150.0, 0.0);
        assert_eq!(m.check(&s, &fence, out, 50.0, 1.0).new_breaches, 0, "disabled: nothing");
        m.enable(true, &s);
        assert_eq!(m.check(&s, &fence, Ne::default(), 50.0, 2.0).new_breaches, 0);
        assert_eq!(m.check(&s, &fence, out, 50.0, 3.0).new_breaches, fence_type::POLYGON);
        assert_eq!(m.check(&s, &fence, out, 50.0, 4.0).new_breaches, 0, "the same breach is not new");
        assert_eq!((m.breaches(), m.breach_count(), m.breach_time_s()), (fence_type::POLYGON, 1, 3.0));
        m.check(&s, &fence, Ne::default(), 50.0, 5.0);
        assert_eq!(m.breaches(), 0, "back inside");
        assert_eq!(m.check(&s, &fence, out, 50.0, 6.0).new_breaches, fence_type::POLYGON);
        assert_eq!((m.breach_count(), m.breach_time_s()), (2, 6.0));
        m.enable(false, &s);
        assert_eq!(m.breaches(), 0);
    }

    #[test]
    fn altitude_and_home_circle_and_the_floor_arming_itself() {
        let s = FenceSettings { types: fence_type::ALL, ..settings() };
        let none = LocalFence::default();
        let mut m = FenceMonitor::default();
        m.enable(true, &s);
        assert_eq!(FenceMonitor::present(&s, false), fence_type::ALL & !fence_type::POLYGON);
        let c = m.check(&s, &none, Ne::default(), -20.0, 0.0);
        assert_eq!(c, FenceCheck::default(), "below the floor before it armed: no breach");
        let c = m.check(&s, &none, Ne::default(), -7.0, 1.0);
        assert!(c.floor_enabled, "armed at FENCE_ALT_MIN + FENCE_MARGIN");
        assert_eq!(m.check(&s, &none, Ne::default(), -11.0, 2.0).new_breaches, fence_type::ALT_MIN);
        assert_eq!(m.check(&s, &none, Ne::new(0.0, 301.0), 101.0, 3.0).new_breaches, fence_type::ALT_MAX | fence_type::CIRCLE);
        assert_eq!(fence_names(fence_type::ALT_MAX | fence_type::CIRCLE), "Max Alt and Circle fences");
        assert_eq!(fence_names(fence_type::ALL), "Max Alt, Circle, Polygon and Min Alt fences");
        assert_eq!(fence_names(fence_type::POLYGON), "Polygon fence");
        m.disable_floor();
        m.check(&s, &none, Ne::default(), 50.0, 4.0);
        assert_eq!(m.check(&s, &none, Ne::default(), -50.0, 5.0).new_breaches, 0, "floor off stays off");
    }
}
