//! Scenario and mission files: pure data, parsed with serde and validated,
//! with errors that name the file, the key and the reason.
//!
//! - [`scenario`]: a headless flight: initial condition, morph schedule,
//!   open-loop inputs, disturbances, controllers and pass criteria.
//! - [`timetable`]: a scenario's timed tables (morph ramps, input offsets,
//!   faults) against simulation time.
//! - [`mission`]: the items a vehicle flies in AUTO, validated once for
//!   every source (MAVLink protocol, `.plan`, `QGC WPL 110`).
//! - [`item`]: MAVLink mission items by number (MAV_CMD, MAV_FRAME, seven
//!   parameters) to and from [`MissionCommand`]: the one translation used by
//!   the MAVLink bridge and by the mission files.
//! - [`fence`]: geofence zones and rally points (mission types FENCE and
//!   RALLY) from their items, validated.
//! - [`mod@file`]: QGroundControl `.plan` and `QGC WPL 110` mission files.
//! - [`params`]: parameter files (MAVProxy `.parm`, QGroundControl `.params`).
//! - `missions/paper/`: the paper's experiments as scenario files;
//!   `missions/examples/`: example missions (a rectangle circuit).

pub mod fence;
pub mod file;
pub mod item;
pub mod mission;
pub mod params;
pub mod scenario;
pub mod timetable;

pub use fence::{Fence, FenceZone, GeoPoint, GeofenceError, RallyPoint};
pub use file::{MissionFile, MissionFileError, PlannedHome};
pub use mission::{Mission, MissionCommand, MissionError, MissionLimits};
pub use scenario::{FaultKind, FaultSpec, HomeLocation, Scenario, ScenarioError, Start};
pub use timetable::Timetable;

/// Most characters of the file an error quotes: a line of megabytes is named by its
/// number and shown by its start.
pub const EXCERPT_CHARS: usize = 60;

/// The start of `text`, at most [`EXCERPT_CHARS`] characters, with `...` when cut.
pub fn excerpt(text: &str) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(EXCERPT_CHARS) {
        Some((cut, _)) => format!("{}...", &text[..cut]).into(),
        None => text.into(),
    }
}
