//! The runway as a surface with edges: a rectangle from home (the takeoff end,
//! where a ground start stands) `length_m` along the home heading and `width_m`
//! across it, and a monitor that judges the wheels against it.
//!
//! ```text
//!            width_m
//!        |<--------->|
//!        +-----------+  along = length_m (the far end)
//!        |     ^     |
//!        |     |     |  heading
//!        |     |     |
//!        +-----o-----+  along = 0: home, the takeoff end
//! ```
//! The aircraft's reference point stands for its wheels. [`RunwayMonitor::observe`]
//! yields, once each:
//! - a takeoff past the runway's end: on a ground start, still on the wheels past
//!   the far end (no liftoff within the runway);
//! - a runway excursion: on the wheels beyond the half-width or past either end
//!   (after a liftoff, or off the side); reported again only after a return inside;
//! - a touchdown off the runway: the wheels meet the ground outside the rectangle;
//! - a misaligned touchdown: the heading more than the alignment limit from the
//!   runway's axis (either direction: a runway is landed on from both ends).
//!
//! Pure and allocation-free; positions are over the ground, north and east of home.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::events::FlightEvent;
use crate::lateral::wrap_pi;

/// Default runway length, m: a general-aviation field's paved runway, longer than
/// this aircraft's takeoff roll at 2500 m on an ISA+20 day and its landing rollout.
pub const DEFAULT_RUNWAY_LENGTH_M: f64 = 1000.0;
/// Default runway width, m (ICAO code 3, 30 m).
pub const DEFAULT_RUNWAY_WIDTH_M: f64 = 30.0;
/// Largest angle between heading and runway axis at touchdown, deg: beyond it the
/// wheels meet the runway side-loaded (a crab not taken out in the flare).
pub const DEFAULT_TOUCHDOWN_ALIGNMENT_DEG: f64 = 5.0;
/// Most events one observation yields: a touchdown off the runway and misaligned.
pub const MAX_RUNWAY_EVENTS_PER_STEP: usize = 2;

/// The runway's size and the touchdown's alignment limit; its heading and its
/// takeoff end are home's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunwaySize {
    /// Length from home along its heading, m.
    pub length_m: f64,
    /// Width, m (the centreline through home along its heading).
    pub width_m: f64,
    /// Largest heading error from the runway's axis at touchdown, deg.
    pub alignment_limit_deg: f64,
}

impl Default for RunwaySize {
    fn default() -> Self {
        Self {
            length_m: DEFAULT_RUNWAY_LENGTH_M,
            width_m: DEFAULT_RUNWAY_WIDTH_M,
            alignment_limit_deg: DEFAULT_TOUCHDOWN_ALIGNMENT_DEG,
        }
    }
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum RunwayError {
    #[error("runway: `{field}` {reason}")]
    Invalid { field: &'static str, reason: String },
}

impl RunwaySize {
    pub fn validate(&self) -> Result<(), RunwayError> {
        let check = |field: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(RunwayError::Invalid { field, reason: format!("must be in [{lo}, {hi}], got {v}") })
            }
        };
        check("length_m", self.length_m, 10.0, 20_000.0)?;
        check("width_m", self.width_m, 2.0, 500.0)?;
        check("alignment_limit_deg", self.alignment_limit_deg, 0.0, 90.0)
    }
}

/// A runway laid down at home along `heading_rad`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunwayGeometry {
    pub size: RunwaySize,
    /// Heading from the takeoff end to the far end, rad clockwise from north.
    pub heading_rad: f64,
}

impl RunwayGeometry {
    pub fn new(size: RunwaySize, heading_rad: f64) -> Result<Self, RunwayError> {
        size.validate()?;
        if !heading_rad.is_finite() {
            return Err(RunwayError::Invalid { field: "heading", reason: format!("must be finite, got {heading_rad}") });
        }
        Ok(Self { size, heading_rad })
    }

    /// (along the runway from home, right of the centreline), m, of a point
    /// `north_m`, `east_m` of home.
    pub fn along_cross_m(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let (s, c) = self.heading_rad.sin_cos();
        (north_m * c + east_m * s, -north_m * s + east_m * c)
    }

    /// The point lies on the runway (edges included).
    pub fn contains(&self, along_m: f64, cross_m: f64) -> bool {
        (0.0..=self.size.length_m).contains(&along_m) && cross_m.abs() <= 0.5 * self.size.width_m
    }

    /// Angle between `heading_rad` and the runway's axis, either direction, rad (0..pi/2).
    pub fn alignment_error_rad(&self, heading_rad: f64) -> f64 {
        let d = wrap_pi(heading_rad - self.heading_rad).abs();
        d.min(std::f64::consts::PI - d)
    }

    /// Where a point `north_m`, `east_m` of home, heading `heading_rad`, is on the runway.
    pub fn position_of(&self, north_m: f64, east_m: f64, heading_rad: f64) -> RunwayPosition {
        let (along_m, cross_m) = self.along_cross_m(north_m, east_m);
        RunwayPosition { along_m, cross_m, heading_error_rad: self.alignment_error_rad(heading_rad) }
    }
}

/// A position on the runway: along it from its takeoff end, right of its centreline,
/// and the heading's angle from its axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunwayPosition {
    pub along_m: f64,
    pub cross_m: f64,
    /// rad, 0..pi/2.
    pub heading_error_rad: f64,
}

/// Where the wheels are, as the world hands it to the monitor each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelsAt {
    pub north_m: f64,
    pub east_m: f64,
    pub heading_rad: f64,
    pub on_ground: bool,
    /// The wheels met the ground this step.
    pub touched_down: bool,
    /// The wheels left the ground this step.
    pub lifted_off: bool,
    pub airspeed_mps: f64,
}

/// Judges the wheels against the runway; see the module docs.
#[derive(Clone, Copy, Debug)]
pub struct RunwayMonitor {
    geometry: RunwayGeometry,
    /// A ground start that has not lifted off yet: on its takeoff roll.
    rolling_for_takeoff: bool,
    /// The wheels are on the ground outside the runway (reported).
    outside: bool,
}

impl RunwayMonitor {
    /// `on_the_runway`: the aircraft starts standing at home (a ground start).
    pub fn new(geometry: RunwayGeometry, on_the_runway: bool) -> Self {
        Self { geometry, rolling_for_takeoff: on_the_runway, outside: false }
    }

    pub fn geometry(&self) -> &RunwayGeometry {
        &self.geometry
    }

    /// The events of this step at `time_s` (at most [`MAX_RUNWAY_EVENTS_PER_STEP`]).
    pub fn observe(&mut self, w: &WheelsAt, time_s: f64) -> [Option<FlightEvent>; MAX_RUNWAY_EVENTS_PER_STEP] {
        let g = &self.geometry;
        let (along_m, cross_m) = g.along_cross_m(w.north_m, w.east_m);
        let inside = g.contains(along_m, cross_m);
        if w.lifted_off {
            self.rolling_for_takeoff = false;
        }
        if w.touched_down {
            self.outside = !inside;
            let error = g.alignment_error_rad(w.heading_rad);
            let limit = g.size.alignment_limit_deg.to_radians();
            return [
                (!inside).then_some(FlightEvent::TouchdownOffRunway { along_m, cross_m, time_s }),
                (error > limit).then_some(FlightEvent::TouchdownMisaligned {
                    heading_error_rad: error,
                    limit_rad: limit,
                    time_s,
                }),
            ];
        }
        if !w.on_ground {
            self.outside = false;
            return [None, None];
        }
        let event = match (inside, self.outside) {
            (false, false) if self.rolling_for_takeoff && along_m > g.size.length_m => {
                Some(FlightEvent::TakeoffPastRunwayEnd { runway_length_m: g.size.length_m, airspeed_mps: w.airspeed_mps, time_s })
            }
            (false, false) => Some(FlightEvent::RunwayExcursion { along_m, cross_m, time_s }),
            _ => None,
        };
        self.outside = !inside;
        [event, None]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runway(heading_deg: f64) -> RunwayGeometry {
        RunwayGeometry::new(RunwaySize { length_m: 500.0, width_m: 20.0, alignment_limit_deg: 5.0 }, heading_deg.to_radians())
            .unwrap()
    }

    fn rolling(north_m: f64, east_m: f64) -> WheelsAt {
        WheelsAt {
            north_m,
            east_m,
            heading_rad: 0.0,
            on_ground: true,
            touched_down: false,
            lifted_off: false,
            airspeed_mps: 20.0,
        }
    }

    #[test]
    fn along_and_across_follow_the_heading() {
        let g = runway(90.0);
        let (along, cross) = g.along_cross_m(-5.0, 100.0);
        // Heading east, south is right of the centreline.
        assert!((along - 100.0).abs() < 1e-9 && (cross - 5.0).abs() < 1e-9, "{along} {cross}");
        assert!(g.contains(along, cross) && !g.contains(-1.0, 0.0) && !g.contains(100.0, 10.5));
        // Landing on the reciprocal is aligned; 6 deg off either way is not.
        assert!(g.alignment_error_rad(270f64.to_radians()) < 1e-9);
        assert!((g.alignment_error_rad(264f64.to_radians()) - 6f64.to_radians()).abs() < 1e-9);
        assert!((g.alignment_error_rad(96f64.to_radians()) - 6f64.to_radians()).abs() < 1e-9);
    }

    /// Still on the wheels past the far end on the takeoff roll: named once.
    #[test]
    fn a_roll_past_the_end_is_a_takeoff_past_the_runway() {
        let mut m = RunwayMonitor::new(runway(0.0), true);
        let events: Vec<_> = (0..700).flat_map(|i| m.observe(&rolling(i as f64, 0.0), i as f64 * 0.1)).flatten().collect();
        assert!(
            matches!(events[..], [FlightEvent::TakeoffPastRunwayEnd { runway_length_m, .. }] if runway_length_m == 500.0),
            "{events:?}"
        );
    }

    /// After a liftoff and touchdown on the runway, rolling off the side is an excursion.
    #[test]
    fn off_the_side_after_a_landing_is_an_excursion() {
        let mut m = RunwayMonitor::new(runway(0.0), true);
        let mut airborne = rolling(200.0, 0.0);
        airborne.lifted_off = true;
        airborne.on_ground = false;
        assert_eq!(m.observe(&airborne, 1.0), [None, None]);
        let down = WheelsAt { touched_down: true, ..rolling(300.0, 2.0) };
        assert_eq!(m.observe(&down, 2.0), [None, None]);
        let events: Vec<_> = (0..20).flat_map(|i| m.observe(&rolling(300.0, i as f64), 3.0)).flatten().collect();
        assert!(matches!(events[..], [FlightEvent::RunwayExcursion { cross_m, .. }] if cross_m > 10.0), "{events:?}");
    }

    /// A touchdown 15 m right of a 20 m wide runway's centreline, crabbed 8 deg: both named.
    #[test]
    fn an_off_centre_crabbed_touchdown_is_named_twice() {
        let mut m = RunwayMonitor::new(runway(0.0), false);
        let down = WheelsAt { touched_down: true, heading_rad: 8f64.to_radians(), ..rolling(300.0, 15.0) };
        let events = m.observe(&down, 2.0);
        assert!(matches!(events[0], Some(FlightEvent::TouchdownOffRunway { cross_m, .. }) if cross_m == 15.0), "{events:?}");
        assert!(matches!(events[1], Some(FlightEvent::TouchdownMisaligned { .. })), "{events:?}");
        // Rolling on off the runway is the same excursion, not a second one.
        assert_eq!(m.observe(&rolling(310.0, 15.0), 2.1), [None, None]);
    }

    #[test]
    fn bad_sizes_are_named() {
        let err = RunwayGeometry::new(RunwaySize { width_m: f64::NAN, ..RunwaySize::default() }, 0.0).unwrap_err();
        assert!(err.to_string().contains("width_m"), "{err}");
    }
}
