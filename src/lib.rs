//! The `morphsim` binary's library half: the wiring and pacing that the
//! command line and the cross-crate tests share. No algorithms live here:
//! the plant is `sim`, the controllers `autopilot`, the files `missions`, the
//! vehicle (world and pilot stepped together) `vehicle`, re-exported here.
//!
//! - [`flight`]: the headless runner (`morphsim fly`).
//! - [`record`]: what a flight keeps of its steps (statistics, output samples, trace).
//! - [`summary`]: deviations, LPV agreement, solver statistics and verdicts.
//! - [`output`]: CSV and JSON files, written atomically.
//! - [`junit`]: the pass criteria as JUnit XML for CI.
//! - [`plots`]: PNG plots of a flight.
//! - [`sweep`]: grids and Monte Carlo of flights (`morphsim sweep`).
//! - [`pacing`]: the vehicle thread's driver behind the bridge (paced or lockstep).
//! - [`logging`]: stderr logging that survives a closed stderr and never blocks.
//! - [`interrupt`]: SIGINT, SIGTERM and SIGHUP end a headless flight cleanly.
//! - [`dataflash`]: the flight's ArduPilot DataFlash log (`.BIN`), written off the loop.
//! - [`console`]: the status line `serve` shows on a terminal.
//! - [`bench`]: `morphsim bench-load`, N ground stations against `morphsim serve`.

pub mod bench;
pub mod console;
pub mod dataflash;
pub mod flight;
pub mod interrupt;
pub mod junit;
pub mod logging;
pub mod output;
pub mod pacing;
pub mod plots;
pub mod record;
pub mod summary;
pub mod sweep;

/// The vehicle crate's modules, under the paths the binary and the tests name them by.
pub use ::vehicle::{deadline, faults, sim_params, stored_params};
pub mod vehicle {
    //! The vehicle ([`::vehicle`]), under the binary's path.
    pub use ::vehicle::*;
}
