//! Status texts the vehicle emits.

use missions::Mission;

use crate::params::NO_MISSION;
use crate::{CommandOutcome, ParamTable, Ticket, VehicleCommand, VehicleTelemetry};

/// How urgent an operator notice is (maps onto MAVLink's MAV_SEVERITY).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// The vehicle is in danger (failsafe engaged).
    Critical,
    /// Something failed.
    Error,
    /// Something may fail.
    Warning,
    /// Normal but significant (mode changes).
    Notice,
    /// Informational.
    Info,
}

/// A message for the operator raised by the vehicle itself (failsafes, automatic mode
/// changes, controller fallbacks).
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    /// Urgency.
    pub severity: Severity,
    /// Text; the bridge truncates it to MAVLink's 50 characters.
    pub text: String,
}

/// A vehicle that a fixed-step loop can drive: commands are applied between steps, one
/// step advances simulation time by [`Vehicle::step_s`], and the loop publishes
/// [`Vehicle::telemetry`] after each step. Synchronous and clock-free: pacing against
/// the wall clock (speed-up) belongs to the driver, not to the vehicle.
pub trait Vehicle {
    /// Applies one command and answers it. Must leave the state unchanged unless the
    /// outcome is [`CommandOutcome::Accepted`].
    fn command(&mut self, command: VehicleCommand) -> CommandOutcome;
    /// Advances the simulation by one fixed step.
    fn step(&mut self);
    /// Length of one step, s of simulation time.
    fn step_s(&self) -> f64;
    /// The state after the last step.
    fn telemetry(&self) -> VehicleTelemetry;
    /// Current parameters (descriptors fixed, values may change on [`VehicleCommand::SetParam`]).
    fn params(&self) -> &ParamTable;
    /// Told once by the driver before the first step: how many times faster than the
    /// wall clock it paces the steps (1 in real time). A deadline monitor divides the
    /// sample time by it to get the wall-time budget of a control step.
    fn set_pace(&mut self, speedup: f64) {
        let _ = speedup;
    }
    /// Takes the next pending operator notice, if any.
    fn poll_notice(&mut self) -> Option<Notice> {
        None
    }
    /// The loaded mission (empty without one); changes only on commands.
    fn mission(&self) -> &Mission {
        &NO_MISSION
    }
    /// Takes the next mission item completed since the last call (mission numbering).
    fn poll_reached(&mut self) -> Option<u16> {
        None
    }
    /// Takes the next final outcome of a command answered [`CommandOutcome::InProgress`].
    /// Every ticket handed out gets exactly one.
    fn poll_outcome(&mut self) -> Option<(Ticket, CommandOutcome)> {
        None
    }
}
