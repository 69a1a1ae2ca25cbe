//! International Standard Atmosphere (ISO 2533 / ICAO Doc 7488), from 500 m
//! below sea level to 32 km: the troposphere (lapse rate -6.5 K/km up to 11 km,
//! the same law below sea level, as ISO 2533 tabulates it down to -2 km), the
//! isothermal lower stratosphere (216.65 K from 11 km to 20 km) and the layer above
//! it warming at +1 K/km to 32 km (the electric motor does not lapse, so the long
//! wing's ceiling lies above 20 km).

use thiserror::Error;

/// Sea-level pressure, Pa.
pub const P0: f64 = 101_325.0;
/// Sea-level temperature, K.
pub const T0: f64 = 288.15;
/// Standard gravity, m/s^2.
pub const G0: f64 = 9.806_65;
/// Specific gas constant of dry air, J/(kg K).
pub const R_AIR: f64 = 287.052_87;
/// Ratio of specific heats of air.
pub const GAMMA_AIR: f64 = 1.4;
/// Tropospheric temperature lapse rate, K/m.
pub const LAPSE_RATE: f64 = 0.0065;
/// Tropopause altitude, m.
pub const TROPOPAUSE_M: f64 = 11_000.0;
/// Top of the isothermal layer, m.
pub const STRATOPAUSE_LOW_M: f64 = 20_000.0;
/// Temperature rise above the isothermal layer, K/m (ISO 2533, 20-32 km).
pub const UPPER_LAPSE_RATE: f64 = -0.001;
/// Highest altitude this model covers, m.
pub const CEILING_M: f64 = 32_000.0;
/// Lowest altitude this model covers, m: below the lowest land on earth (the Dead
/// Sea shore, about -430 m), so that every airfield lies inside. The plant, the trim,
/// the LPV model and the controllers are valid from here up.
pub const FLOOR_M: f64 = -500.0;

/// Air properties at one geopotential altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    /// Density, kg/m^3.
    pub density: f64,
    /// Static pressure, Pa.
    pub pressure: f64,
    /// Static temperature, K.
    pub temperature: f64,
    /// Speed of sound, m/s.
    pub speed_of_sound: f64,
}

#[derive(Debug, Error, Clone, Copy, PartialEq)]
pub enum AtmosphereError {
    #[error("altitude {altitude_m} m is outside the ISA model's range {FLOOR_M}..{CEILING_M} m")]
    OutOfRange { altitude_m: f64 },
    #[error("ISA offset {isa_offset_k} K is outside -{ISA_OFFSET_ABS_MAX_K}..{ISA_OFFSET_ABS_MAX_K} K")]
    OffsetOutOfRange { isa_offset_k: f64 },
}

/// Largest ISA temperature offset the model takes, K (hottest and coldest days on record
/// lie within +-50 K of ISA at the ground).
pub const ISA_OFFSET_ABS_MAX_K: f64 = 60.0;

/// ISA air at `altitude_m` (geopotential, m).
pub fn isa(altitude_m: f64) -> Result<Air, AtmosphereError> {
    isa_offset(altitude_m, 0.0)
}

/// Air at `altitude_m` on a day `isa_offset_k` warmer than ISA (colder if negative): the
/// pressure is ISA's at that altitude (the altitude is the pressure altitude, as
/// aircraft performance charts take it), the temperature ISA's plus the offset, and
/// density p / (R T) and the speed of sound sqrt(gamma R T) follow.
pub fn isa_offset(altitude_m: f64, isa_offset_k: f64) -> Result<Air, AtmosphereError> {
    if !(FLOOR_M..=CEILING_M).contains(&altitude_m) {
        return Err(AtmosphereError::OutOfRange { altitude_m });
    }
    if !(-ISA_OFFSET_ABS_MAX_K..=ISA_OFFSET_ABS_MAX_K).contains(&isa_offset_k) {
        return Err(AtmosphereError::OffsetOutOfRange { isa_offset_k });
    }
    let exponent = G0 / (R_AIR * LAPSE_RATE);
    let t11 = T0 - LAPSE_RATE * TROPOPAUSE_M;
    let p11 = P0 * (t11 / T0).powf(exponent);
    let isothermal = |h: f64| p11 * (-G0 * (h - TROPOPAUSE_M) / (R_AIR * t11)).exp();
    let (temperature, pressure) = if altitude_m <= TROPOPAUSE_M {
        let t = T0 - LAPSE_RATE * altitude_m;
        (t, P0 * (t / T0).powf(exponent))
    } else if altitude_m <= STRATOPAUSE_LOW_M {
        (t11, isothermal(altitude_m))
    } else {
        let t = t11 - UPPER_LAPSE_RATE * (altitude_m - STRATOPAUSE_LOW_M);
        (t, isothermal(STRATOPAUSE_LOW_M) * (t / t11).powf(G0 / (R_AIR * UPPER_LAPSE_RATE)))
    };
    let temperature = temperature + isa_offset_k;
    Ok(Air {
        density: pressure / (R_AIR * temperature),
        pressure,
        temperature,
        speed_of_sound: (GAMMA_AIR * R_AIR * temperature).sqrt(),
    })
}

/// ISA sea-level density, kg/m^3.
pub fn sea_level_density() -> f64 {
    P0 / (R_AIR * T0)
}

/// Equivalent airspeed, m/s: the true airspeed scaled to the sea-level density
/// with the same dynamic pressure, V_E = V sqrt(rho / rho_0). Structural speed
/// limits are stated in it. NaN outside the atmosphere's range.
pub fn equivalent_airspeed(true_airspeed_mps: f64, altitude_m: f64) -> f64 {
    isa(altitude_m).map_or(f64::NAN, |air| equivalent_airspeed_in(true_airspeed_mps, air.density))
}

/// Equivalent airspeed in air of `density_kgpm3` (the day's, whatever its
/// temperature), m/s: V_E = V sqrt(rho / rho_0).
pub fn equivalent_airspeed_in(true_airspeed_mps: f64, density_kgpm3: f64) -> f64 {
    true_airspeed_mps * (density_kgpm3 / sea_level_density()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values from the ISA table (ICAO Doc 7488), to the table's printed precision.
    #[test]
    fn matches_standard_table() {
        // (altitude m, density kg/m^3, pressure Pa, temperature K, speed of sound m/s)
        let table = [
            (-500.0, 1.2849, 107_478.0, 291.40, 342.21),
            (0.0, 1.2250, 101_325.0, 288.15, 340.29),
            (1000.0, 1.1117, 89_875.0, 281.65, 336.43),
            (5000.0, 0.7361, 54_020.0, 255.65, 320.53),
            (11_000.0, 0.3639, 22_632.0, 216.65, 295.07),
            (20_000.0, 0.0880, 5_474.9, 216.65, 295.07),
            (25_000.0, 0.039_47, 2_511.0, 221.65, 298.46),
            (32_000.0, 0.013_22, 868.02, 228.65, 303.13),
        ];
        for (h, rho, p, t, a) in table {
            let air = isa(h).unwrap();
            assert!((air.density - rho).abs() < 6e-4, "rho at {h}: {}", air.density);
            assert!((air.pressure - p).abs() / p < 5e-4, "p at {h}: {}", air.pressure);
            assert!((air.temperature - t).abs() < 0.01, "T at {h}");
            assert!((air.speed_of_sound - a).abs() < 0.05, "a at {h}: {}", air.speed_of_sound);
        }
        let air = isa(5000.0).unwrap();
        assert!((air.density - 0.7361).abs() < 1e-4);
        assert!((air.speed_of_sound - 320.5).abs() < 0.05);
    }

    /// ISA+20 at 1500 m: the pressure is ISA's, the temperature 20 K higher, so the
    /// density falls by T_isa / (T_isa + 20) and the speed of sound rises by its root.
    #[test]
    fn a_hot_day_thins_the_air_at_the_same_pressure() {
        let std = isa(1500.0).unwrap();
        let hot = isa_offset(1500.0, 20.0).unwrap();
        assert_eq!(hot.pressure, std.pressure);
        assert!((hot.temperature - (278.4 + 20.0)).abs() < 0.01, "{}", hot.temperature);
        assert!((hot.density / std.density - 278.4 / 298.4).abs() < 1e-4, "{}", hot.density);
        assert!((hot.speed_of_sound / std.speed_of_sound - (298.4f64 / 278.4).sqrt()).abs() < 1e-4);
        assert!(isa_offset(0.0, 61.0).is_err() && isa_offset(0.0, f64::NAN).is_err());
    }

    #[test]
    fn rejects_outside_range() {
        assert!(isa(FLOOR_M).is_ok());
        assert!(isa(FLOOR_M - 1.0).is_err());
        assert!(isa(CEILING_M + 1.0).is_err());
        assert!(isa(f64::NAN).is_err());
    }
}
