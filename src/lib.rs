//! The `morphsim` binary's library half: the wiring and pacing that the
//! command line and the cross-crate tests share. No algorithms live here:
//! the plant is `sim`, the controllers `autopilot`, the files `missions`.
//!
//! - [`flight`]: the headless runner (`morphsim fly`).
//! - [`record`]: what a flight keeps of its steps (statistics, output samples, trace).
//! - [`summary`]: deviations, LPV agreement, solver statistics and verdicts.
//! - [`output`]: CSV and JSON files, written atomically.
//! - [`junit`]: the pass criteria as JUnit XML for CI.
//! - [`plots`]: PNG plots of a flight.
//! - [`sweep`]: grids and Monte Carlo of flights (`morphsim sweep`).
//! - [`vehicle`]: the vehicle, world (plant, actuators, sensors, disturbances, wind)
//!   and autopilot stepped together: what `serve`, `fly` and the tests all fly.
//! - [`sim_params`]: the simulation's SIM_ parameters, which the vehicle owns.
//! - [`pacing`]: the vehicle thread's driver behind the bridge (paced or lockstep).
//! - [`faults`]: the fault parameters (and scenario faults) to what each layer applies.
//! - [`deadline`]: the deadline monitor: control-step wall time against its budget.
//! - [`logging`]: stderr logging that survives a closed stderr and never blocks.
//! - [`interrupt`]: SIGINT, SIGTERM and SIGHUP end a headless flight cleanly.
//! - [`console`]: the status line `serve` shows on a terminal.
//! - [`bench`]: `morphsim bench-load`, N ground stations against `morphsim serve`.

pub mod bench;
pub mod console;
pub mod deadline;
pub mod faults;
pub mod flight;
pub mod interrupt;
pub mod junit;
pub mod logging;
pub mod output;
pub mod pacing;
pub mod plots;
pub mod record;
pub mod sim_params;
pub mod summary;
pub mod sweep;
pub mod vehicle;
