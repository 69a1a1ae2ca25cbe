//! Scenario and mission files: pure data, parsed with serde and validated,
//! with errors that name the file, the key and the reason.
//!
//! - [`scenario`]: a headless flight: initial condition, morph schedule,
//!   open-loop inputs, disturbances, controllers and pass criteria.
//! - `missions/paper/`: the paper's experiments as scenario files.

pub mod scenario;

pub use scenario::{Scenario, ScenarioError};
