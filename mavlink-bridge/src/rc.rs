//! RC input as ArduPilot takes it from a ground station (RC_CHANNELS_OVERRIDE,
//! MANUAL_CONTROL), decoded here so the vehicle takes sticks
//! ([`interface::rc::StickInput`]): channel pulses in microseconds, read on
//! ArduPlane's default channel map (`RCMAP_*`: roll 1, pitch 2, throttle 3, yaw 4),
//!
//! ```text
//! stick  = (pwm - (trim + dz)) / (max - (trim + dz))   above trim + dz, in [-1, 1]
//!        = (pwm - (trim - dz)) / ((trim - dz) - min)   below trim - dz
//!        = 0                                            inside the dead zone
//! thrott = (pwm - (min + dz)) / (max - (min + dz))     in [0, 1]
//! ```
//! with ArduPilot's `RCn_MIN` 1100, `RCn_TRIM` 1500, `RCn_MAX` 1900 and
//! ArduPlane's dead zone of 30 us on the flight channels. The bridge keeps the pulses
//! in force ([`RcEcho`]) for RC_CHANNELS, each live for `RC_OVERRIDE_TIME` seconds of
//! simulated time after it was last set, as the vehicle keeps the sticks.

use interface::rc::{StickAxis, StickInput};

/// Channels an override may set (RC_CHANNELS_OVERRIDE's chan1..chan8).
pub const RC_CHANNELS: usize = 8;
/// Pulses outside this range, us, are not taken (0 and `u16::MAX` excepted: they
/// release and leave a channel).
pub const PULSE_VALID_US: std::ops::RangeInclusive<u16> = 800..=2200;
/// ArduPilot's `RCn_MIN`, `RCn_TRIM`, `RCn_MAX` defaults, us.
pub const PULSE_MIN_US: f64 = 1100.0;
pub const PULSE_TRIM_US: f64 = 1500.0;
pub const PULSE_MAX_US: f64 = 1900.0;
/// ArduPlane's default dead zone on roll, pitch, throttle and rudder, us.
pub const DEAD_ZONE_US: f64 = 30.0;
/// ArduPlane's default channel map (`RCMAP_ROLL`, `RCMAP_PITCH`,
/// `RCMAP_THROTTLE`, `RCMAP_YAW`), 1-based as the parameters are.
pub const RCMAP_ROLL: usize = 1;
pub const RCMAP_PITCH: usize = 2;
pub const RCMAP_THROTTLE: usize = 3;
pub const RCMAP_YAW: usize = 4;

/// What one field of an override asks of its channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelValue {
    /// Leave the channel as it is (MAVLink's `UINT16_MAX` on chan1..chan8).
    Keep,
    /// Give the channel back to the radio (0): no override on it.
    Release,
    /// A pulse, us, inside [`PULSE_VALID_US`].
    Pulse(u16),
    /// A pulse outside [`PULSE_VALID_US`]: not taken, the channel is left as it is.
    OutOfRange(u16),
}

impl ChannelValue {
    /// RC_CHANNELS_OVERRIDE's meaning of a chan1..chan8 field.
    pub fn from_override(raw: u16) -> Self {
        match raw {
            0 => ChannelValue::Release,
            u16::MAX => ChannelValue::Keep,
            v if PULSE_VALID_US.contains(&v) => ChannelValue::Pulse(v),
            v => ChannelValue::OutOfRange(v),
        }
    }
}

/// One override message, channel 1 first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RcOverride {
    pub channels: [ChannelValue; RC_CHANNELS],
}

impl RcOverride {
    /// An override from RC_CHANNELS_OVERRIDE's chan1_raw..chan8_raw.
    pub fn from_raw(raw: [u16; RC_CHANNELS]) -> Self {
        RcOverride { channels: raw.map(ChannelValue::from_override) }
    }

    /// The first field that was out of range, if any.
    pub fn out_of_range(&self) -> Option<(usize, u16)> {
        self.channels.iter().enumerate().find_map(|(i, c)| match *c {
            ChannelValue::OutOfRange(v) => Some((i + 1, v)),
            _ => None,
        })
    }

    /// MANUAL_CONTROL's axes as ArduPlane maps them (`handle_manual_control_axes`):
    /// y roll and r yaw in -1000..1000, x pitch in -1000..1000 forward (nose down)
    /// positive, z throttle in 0..1000; `i16::MAX` leaves an axis out. Each axis
    /// becomes a pulse between `RCn_MIN` and `RCn_MAX`; the other channels are kept.
    pub fn from_manual_control(x: i16, y: i16, z: i16, r: i16) -> Self {
        let mut channels = [ChannelValue::Keep; RC_CHANNELS];
        let span = PULSE_MAX_US - PULSE_MIN_US;
        let axis = |value: i16, sign: f64, offset: f64, scale: f64| -> ChannelValue {
            if value == i16::MAX {
                return ChannelValue::Keep;
            }
            let pulse = PULSE_MIN_US + span * ((sign * f64::from(value) + offset) / scale).clamp(0.0, 1.0);
            ChannelValue::Pulse(pulse.round() as u16)
        };
        channels[RCMAP_ROLL - 1] = axis(y, 1.0, 1000.0, 2000.0);
        // Reversed: forward stick is nose down, a low pulse on the pitch channel.
        channels[RCMAP_PITCH - 1] = axis(x, -1.0, 1000.0, 2000.0);
        channels[RCMAP_THROTTLE - 1] = axis(z, 1.0, 0.0, 1000.0);
        channels[RCMAP_YAW - 1] = axis(r, 1.0, 1000.0, 2000.0);
        RcOverride { channels }
    }

    /// The sticks this override sets: a pulse as its stick, a release as a release;
    /// a kept or out-of-range field leaves its axis.
    pub fn stick_input(&self) -> StickInput {
        let axis = |channel: usize, decode: fn(f64) -> f64| match self.channels[channel - 1] {
            ChannelValue::Pulse(v) => StickAxis::Set(decode(f64::from(v))),
            ChannelValue::Release => StickAxis::Release,
            ChannelValue::Keep | ChannelValue::OutOfRange(_) => StickAxis::Keep,
        };
        StickInput {
            roll: axis(RCMAP_ROLL, stick_from_pulse),
            pitch: axis(RCMAP_PITCH, stick_from_pulse),
            throttle: axis(RCMAP_THROTTLE, throttle_from_pulse),
            yaw: axis(RCMAP_YAW, stick_from_pulse),
        }
    }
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
pub struct RcEcho {
    /// Override pulse per channel, us; 0: none.
    pulse_us: [u16; RC_CHANNELS],
    /// Simulated time each was last set, s.
    set_at_s: [f64; RC_CHANNELS],
}

impl Default for RcEcho {
    fn default() -> Self {
        RcEcho { pulse_us: [0; RC_CHANNELS], set_at_s: [f64::NEG_INFINITY; RC_CHANNELS] }
    }
}

impl RcEcho {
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
        let mut rc = RcEcho::default();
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
        let o = RcOverride::from_raw([1715, 1100, 1515, u16::MAX, 0, 0, 0, 0]);
        let s = o.stick_input();
        assert!(matches!(s.roll, StickAxis::Set(v) if (v - 0.5).abs() < 1e-12));
        assert_eq!((s.pitch, s.yaw), (StickAxis::Set(-1.0), StickAxis::Keep));
        assert!(matches!(s.throttle, StickAxis::Set(v) if (v - 0.5).abs() < 1e-12));
        assert_eq!(RcOverride::from_raw([0, 3000, 0, 0, 0, 0, 0, 0]).stick_input().pitch, StickAxis::Keep, "out of range");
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
