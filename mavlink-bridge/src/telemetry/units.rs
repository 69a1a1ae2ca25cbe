//! Field conversions: every value finite and clamped to its field.

use super::*;

pub(super) fn finite(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

pub(super) fn f32_of(x: f64) -> f32 {
    finite(x) as f32
}

pub(super) fn time_boot_ms(t: &VehicleTelemetry) -> u32 {
    (finite(t.time_s) * 1000.0) as u32
}

pub(super) fn time_usec(t: &VehicleTelemetry) -> u64 {
    (finite(t.time_s) * 1e6) as u64
}

pub(super) fn deg_e7(deg: f64) -> i32 {
    (finite(deg) * 1e7).round() as i32
}

pub(super) fn mm(m: f64) -> i32 {
    (finite(m) * 1000.0).round() as i32
}

/// Heading in centidegrees [0, 36000).
pub(super) fn heading_cdeg(t: &VehicleTelemetry) -> u16 {
    cdeg(t.heading_rad)
}

/// An angle in centidegrees [0, 36000).
pub(super) fn cdeg(rad: f64) -> u16 {
    (finite(rad).to_degrees().rem_euclid(360.0) * 100.0) as u16 % 36000
}

/// A velocity in cm/s, saturated into i16.
pub(super) fn cm_per_s(mps: f64) -> i16 {
    (finite(mps) * 100.0).clamp(-32767.0, 32767.0) as i16
}

/// PWM for a normalised value in [-1, 1] (1000..2000 µs).
pub(super) fn pwm_signed(x: f64) -> u16 {
    (1500.0 + 500.0 * finite(x).clamp(-1.0, 1.0)).round() as u16
}

/// PWM for a value in [0, 1].
pub(super) fn pwm_unit(x: f64) -> u16 {
    (1000.0 + 1000.0 * finite(x).clamp(0.0, 1.0)).round() as u16
}

/// Elevator travel that maps to full PWM deflection, rad (the paper's +-40 deg box).
pub(super) const ELEVATOR_FULL_RAD: f64 = 40.0 * std::f64::consts::PI / 180.0;

/// The IMU's specific force in mG and body rates in mrad/s, as ArduPilot scales
/// RAW_IMU and SCALED_IMU (accel x 1000 / g, gyro x 1000), saturated into i16.
pub(super) fn imu_fields(t: &VehicleTelemetry) -> ([i16; 3], [i16; 3]) {
    let sat = |x: f64| (finite(x)).round().clamp(-32767.0, 32767.0) as i16;
    let acc = t.imu.accel_g().map(|a| sat(a * 1000.0));
    let gyro = t.imu.gyro_radps.map(|w| sat(w * 1000.0));
    (acc, gyro)
}
