//! The simulated vehicle: the world ([`sim::World`]: plant, actuators and their
//! faults, sensors, disturbances, wind) and its pilot, stepped together by one
//! function, [`SimVehicle::step`]. Every driver flies it: `morphsim serve` paces it
//! against the wall clock, `morphsim fly` and `sweep` step it as fast as they go,
//! the tests step it by hand. What differs between them is configuration
//! ([`VehicleSetup`]), never a second loop.
//!
//! - [`sim_vehicle`]: the vehicle, its setup and its per-step record.
//! - [`pilot`]: who flies it: the whole autopilot, or a bare controller (the
//!   paper's experiments: one controller holding one operating point).
//! - [`schedule`]: a scenario's timed tables (morph ramps, input offsets, faults),
//!   applied by the vehicle at their ticks, served or headless alike.
//! - [`sim_params`]: the simulation's SIM_ parameters, which the vehicle applies to the world.
//! - [`stored_params`]: ArduPlane's hardware parameters, stored with no effect.
//! - [`faults`]: the fault parameters (and scenario faults) to what each layer applies.
//! - [`trim_memo`]: the bare pilot's trims, remembered across a process's flights.
//! - [`deadline`]: the deadline monitor: control-step wall time against its budget.

pub mod deadline;
pub mod faults;
pub mod pilot;
pub mod schedule;
pub mod setup;
pub mod sim_params;
pub mod sim_vehicle;
pub mod stored_params;
pub mod trim_memo;

pub use pilot::{BarePilot, Pilot};
pub use sim_vehicle::*;
