//! The autopilot. (being written)
