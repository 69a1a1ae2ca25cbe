//! The `morphsim` binary's library half: the wiring and pacing that the
//! command line and the cross-crate tests share. No algorithms live here:
//! the plant is `sim`, the controllers `autopilot`, the files `missions`.
//!
//! - [`flight`]: the headless runner (`morphsim fly`).
//! - [`summary`]: deviations, LPV agreement, solver statistics and verdicts.
//! - [`output`]: CSV and JSON files, written atomically.
//! - [`vehicle`]: plant + disturbances + autopilot behind `morphsim serve`.
//! - [`bench`]: `morphsim bench-load`, N ground stations against `morphsim serve`.

pub mod bench;
pub mod flight;
pub mod output;
pub mod plots;
pub mod summary;
pub mod vehicle;
