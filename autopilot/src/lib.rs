//! The autopilot of morphsim: controllers scheduled on the morphing ratio xi,
//! setpoint handling and flight modes. Synchronous and allocation-free in the
//! control loop; it sees the vehicle only through observations and knows
//! nothing of MAVLink.
//!
//! - [`battery`]: the battery monitor and failsafe (ArduPilot's
//!   `AP_BattMonitor`): thresholds, timer, texts, the action to take.
//! - [`control`]: the longitudinal controllers (MPC, the paper's RMPC, tube
//!   MPC, gain-scheduled LQR, open loop) behind one enum, see
//!   `docs/controllers.md`.
//! - [`energy`]: flying on the thrust there is: engine-failure detection,
//!   the glide reference, the angle-of-attack limiter.
//! - [`geofence`]: the geofence check (ArduPilot's `AC_Fence`): which fences
//!   are breached, and when a breach is new.
//! - [`guidance`]: lateral guidance (L1, Park, Deyst and How 2004) for legs
//!   and loiter circles: a bank command.
//! - [`landing`]: the landing law: glide-path approach, flare, rollout.
//! - [`mission_exec`]: the mission executor for AUTO: items to navigation
//!   targets, actions and reached events.
//! - [`pilot`]: the autopilot: flight modes, setpoints, morph command and
//!   the controller in the loop, driven by commands and parameters.
//! - [`rc`]: RC input from a ground station: override pulses, their
//!   lifetime, the sticks on ArduPlane's channel map.
//! - [`rebuild`]: controller builds (kind, settings, LPV refit) inline or on a
//!   worker thread, swapped into the loop when done.
//! - [`setpoint`]: altitude and airspeed targets, checked against the
//!   envelope, turned into a rate-limited reference and its trim.
//! - [`vehicle`]: the vehicle's boundary as plain data: commands, outcomes,
//!   telemetry, parameters.

pub mod battery;
pub mod control;
pub mod energy;
pub mod geofence;
pub mod guidance;
pub mod landing;
pub mod mission_exec;
pub mod pilot;
pub mod rc;
pub mod rebuild;
pub mod servo;
pub mod setpoint;
pub mod takeoff;
pub use interface as vehicle;
