//! The stick inputs in force and the sticks read from them (the data types are the
//! vehicle interface's, [`interface::rc`]; the bridge decodes RC pulses into them).

pub use interface::rc::*;

/// Axes in the order of [`StickInput`]'s fields.
const ROLL: usize = 0;
const PITCH: usize = 1;
const THROTTLE: usize = 2;
const YAW: usize = 3;

/// The stick inputs in force, with when each was last set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StickState {
    /// Deflection per axis; `None`: no input.
    value: [Option<f64>; 4],
    /// Simulated time each was last set, s.
    set_at_s: [f64; 4],
}

impl Default for StickState {
    fn default() -> Self {
        StickState { value: [None; 4], set_at_s: [f64::NEG_INFINITY; 4] }
    }
}

impl StickState {
    /// Takes an input at simulated time `now_s` (checked by the caller).
    pub fn apply(&mut self, input: &StickInput, now_s: f64) {
        for (i, axis) in [input.roll, input.pitch, input.throttle, input.yaw].into_iter().enumerate() {
            match axis {
                StickAxis::Set(v) => {
                    self.value[i] = Some(v);
                    self.set_at_s[i] = now_s;
                }
                StickAxis::Release => {
                    self.value[i] = None;
                    self.set_at_s[i] = f64::NEG_INFINITY;
                }
                StickAxis::Keep => {}
            }
        }
    }

    /// Axis `i`'s live input: set, and younger than `timeout_s` (negative: inputs
    /// never time out; 0: inputs are off, as ArduPilot's `RC_OVERRIDE_TIME`).
    fn axis(&self, i: usize, now_s: f64, timeout_s: f64) -> Option<f64> {
        let live = timeout_s < 0.0 || (timeout_s > 0.0 && now_s - self.set_at_s[i] < timeout_s);
        self.value[i].filter(|_| live)
    }

    /// Whether any flight axis (roll, pitch, throttle) has a live input.
    pub fn live(&self, now_s: f64, timeout_s: f64) -> bool {
        [ROLL, PITCH, THROTTLE].iter().any(|&i| self.axis(i, now_s, timeout_s).is_some())
    }

    /// The sticks now: live axes as set, the others as the RC failsafe sets them
    /// (centred, throttle idle).
    pub fn sticks(&self, now_s: f64, timeout_s: f64) -> Sticks {
        let axis = |i| self.axis(i, now_s, timeout_s).unwrap_or(0.0);
        Sticks { roll: axis(ROLL), pitch: axis(PITCH), throttle: axis(THROTTLE), yaw: axis(YAW) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(roll: StickAxis, pitch: StickAxis, throttle: StickAxis, yaw: StickAxis) -> StickInput {
        StickInput { roll, pitch, throttle, yaw }
    }

    #[test]
    fn kept_axes_stay_released_ones_clear_and_inputs_time_out() {
        use StickAxis::{Keep, Release, Set};
        let mut s = StickState::default();
        assert_eq!(s.sticks(0.0, 3.0), Sticks::default(), "no input: centred, idle");
        assert!(!s.live(0.0, 3.0));
        s.apply(&input(Set(0.5), Set(-0.2), Set(0.8), Set(0.0)), 0.0);
        s.apply(&input(Keep, Keep, Release, Set(0.1)), 1.0);
        let now = s.sticks(1.0, 3.0);
        assert_eq!((now.roll, now.pitch, now.throttle, now.yaw), (0.5, -0.2, 0.0, 0.1));
        // Roll was set at 0 s, yaw again at 1 s: 3 s later only yaw lives.
        assert_eq!(s.sticks(3.5, 3.0), Sticks { yaw: 0.1, ..Sticks::default() });
        assert!(!s.live(3.5, 3.0), "yaw is not a flight axis");
        assert!(s.live(3.5, -1.0), "negative: no timeout");
        assert!(!s.live(1.0, 0.0), "0: inputs off");
    }
}
