//! The overrides in force and the sticks read from them (the data types are the
//! vehicle interface's, [`interface::rc`]).

pub use interface::rc::*;

/// The pilot's sticks, normalised.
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

/// A centred stick channel's pulse, us, normalised with the dead zone.
pub fn stick_from_pulse(pulse_us: f64) -> f64 {
    let high = PULSE_TRIM_US + DEAD_ZONE_US;
    let low = PULSE_TRIM_US - DEAD_ZONE_US;
    if pulse_us > high {
        ((pulse_us - high) / (PULSE_MAX_US - high)).min(1.0)
    } else if pulse_us < low {
        ((pulse_us - low) / (low - PULSE_MIN_US)).max(-1.0)
    } else {
        0.0
    }
}

/// The throttle channel's pulse, us, as a fraction 0..1 with the dead zone above
/// `RCn_MIN`.
pub fn throttle_from_pulse(pulse_us: f64) -> f64 {
    let low = PULSE_MIN_US + DEAD_ZONE_US;
    ((pulse_us - low) / (PULSE_MAX_US - low)).clamp(0.0, 1.0)
}

/// The overrides in force, with when each was last set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcInput {
    /// Override pulse per channel, us; 0: none.
    pulse_us: [u16; RC_CHANNELS],
    /// Simulated time each was last set, s.
    set_at_s: [f64; RC_CHANNELS],
}

impl Default for RcInput {
    fn default() -> Self {
        RcInput { pulse_us: [0; RC_CHANNELS], set_at_s: [f64::NEG_INFINITY; RC_CHANNELS] }
    }
}

impl RcInput {
    /// Takes an override at simulated time `now_s`.
    pub fn apply(&mut self, o: &RcOverride, now_s: f64) {
        for (i, c) in o.channels.iter().enumerate() {
            match *c {
                ChannelValue::Pulse(v) => {
                    self.pulse_us[i] = v;
                    self.set_at_s[i] = now_s;
                }
                ChannelValue::Release => {
                    self.pulse_us[i] = 0;
                    self.set_at_s[i] = f64::NEG_INFINITY;
                }
                ChannelValue::Keep | ChannelValue::OutOfRange(_) => {}
            }
        }
    }

    /// Channel `channel`'s (1-based) live override, us: set, and younger than
    /// `timeout_s` (negative: overrides never time out; 0: overrides are off, as
    /// ArduPilot's `RC_OVERRIDE_TIME`).
    pub fn pulse(&self, channel: usize, now_s: f64, timeout_s: f64) -> Option<u16> {
        let i = channel.checked_sub(1).filter(|&i| i < RC_CHANNELS)?;
        let v = self.pulse_us[i];
        let live = v != 0 && (timeout_s < 0.0 || (timeout_s > 0.0 && now_s - self.set_at_s[i] < timeout_s));
        live.then_some(v)
    }

    /// Every channel's live pulse, us (0: none), for RC_CHANNELS.
    pub fn pulses(&self, now_s: f64, timeout_s: f64) -> [u16; RC_CHANNELS] {
        std::array::from_fn(|i| self.pulse(i + 1, now_s, timeout_s).unwrap_or(0))
    }

    /// Whether any flight channel (roll, pitch, throttle) has a live override.
    pub fn live(&self, now_s: f64, timeout_s: f64) -> bool {
        [RCMAP_ROLL, RCMAP_PITCH, RCMAP_THROTTLE].iter().any(|&c| self.pulse(c, now_s, timeout_s).is_some())
    }

    /// The sticks now: overridden channels as their pulses say, the others as the
    /// RC failsafe sets them (centred, throttle idle).
    pub fn sticks(&self, now_s: f64, timeout_s: f64) -> Sticks {
        let stick = |c| self.pulse(c, now_s, timeout_s).map_or(0.0, |v| stick_from_pulse(f64::from(v)));
        Sticks {
            roll: stick(RCMAP_ROLL),
            pitch: stick(RCMAP_PITCH),
            throttle: self.pulse(RCMAP_THROTTLE, now_s, timeout_s).map_or(0.0, |v| throttle_from_pulse(f64::from(v))),
            yaw: stick(RCMAP_YAW),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn override_fields_follow_mavlink_and_ardupilot() {
        assert_eq!(ChannelValue::from_override(0), ChannelValue::Release);
        assert_eq!(ChannelValue::from_override(u16::MAX), ChannelValue::Keep);
        assert_eq!(ChannelValue::from_override(800), ChannelValue::Pulse(800));
        assert_eq!(ChannelValue::from_override(2200), ChannelValue::Pulse(2200));
        assert_eq!(ChannelValue::from_override(799), ChannelValue::OutOfRange(799));
        assert_eq!(ChannelValue::from_override(2201), ChannelValue::OutOfRange(2201));
        let o = RcOverride::from_raw([1500, 3000, 0, u16::MAX, 1, 1000, 1000, 1000]);
        assert_eq!(o.out_of_range(), Some((2, 3000)));
    }

    #[test]
    fn ignored_and_kept_fields_leave_the_channel_and_release_clears_it() {
        let mut rc = RcInput::default();
        rc.apply(&RcOverride::from_raw([1700, 1600, 1800, 1500, 0, 0, 0, 0]), 0.0);
        rc.apply(&RcOverride::from_raw([u16::MAX, 5000, 0, 1500, 0, 0, 0, 0]), 1.0);
        assert_eq!(rc.pulse(1, 1.0, 3.0), Some(1700), "UINT16_MAX keeps");
        assert_eq!(rc.pulse(2, 1.0, 3.0), Some(1600), "out of range is not taken");
        assert_eq!(rc.pulse(3, 1.0, 3.0), None, "0 releases");
        // Channel 1 was set at 0 s, channel 4 again at 1 s: 3 s later only 4 lives.
        assert_eq!(rc.pulse(1, 3.0, 3.0), None);
        assert_eq!(rc.pulse(4, 3.5, 3.0), Some(1500));
        assert_eq!(rc.pulse(4, 3.5, -1.0), Some(1500), "negative: no timeout");
        assert_eq!(rc.pulse(4, 1.0, 0.0), None, "0: overrides off");
        assert_eq!(rc.pulse(0, 1.0, 3.0), None);
        assert_eq!(rc.pulse(9, 1.0, 3.0), None);
    }

    #[test]
    fn pulses_map_to_sticks_with_ardupilots_ranges_and_dead_zone() {
        assert_eq!(stick_from_pulse(1500.0), 0.0);
        assert_eq!(stick_from_pulse(1529.0), 0.0, "inside the dead zone");
        assert_eq!(stick_from_pulse(1900.0), 1.0);
        assert_eq!(stick_from_pulse(2100.0), 1.0, "clamped");
        assert_eq!(stick_from_pulse(1100.0), -1.0);
        assert!((stick_from_pulse(1715.0) - 0.5).abs() < 1e-12, "halfway between 1530 and 1900");
        assert_eq!(throttle_from_pulse(1000.0), 0.0);
        assert_eq!(throttle_from_pulse(1900.0), 1.0);
        assert!((throttle_from_pulse(1515.0) - 0.5).abs() < 1e-12);
        let rc = RcInput::default();
        assert_eq!(rc.sticks(0.0, 3.0), Sticks::default(), "no RC: centred, idle");
        assert!(!rc.live(0.0, 3.0));
    }

    #[test]
    fn manual_control_axes_become_pulses_on_the_default_map() {
        let o = RcOverride::from_manual_control(0, 1000, 500, i16::MAX);
        assert_eq!(o.channels[0], ChannelValue::Pulse(1900), "full right roll");
        assert_eq!(o.channels[1], ChannelValue::Pulse(1500), "pitch centred");
        assert_eq!(o.channels[2], ChannelValue::Pulse(1500), "half throttle");
        assert_eq!(o.channels[3], ChannelValue::Keep, "INT16_MAX: axis unused");
        let forward = RcOverride::from_manual_control(1000, 0, 0, 0);
        assert_eq!(forward.channels[1], ChannelValue::Pulse(1100), "forward stick: nose down");
        let odd = RcOverride::from_manual_control(i16::MIN, 0, -5, 0);
        assert_eq!(odd.channels[1], ChannelValue::Pulse(1900), "i16::MIN saturates");
        assert_eq!(odd.channels[2], ChannelValue::Pulse(1100), "below 0 clamps to idle");
    }
}
