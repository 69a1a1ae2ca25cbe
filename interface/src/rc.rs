//! Pilot input as the vehicle takes it: sticks, roll, pitch and yaw in -1..1 and the
//! throttle in 0..1, each axis set, kept or released by one input. The MAVLink bridge
//! decodes RC_CHANNELS_OVERRIDE's pulses and MANUAL_CONTROL's axes into them, with
//! ArduPlane's channel map, trims and dead zones (`mavlink_bridge::rc`); the vehicle
//! knows nothing of pulses. A set axis is live for `RC_OVERRIDE_TIME` seconds of
//! simulated time after its last input, as ArduPilot's overrides.

use thiserror::Error;

/// What one input asks of one stick axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StickAxis {
    /// Leave the axis as it is.
    Keep,
    /// Give the axis back to the radio: no input on it.
    Release,
    /// The stick at this deflection.
    Set(f64),
}

/// One stick input (one override message).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StickInput {
    /// Roll, -1 full left .. 1 full right.
    pub roll: StickAxis,
    /// Pitch, -1 full nose down .. 1 full nose up (stick back).
    pub pitch: StickAxis,
    /// Throttle, 0 idle .. 1 full.
    pub throttle: StickAxis,
    /// Yaw (rudder), -1 .. 1.
    pub yaw: StickAxis,
}

/// A stick deflection outside its axis' range.
#[derive(Clone, Copy, Debug, PartialEq, Error)]
#[error("{axis} stick {value}: must be within {min}..{max}")]
pub struct StickError {
    pub axis: &'static str,
    pub value: f64,
    pub min: f64,
    pub max: f64,
}

impl StickInput {
    /// Every set axis within its range (NaN is not).
    pub fn check(&self) -> Result<(), StickError> {
        let axes =
            [("roll", self.roll, -1.0), ("pitch", self.pitch, -1.0), ("throttle", self.throttle, 0.0), ("yaw", self.yaw, -1.0)];
        for (axis, value, min) in axes {
            if let StickAxis::Set(v) = value {
                if !(min..=1.0).contains(&v) {
                    return Err(StickError { axis, value: v, min, max: 1.0 });
                }
            }
        }
        Ok(())
    }
}

/// The sticks the vehicle flies from: live inputs as set, the others as ArduPlane's RC
/// failsafe sets them (centred, throttle idle).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sticks {
    /// Roll, -1 full left .. 1 full right.
    pub roll: f64,
    /// Pitch, -1 full nose down .. 1 full nose up (stick back).
    pub pitch: f64,
    /// Throttle, 0 idle .. 1 full.
    pub throttle: f64,
    /// Yaw (rudder), -1 .. 1.
    pub yaw: f64,
}
