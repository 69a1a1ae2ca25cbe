//! RC input as ArduPilot takes it from a ground station (RC_CHANNELS_OVERRIDE,
//! MANUAL_CONTROL): channel pulses in microseconds, each override valid for
//! `RC_OVERRIDE_TIME` seconds of simulated time after it was last set, and the
//! sticks read from them on ArduPlane's default channel map (`RCMAP_*`: roll 1,
//! pitch 2, throttle 3, yaw 4).
//!
//! ```text
//! stick  = (pwm - (trim + dz)) / (max - (trim + dz))   above trim + dz, in [-1, 1]
//!        = (pwm - (trim - dz)) / ((trim - dz) - min)   below trim - dz
//!        = 0                                            inside the dead zone
//! thrott = (pwm - (min + dz)) / (max - (min + dz))     in [0, 1]
//! ```
//! with ArduPilot's `RCn_MIN` 1100, `RCn_TRIM` 1500, `RCn_MAX` 1900 and
//! ArduPlane's dead zone of 30 us on the flight channels. A channel without a live
//! override reads as ArduPlane's RC failsafe sets it: the sticks at trim
//! (centred), the throttle at idle. Pure data; the pilot owns one [`RcInput`].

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
}
