//! The autopilot of morphsim.
//!
//! - [`control`]: the longitudinal controllers (MPC, the paper's RMPC, tube
//!   MPC, gain-scheduled LQR, open loop) behind one enum, see
//!   `autopilot/CONTROLLERS.md`.

pub mod control;
