//! The autopilot. (being written)
pub mod vehicle;
