//! The autopilot of morphsim: controllers scheduled on the morphing ratio xi,
//! setpoint handling and flight modes. Synchronous and allocation-free in the
//! control loop; it sees the vehicle only through observations and knows
//! nothing of MAVLink.
//!
//! - [`control`]: the longitudinal controllers (MPC, the paper's RMPC, tube
//!   MPC, gain-scheduled LQR, open loop) behind one enum, see
//!   `docs/controllers.md`.
//! - [`setpoint`]: altitude and airspeed targets, checked against the
//!   envelope, turned into a rate-limited reference and its trim.
//! - [`pilot`]: the autopilot, one room per concern, each owning its state:
//!   - [`pilot::navigation`]: modes that fly somewhere (GUIDED, LOITER, RTL,
//!     AUTO): the L1 law ([`pilot::navigation::l1`]) and the mission executor
//!     ([`pilot::navigation::mission`]);
//!   - [`pilot::takeoff`] and [`pilot::landing`]: arming, the takeoff and the
//!     landing, each with its law;
//!   - [`pilot::protection`]: the controller emergency, underspeed, the engine
//!     and elevator monitors, the angle-of-attack limiter;
//!   - [`pilot::builds`]: controller builds (kind, settings, LPV refit) inline or
//!     on a worker thread, swapped into the loop when done;
//!   - [`pilot::fence`]: the geofence and rally points;
//!   - [`pilot::manual`]: MANUAL, STABILIZE, FBWA from the RC sticks;
//!   - [`pilot::battery`]: the battery monitor and failsafe (ArduPilot's
//!     `AP_BattMonitor`, [`pilot::battery::monitor`]) and its actions.
//! - [`vehicle`]: the vehicle's boundary as plain data (the `interface` crate):
//!   commands, outcomes, telemetry, parameters.

pub mod control;
pub mod pilot;
pub mod setpoint;
pub use interface as vehicle;
