//! Scenario and mission files: pure data, parsed with serde and validated,
//! with errors that name the file, the key and the reason.
//!
//! - [`scenario`]: a headless flight: initial condition, morph schedule,
//!   open-loop inputs, disturbances, controllers and pass criteria.
//! - [`mission`]: the items a vehicle flies in AUTO, validated once for
//!   every source (MAVLink protocol, `.plan`, `QGC WPL 110`).
//! - `missions/paper/`: the paper's experiments as scenario files.

pub mod mission;
pub mod scenario;

pub use mission::{Mission, MissionCommand, MissionError, MissionLimits};
pub use scenario::{Scenario, ScenarioError};
