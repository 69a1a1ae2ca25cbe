//! Geofence zones and rally points as data, from the items of the mission
//! protocol's FENCE and RALLY types (mavlink.io, "Mission Protocol"; ArduPilot's
//! `AC_PolyFence_loader` and `AP_Rally` for the rules). Pure data and validation:
//! the autopilot enforces the fence and flies to the rally points.
//!
//! | command | p1 | p5, p6 | p7 |
//! | --- | --- | --- | --- |
//! | NAV_FENCE_POLYGON_VERTEX_INCLUSION 5001 / _EXCLUSION 5002 | vertex count of its polygon | lat, lon | ignored |
//! | NAV_FENCE_CIRCLE_INCLUSION 5003 / _EXCLUSION 5004 | radius m | centre lat, lon | ignored |
//! | NAV_FENCE_RETURN_POINT 5000 | - | lat, lon | ignored |
//! | NAV_RALLY_POINT 5100 | - | lat, lon | altitude above home m |
//!
//! A polygon is its vertex items in a row, each giving the polygon's vertex count
//! (at least 3), as ArduPilot validates them. Fence items take any global frame (their
//! altitude is not used); rally points a relative-altitude frame (3 or 6), as on
//! ArduPilot. An empty list is a valid fence (none) and a valid set of rally points.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::item::{cmd, frame, RawItem};
use crate::mission::MAX_ITEMS;

/// A point on the WGS-84 ellipsoid, degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeoPoint {
    pub lat_deg: f64,
    pub lon_deg: f64,
}

/// One zone of a fence: the aircraft must stay inside every inclusion zone and
/// outside every exclusion zone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum FenceZone {
    /// A polygon, its vertices in order (closed implicitly).
    Polygon { inclusion: bool, vertices: Vec<GeoPoint> },
    /// A circle of `radius_m` around `center`.
    Circle { inclusion: bool, center: GeoPoint, radius_m: f64 },
}

/// A geofence: its zones and the optional return point.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Fence {
    pub zones: Vec<FenceZone>,
    pub return_point: Option<GeoPoint>,
}

/// A rally point: where RTL may go instead of home.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RallyPoint {
    pub position: GeoPoint,
    /// Altitude above home, m.
    pub altitude_rel_m: f64,
}

/// Largest vertex count of one polygon (ArduPilot keeps it in a byte).
pub const POLYGON_VERTICES_MAX: usize = 255;

/// Why a fence or rally upload was refused; `item` is the offending item's index.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum GeofenceError {
    #[error("item {item}: command {command} is not a {kind} item")]
    UnsupportedCommand { item: usize, command: u16, kind: &'static str },
    #[error("item {item}: frame {frame} is not supported ({allowed})")]
    UnsupportedFrame { item: usize, frame: u8, allowed: &'static str },
    #[error("item {item}: param{param} is not a finite number")]
    NotFinite { item: usize, param: u8 },
    #[error("item {item}: latitude {lat_deg}, longitude {lon_deg} is no point on Earth")]
    BadPosition { item: usize, lat_deg: f64, lon_deg: f64 },
    #[error("item {item}: polygon vertex count {count}, at least 3 and at most {POLYGON_VERTICES_MAX}")]
    BadVertexCount { item: usize, count: f64 },
    #[error("item {item}: vertex count {got}, but the polygon that started at item {start} has {want}")]
    VertexCountMismatch { item: usize, start: usize, want: usize, got: f64 },
    #[error("item {item}: the polygon that started at item {start} has {got} of its {want} vertices")]
    PolygonIncomplete { item: usize, start: usize, want: usize, got: usize },
    #[error("item {item}: circle radius {radius_m} m, must be positive")]
    BadRadius { item: usize, radius_m: f64 },
    #[error("item {item}: a second return point")]
    SecondReturnPoint { item: usize },
    #[error("{0} items, at most {MAX_ITEMS} are accepted")]
    TooLong(usize),
}

impl GeofenceError {
    /// The parameter (1..=7) the error is about, for MISSION_ACK's INVALID_PARAMn.
    pub fn param(&self) -> Option<u8> {
        match *self {
            Self::NotFinite { param, .. } => Some(param),
            Self::BadPosition { lat_deg, .. } => Some(if (-90.0..=90.0).contains(&lat_deg) { 6 } else { 5 }),
            Self::BadVertexCount { .. } | Self::VertexCountMismatch { .. } | Self::BadRadius { .. } => Some(1),
            _ => None,
        }
    }
}

fn position(item: usize, it: &RawItem) -> Result<GeoPoint, GeofenceError> {
    let (lat_deg, lon_deg) = (it.params[4], it.params[5]);
    for (param, v) in [(5, lat_deg), (6, lon_deg)] {
        if !v.is_finite() {
            return Err(GeofenceError::NotFinite { item, param });
        }
    }
    // (0, 0) is how an unset position reads, as ArduPilot's check_latlng treats it.
    let on_earth = (-90.0..=90.0).contains(&lat_deg) && (-180.0..=180.0).contains(&lon_deg);
    if !on_earth || (lat_deg == 0.0 && lon_deg == 0.0) {
        return Err(GeofenceError::BadPosition { item, lat_deg, lon_deg });
    }
    Ok(GeoPoint { lat_deg, lon_deg })
}

/// The polygon being read: where it started, its vertex count and kind.
struct OpenPolygon {
    start: usize,
    want: usize,
    inclusion: bool,
    vertices: Vec<GeoPoint>,
}

impl Fence {
    /// The fence the items describe (item numbers from 0), or the first reason it is not one.
    pub fn from_items(items: &[RawItem]) -> Result<Self, GeofenceError> {
        if items.len() > MAX_ITEMS {
            return Err(GeofenceError::TooLong(items.len()));
        }
        let mut fence = Fence::default();
        let mut open: Option<OpenPolygon> = None;
        for (item, it) in items.iter().enumerate() {
            if !matches!(
                it.frame,
                frame::GLOBAL
                    | frame::GLOBAL_INT
                    | frame::GLOBAL_RELATIVE_ALT
                    | frame::GLOBAL_RELATIVE_ALT_INT
                    | frame::GLOBAL_TERRAIN_ALT
                    | frame::GLOBAL_TERRAIN_ALT_INT
            ) {
                return Err(GeofenceError::UnsupportedFrame { item, frame: it.frame, allowed: "a global frame" });
            }
            let vertex = match it.command {
                cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION => Some(true),
                cmd::NAV_FENCE_POLYGON_VERTEX_EXCLUSION => Some(false),
                cmd::NAV_FENCE_CIRCLE_INCLUSION | cmd::NAV_FENCE_CIRCLE_EXCLUSION | cmd::NAV_FENCE_RETURN_POINT => None,
                command => return Err(GeofenceError::UnsupportedCommand { item, command, kind: "fence" }),
            };
            let p1 = it.params[0];
            if it.command != cmd::NAV_FENCE_RETURN_POINT && !p1.is_finite() {
                return Err(GeofenceError::NotFinite { item, param: 1 });
            }
            // A polygon must be complete before anything else starts.
            if let Some(p) = open.as_ref().filter(|p| vertex != Some(p.inclusion) && p.vertices.len() < p.want) {
                return Err(GeofenceError::PolygonIncomplete { item, start: p.start, want: p.want, got: p.vertices.len() });
            }
            let point = position(item, it)?;
            match vertex {
                Some(inclusion) => {
                    let mut p = match open.take() {
                        Some(p) if p.vertices.len() < p.want => {
                            if p1 != p.want as f64 {
                                return Err(GeofenceError::VertexCountMismatch { item, start: p.start, want: p.want, got: p1 });
                            }
                            p
                        }
                        finished => {
                            if let Some(p) = finished {
                                fence.close(p);
                            }
                            if !(3.0..=POLYGON_VERTICES_MAX as f64).contains(&p1) || p1.fract() != 0.0 {
                                return Err(GeofenceError::BadVertexCount { item, count: p1 });
                            }
                            let want = p1 as usize;
                            OpenPolygon { start: item, want, inclusion, vertices: Vec::with_capacity(want) }
                        }
                    };
                    p.vertices.push(point);
                    open = Some(p);
                }
                None => {
                    if let Some(p) = open.take() {
                        fence.close(p);
                    }
                    if it.command == cmd::NAV_FENCE_RETURN_POINT {
                        if fence.return_point.is_some() {
                            return Err(GeofenceError::SecondReturnPoint { item });
                        }
                        fence.return_point = Some(point);
                    } else {
                        if p1 <= 0.0 {
                            return Err(GeofenceError::BadRadius { item, radius_m: p1 });
                        }
                        let inclusion = it.command == cmd::NAV_FENCE_CIRCLE_INCLUSION;
                        fence.zones.push(FenceZone::Circle { inclusion, center: point, radius_m: p1 });
                    }
                }
            }
        }
        if let Some(p) = open {
            if p.vertices.len() < p.want {
                let item = items.len();
                return Err(GeofenceError::PolygonIncomplete { item, start: p.start, want: p.want, got: p.vertices.len() });
            }
            fence.close(p);
        }
        Ok(fence)
    }

    fn close(&mut self, p: OpenPolygon) {
        self.zones.push(FenceZone::Polygon { inclusion: p.inclusion, vertices: p.vertices });
    }

    /// Whether there is any zone (a return point alone fences nothing).
    pub fn has_zones(&self) -> bool {
        !self.zones.is_empty()
    }
}

impl RallyPoint {
    /// The rally points the items describe (item numbers from 0), or the first reason
    /// they are not.
    pub fn from_items(items: &[RawItem]) -> Result<Vec<Self>, GeofenceError> {
        if items.len() > MAX_ITEMS {
            return Err(GeofenceError::TooLong(items.len()));
        }
        items
            .iter()
            .enumerate()
            .map(|(item, it)| {
                if it.command != cmd::NAV_RALLY_POINT {
                    return Err(GeofenceError::UnsupportedCommand { item, command: it.command, kind: "rally" });
                }
                if !matches!(it.frame, frame::GLOBAL_RELATIVE_ALT | frame::GLOBAL_RELATIVE_ALT_INT) {
                    let allowed = "GLOBAL_RELATIVE_ALT or GLOBAL_RELATIVE_ALT_INT";
                    return Err(GeofenceError::UnsupportedFrame { item, frame: it.frame, allowed });
                }
                let position = position(item, it)?;
                let altitude_rel_m = it.params[6];
                if !altitude_rel_m.is_finite() {
                    return Err(GeofenceError::NotFinite { item, param: 7 });
                }
                Ok(RallyPoint { position, altitude_rel_m })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw(command: u16, p1: f64, lat: f64, lon: f64) -> RawItem {
        RawItem { command, frame: frame::GLOBAL_INT, params: [p1, 0.0, 0.0, 0.0, lat, lon, 0.0] }
    }

    fn square(command: u16, n: f64) -> Vec<RawItem> {
        [(47.0, 8.0), (47.0, 8.1), (47.1, 8.1), (47.1, 8.0)].iter().map(|&(a, b)| raw(command, n, a, b)).collect()
    }

    #[test]
    fn polygons_circles_and_return_point() {
        let mut items = square(cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION, 4.0);
        items.extend(square(cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION, 4.0));
        items.push(raw(cmd::NAV_FENCE_CIRCLE_EXCLUSION, 300.0, 47.05, 8.05));
        items.push(raw(cmd::NAV_FENCE_RETURN_POINT, 0.0, 47.02, 8.02));
        let fence = Fence::from_items(&items).expect("valid");
        assert_eq!(fence.zones.len(), 3, "two polygons back to back and a circle");
        assert!(matches!(&fence.zones[1], FenceZone::Polygon { inclusion: true, vertices } if vertices.len() == 4));
        assert!(matches!(fence.zones[2], FenceZone::Circle { inclusion: false, radius_m, .. } if radius_m == 300.0));
        assert_eq!(fence.return_point, Some(GeoPoint { lat_deg: 47.02, lon_deg: 8.02 }));
        assert_eq!(Fence::from_items(&[]), Ok(Fence::default()));
    }

    #[test]
    fn bad_fences_name_the_item() {
        let incl = cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION;
        let two = square(incl, 2.0)[..2].to_vec();
        assert!(matches!(Fence::from_items(&two), Err(GeofenceError::BadVertexCount { item: 0, .. })));
        let mut mixed = square(incl, 4.0);
        mixed[2].params[0] = 5.0;
        let e = Fence::from_items(&mixed).unwrap_err();
        assert!(matches!(e, GeofenceError::VertexCountMismatch { item: 2, start: 0, want: 4, .. }), "{e}");
        assert_eq!(e.param(), Some(1));
        let short = square(incl, 4.0)[..3].to_vec();
        assert!(matches!(Fence::from_items(&short), Err(GeofenceError::PolygonIncomplete { item: 3, got: 3, .. })));
        let mut interrupted = square(incl, 4.0)[..2].to_vec();
        interrupted.push(raw(cmd::NAV_FENCE_CIRCLE_INCLUSION, 100.0, 47.0, 8.0));
        assert!(matches!(Fence::from_items(&interrupted), Err(GeofenceError::PolygonIncomplete { item: 2, .. })));
        let mut nan = square(incl, 4.0);
        nan[1].params[4] = f64::NAN;
        let e = Fence::from_items(&nan).unwrap_err();
        assert_eq!((e.clone(), e.param()), (GeofenceError::NotFinite { item: 1, param: 5 }, Some(5)));
        let circle = [raw(cmd::NAV_FENCE_CIRCLE_INCLUSION, 0.0, 47.0, 8.0)];
        assert!(matches!(Fence::from_items(&circle), Err(GeofenceError::BadRadius { item: 0, .. })));
        let wp = [raw(cmd::NAV_WAYPOINT, 0.0, 47.0, 8.0)];
        assert!(matches!(Fence::from_items(&wp), Err(GeofenceError::UnsupportedCommand { item: 0, .. })));
        let twice = [raw(cmd::NAV_FENCE_RETURN_POINT, 0.0, 47.0, 8.0), raw(cmd::NAV_FENCE_RETURN_POINT, 0.0, 47.0, 8.0)];
        assert_eq!(Fence::from_items(&twice), Err(GeofenceError::SecondReturnPoint { item: 1 }));
        let far = [raw(cmd::NAV_FENCE_RETURN_POINT, 0.0, 47.0, 200.0)];
        assert_eq!(Fence::from_items(&far).unwrap_err().param(), Some(6));
    }

    #[test]
    fn rally_points_need_a_relative_frame() {
        let mut it = raw(cmd::NAV_RALLY_POINT, 0.0, 47.4, 8.5);
        it.params[6] = 150.0;
        assert_eq!(RallyPoint::from_items(&[]), Ok(Vec::new()));
        it.frame = frame::GLOBAL_RELATIVE_ALT_INT;
        let points = RallyPoint::from_items(&[it]).expect("valid");
        assert_eq!(points[0].altitude_rel_m, 150.0);
        it.frame = frame::GLOBAL;
        assert!(matches!(RallyPoint::from_items(&[it]), Err(GeofenceError::UnsupportedFrame { item: 0, .. })));
    }
}
