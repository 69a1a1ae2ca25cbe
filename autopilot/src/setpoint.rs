//! Setpoints: what the pilot asks for (altitude, airspeed) turned into a
//! reference the controllers can follow. The reference moves toward its
//! target along a feasible path: vertical speed and airspeed change are rate
//! limited, and both rates themselves change smoothly (bounded vertical and
//! longitudinal acceleration), so the trim the controller regulates to, taken
//! at the reference's airspeed, altitude, xi and flight-path angle, always exists.
//!
//! When the thrust asked for is not there, the reference follows a given
//! flight path instead ([`Setpoints::fly_path`], [`crate::pilot::protection::energy`]): it moves at
//! that path's vertical speed and airspeed, its altitude kept near the
//! aircraft's; the targets are kept for when the thrust is back ([`Setpoints::end_path`]).
//!
//! Targets are checked against the envelope before they are accepted: an
//! airspeed below the stall margin at the most restrictive xi in play (the
//! current one and the commanded one), above the airspeed limit, or an
//! altitude below the ground (the home field) or above the aircraft's absolute
//! ceiling is refused with the reason.

use serde::{Deserialize, Serialize};
use sim::atmosphere::{CEILING_M, FLOOR_M};
use sim::envelope;
use sim::{Aircraft, Trim, TrimError};
use thiserror::Error;

/// Limits and rates of the reference. Units in the names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SetpointSettings {
    /// Lowest altitude target accepted, m AMSL: the ground (the home field; the
    /// atmosphere model's floor by default).
    pub altitude_min_m: f64,
    /// Highest altitude target accepted, m AMSL: the aircraft's absolute ceiling
    /// (the atmosphere model's top by default).
    pub altitude_max_m: f64,
    /// Lowest airspeed target accepted, m/s, whatever the stall speed.
    pub airspeed_min_mps: f64,
    /// Highest airspeed target accepted, m/s (the paper's state box: 60 m/s).
    pub airspeed_max_mps: f64,
    /// Airspeed targets must be at least this multiple of the stall speed.
    pub stall_margin: f64,
    /// Highest climb rate of the reference, m/s.
    pub climb_rate_max_mps: f64,
    /// Highest descent rate of the reference, m/s.
    pub descent_rate_max_mps: f64,
    /// Highest rate of change of the reference airspeed, m/s^2 (its own rate
    /// of change is limited to half this per second).
    pub acceleration_max_mps2: f64,
    /// Highest rate of change of the reference's vertical speed, m/s^2.
    pub vertical_acceleration_max_mps2: f64,
    /// Time constant of the approach to a target, s (rate = error / time constant, then limited).
    pub approach_time_constant_s: f64,
}

impl Default for SetpointSettings {
    fn default() -> Self {
        Self {
            altitude_min_m: FLOOR_M,
            altitude_max_m: CEILING_M,
            airspeed_min_mps: 25.0,
            airspeed_max_mps: 60.0,
            // The paper's own operating point (40 m/s, 5000 m, xi = 0) is at
            // 1.036 x stall: a larger default would refuse the paper's flight.
            stall_margin: 1.02,
            climb_rate_max_mps: 2.5,
            descent_rate_max_mps: 2.5,
            acceleration_max_mps2: 0.3,
            vertical_acceleration_max_mps2: 0.3,
            approach_time_constant_s: 8.0,
        }
    }
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum SetpointError {
    #[error("{name} = {value} is not a finite number")]
    NotFinite { name: &'static str, value: f64 },
    #[error("altitude {altitude_m:.0} m is below the ground (the home field, {floor_m:.0} m)")]
    BelowGround { altitude_m: f64, floor_m: f64 },
    #[error("altitude {altitude_m:.0} m is above the aircraft's absolute ceiling ({ceiling_m:.0} m)")]
    AboveCeiling { altitude_m: f64, ceiling_m: f64 },
    #[error("airspeed {airspeed_mps:.1} m/s below {min_mps:.1} m/s ({margin} x stall at xi = {xi:.2}, {altitude_m:.0} m)")]
    BelowStallMargin { airspeed_mps: f64, min_mps: f64, margin: f64, xi: f64, altitude_m: f64 },
    #[error("airspeed {airspeed_mps:.1} m/s below the limit {min_mps:.1} m/s")]
    BelowAirspeedLimit { airspeed_mps: f64, min_mps: f64 },
    #[error("airspeed {airspeed_mps:.1} m/s above the limit {max_mps:.1} m/s")]
    AboveAirspeedLimit { airspeed_mps: f64, max_mps: f64 },
    #[error("no steady flight at {altitude_m:.0} m, {airspeed_mps:.1} m/s, xi = {xi:.2}: {source}")]
    NoTrim { altitude_m: f64, airspeed_mps: f64, xi: f64, source: TrimError },
    #[error("setpoint setting `{0}` is invalid")]
    Settings(&'static str),
}

impl SetpointSettings {
    pub fn validate(&self) -> Result<(), SetpointError> {
        let positive = |name, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(SetpointError::Settings(name)) };
        positive("climb_rate_max_mps", self.climb_rate_max_mps)?;
        positive("descent_rate_max_mps", self.descent_rate_max_mps)?;
        positive("acceleration_max_mps2", self.acceleration_max_mps2)?;
        positive("vertical_acceleration_max_mps2", self.vertical_acceleration_max_mps2)?;
        positive("approach_time_constant_s", self.approach_time_constant_s)?;
        positive("airspeed_max_mps", self.airspeed_max_mps)?;
        if !(self.airspeed_min_mps.is_finite() && self.airspeed_min_mps >= 0.0 && self.airspeed_min_mps < self.airspeed_max_mps) {
            return Err(SetpointError::Settings("airspeed_min_mps"));
        }
        if !(self.stall_margin.is_finite() && self.stall_margin >= 1.0) {
            return Err(SetpointError::Settings("stall_margin"));
        }
        if !(self.altitude_min_m.is_finite()
            && self.altitude_max_m.is_finite()
            && FLOOR_M <= self.altitude_min_m
            && self.altitude_min_m < self.altitude_max_m
            && self.altitude_max_m <= CEILING_M)
        {
            return Err(SetpointError::Settings("altitude_max_m"));
        }
        Ok(())
    }

    /// Whether an altitude target lies between the ground and the ceiling.
    pub fn check_altitude(&self, altitude_m: f64) -> Result<(), SetpointError> {
        if !altitude_m.is_finite() {
            return Err(SetpointError::NotFinite { name: "altitude", value: altitude_m });
        }
        if altitude_m < self.altitude_min_m {
            return Err(SetpointError::BelowGround { altitude_m, floor_m: self.altitude_min_m });
        }
        if altitude_m > self.altitude_max_m {
            return Err(SetpointError::AboveCeiling { altitude_m, ceiling_m: self.altitude_max_m });
        }
        Ok(())
    }
}

/// The moving reference: where the aircraft should be now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferencePoint {
    /// m AMSL.
    pub altitude: f64,
    /// m/s.
    pub airspeed: f64,
    /// Vertical speed of the reference, m/s.
    pub climb_rate: f64,
}

#[derive(Clone, Debug)]
pub struct Setpoints {
    settings: SetpointSettings,
    target_altitude: f64,
    target_airspeed: f64,
    now: ReferencePoint,
    /// Rate of change of the reference airspeed, m/s^2.
    acceleration: f64,
    /// A flight path imposed by the thrust there is (None: toward the targets).
    path: Option<ImposedPath>,
}

/// The reference's path when the targets cannot be flown.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ImposedPath {
    airspeed: f64,
    climb_rate: f64,
    /// Altitude bounds of the reference, m AMSL (around the aircraft's altitude).
    altitude_lo: f64,
    altitude_hi: f64,
}

/// Moves `v` toward `target` by at most `max_step`.
fn slew(v: f64, target: f64, max_step: f64) -> f64 {
    v + (target - v).clamp(-max_step, max_step)
}

impl Setpoints {
    /// Starts holding (altitude m, airspeed m/s).
    pub fn new(settings: SetpointSettings, altitude: f64, airspeed: f64) -> Result<Self, SetpointError> {
        settings.validate()?;
        Ok(Self {
            settings,
            target_altitude: altitude,
            target_airspeed: airspeed,
            now: ReferencePoint { altitude, airspeed, climb_rate: 0.0 },
            acceleration: 0.0,
            path: None,
        })
    }

    pub fn settings(&self) -> &SetpointSettings {
        &self.settings
    }

    /// Replaces the settings (a parameter write); targets are kept.
    pub fn set_settings(&mut self, settings: SetpointSettings) -> Result<(), SetpointError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    pub fn target_altitude(&self) -> f64 {
        self.target_altitude
    }

    pub fn target_airspeed(&self) -> f64 {
        self.target_airspeed
    }

    pub fn reference(&self) -> ReferencePoint {
        self.now
    }

    /// Checks that steady flight at `airspeed` and `altitude` is inside the
    /// envelope for every xi in [xi_lo, xi_hi] (the stall speed falls with xi,
    /// so the smallest xi is the binding one).
    pub fn check(&self, aircraft: &Aircraft, altitude: f64, airspeed: f64, xi_lo: f64, xi_hi: f64) -> Result<(), SetpointError> {
        let s = &self.settings;
        s.check_altitude(altitude)?;
        if !airspeed.is_finite() {
            return Err(SetpointError::NotFinite { name: "airspeed", value: airspeed });
        }
        if airspeed < s.airspeed_min_mps {
            return Err(SetpointError::BelowAirspeedLimit { airspeed_mps: airspeed, min_mps: s.airspeed_min_mps });
        }
        if airspeed > s.airspeed_max_mps {
            return Err(SetpointError::AboveAirspeedLimit { airspeed_mps: airspeed, max_mps: s.airspeed_max_mps });
        }
        let xis = [xi_lo.clamp(0.0, 1.0), xi_hi.clamp(0.0, 1.0)];
        let distinct = if xis[0] == xis[1] { 1 } else { 2 };
        for &xi in &xis[..distinct] {
            // Two trims decide (the airspeed, and the airspeed over the margin); the
            // range's search runs only to say why a target is refused.
            let Err(at_target) = envelope::spans(aircraft, altitude, xi, 0.0, airspeed / s.stall_margin, airspeed) else {
                continue;
            };
            let no_trim = |source| SetpointError::NoTrim { altitude_m: altitude, airspeed_mps: airspeed, xi, source };
            let range = envelope::speed_range(aircraft, altitude, xi, 0.0).map_err(no_trim)?;
            let min = s.stall_margin * range.min_airspeed;
            if airspeed < min {
                return Err(SetpointError::BelowStallMargin {
                    airspeed_mps: airspeed,
                    min_mps: min,
                    margin: s.stall_margin,
                    xi,
                    altitude_m: altitude,
                });
            }
            if airspeed > range.max_airspeed {
                return Err(SetpointError::AboveAirspeedLimit { airspeed_mps: airspeed, max_mps: range.max_airspeed });
            }
            // Within the search's 1 mm/s of an edge: the trim that failed says why.
            return Err(no_trim(at_target));
        }
        Ok(())
    }

    /// New altitude target (m AMSL), checked at the current airspeed target.
    pub fn set_altitude(&mut self, aircraft: &Aircraft, altitude: f64, xi: f64, xi_command: f64) -> Result<(), SetpointError> {
        self.check(aircraft, altitude, self.target_airspeed, xi.min(xi_command), xi.max(xi_command))?;
        self.target_altitude = altitude;
        Ok(())
    }

    /// New airspeed target (m/s), checked at the altitude target.
    pub fn set_airspeed(&mut self, aircraft: &Aircraft, airspeed: f64, xi: f64, xi_command: f64) -> Result<(), SetpointError> {
        self.check(aircraft, self.target_altitude, airspeed, xi.min(xi_command), xi.max(xi_command))?;
        self.target_airspeed = airspeed;
        Ok(())
    }

    /// Whether a morph to `xi_command` keeps the current targets flyable.
    pub fn check_morph(&self, aircraft: &Aircraft, xi: f64, xi_command: f64) -> Result<(), SetpointError> {
        self.check(aircraft, self.target_altitude, self.target_airspeed, xi.min(xi_command), xi.max(xi_command))
    }

    /// The reference flies `airspeed` (m/s) at `climb_rate` (m/s) from now on,
    /// its altitude kept (from now) within `band_m` of `aircraft_altitude`, until
    /// [`Setpoints::end_path`]; the targets are kept.
    pub fn fly_path(&mut self, airspeed: f64, climb_rate: f64, aircraft_altitude: f64, band_m: f64) {
        if !(airspeed.is_finite() && climb_rate.is_finite() && aircraft_altitude.is_finite()) {
            return;
        }
        let (altitude_lo, altitude_hi) = (aircraft_altitude - band_m, aircraft_altitude + band_m);
        self.path = Some(ImposedPath { airspeed, climb_rate, altitude_lo, altitude_hi });
        self.now.altitude = self.now.altitude.clamp(altitude_lo, altitude_hi);
    }

    /// Back to the targets, from where the reference is now (its vertical speed
    /// and airspeed then change at their limited rates).
    pub fn end_path(&mut self) {
        self.path = None;
    }

    /// Starts the reference from a state the controller did not fly (the end of a
    /// takeoff's climb-out): there, holding it, until new targets are set.
    pub fn restart_at(&mut self, altitude: f64, airspeed: f64, climb_rate: f64) {
        self.now = ReferencePoint { altitude, airspeed, climb_rate };
        self.target_altitude = altitude;
        self.target_airspeed = airspeed;
        self.acceleration = 0.0;
        self.path = None;
    }

    /// Whether the reference follows an imposed path.
    pub fn on_path(&self) -> bool {
        self.path.is_some()
    }

    /// Advances the reference by `dt` s toward the targets.
    pub fn step(&mut self, dt: f64) -> ReferencePoint {
        if let Some(p) = self.path {
            self.now.climb_rate = p.climb_rate;
            self.now.altitude = (self.now.altitude + p.climb_rate * dt).clamp(p.altitude_lo, p.altitude_hi);
            self.now.airspeed = p.airspeed;
            self.acceleration = 0.0;
            return self.now;
        }
        let s = &self.settings;
        let tau = s.approach_time_constant_s;
        // Vertical: desired climb rate from the altitude error, limited, with
        // limited vertical acceleration; the braking distance v^2 / (2 a)
        // keeps the reference from overshooting its target.
        let err_h = self.target_altitude - self.now.altitude;
        let braking = (2.0 * s.vertical_acceleration_max_mps2 * err_h.abs()).sqrt() * err_h.signum();
        let wanted = (err_h / tau).clamp(-s.descent_rate_max_mps, s.climb_rate_max_mps);
        let wanted = if wanted.abs() > braking.abs() { braking } else { wanted };
        self.now.climb_rate = slew(self.now.climb_rate, wanted, s.vertical_acceleration_max_mps2 * dt);
        self.now.altitude += self.now.climb_rate * dt;
        // Longitudinal likewise; the acceleration itself changes at most at
        // `jerk`, and the same braking rule applies to it.
        let jerk = s.acceleration_max_mps2 / 2.0;
        let err_v = self.target_airspeed - self.now.airspeed;
        let braking = (2.0 * jerk * err_v.abs()).sqrt() * err_v.signum();
        let wanted = (err_v / tau).clamp(-s.acceleration_max_mps2, s.acceleration_max_mps2);
        let wanted = if wanted.abs() > braking.abs() { braking } else { wanted };
        self.acceleration = slew(self.acceleration, wanted, jerk * dt);
        self.now.airspeed += self.acceleration * dt;
        self.now
    }

    /// The trim the controller regulates to at shape xi and bank (rad): steady
    /// flight at the reference airspeed and altitude on the reference's flight
    /// path, in the coordinated turn the bank makes (wings level at 0), so the
    /// controller is asked for the turn's load factor rather than left to sag.
    pub fn trim(&self, aircraft: &Aircraft, xi: f64, bank: f64) -> Result<Trim, TrimError> {
        let gamma = (self.now.climb_rate / self.now.airspeed).clamp(-0.3, 0.3).asin();
        sim::trim_in_turn(aircraft, self.now.airspeed, self.now.altitude, xi, gamma, bank)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(sp: &mut Setpoints, seconds: f64) -> (f64, f64) {
        let (mut max_climb, mut max_acc) = (0.0f64, 0.0f64);
        let mut last = sp.reference();
        for _ in 0..(seconds / 0.01) as usize {
            let r = sp.step(0.01);
            max_climb = max_climb.max(r.climb_rate.abs());
            max_acc = max_acc.max(((r.airspeed - last.airspeed) / 0.01).abs());
            last = r;
        }
        (max_climb, max_acc)
    }

    #[test]
    fn reference_reaches_targets_within_rate_limits_without_overshoot() {
        let a = Aircraft::default_aircraft();
        let mut sp = Setpoints::new(SetpointSettings::default(), 5000.0, 40.0).unwrap();
        sp.set_airspeed(&a, 45.0, 0.0, 0.0).unwrap();
        sp.set_altitude(&a, 5200.0, 0.0, 0.0).unwrap();
        let mut peak_h = 0.0f64;
        let mut peak_v = 0.0f64;
        let (mut max_climb, mut max_acc) = (0.0f64, 0.0f64);
        for _ in 0..200 {
            let (c, acc) = run(&mut sp, 1.0);
            max_climb = max_climb.max(c);
            max_acc = max_acc.max(acc);
            peak_h = peak_h.max(sp.reference().altitude);
            peak_v = peak_v.max(sp.reference().airspeed);
        }
        let r = sp.reference();
        assert!((r.altitude - 5200.0).abs() < 0.05 && (r.airspeed - 45.0).abs() < 0.01, "{r:?}");
        assert!(peak_h < 5200.0 + 0.5 && peak_v < 45.0 + 0.05, "no overshoot: {peak_h} {peak_v}");
        assert!(max_climb <= 2.5 + 1e-9 && max_acc <= 0.3 + 1e-6, "{max_climb} {max_acc}");
        assert!(sp.trim(&a, 0.0, 0.0).is_ok());
        // In a 30 deg turn the reference asks for the load factor: more alpha.
        assert!(sp.trim(&a, 0.0, 0.5).unwrap().state.alpha > sp.trim(&a, 0.0, 0.0).unwrap().state.alpha + 0.01);
    }

    #[test]
    fn envelope_refusals_name_the_limit_and_keep_the_target() {
        let a = Aircraft::default_aircraft();
        let mut sp = Setpoints::new(SetpointSettings::default(), 5000.0, 45.0).unwrap();
        let e = sp.set_airspeed(&a, 35.0, 0.0, 0.0).unwrap_err();
        assert!(matches!(e, SetpointError::BelowStallMargin { .. }), "{e}");
        assert_eq!(sp.target_airspeed(), 45.0);
        // The long wing flies 35 m/s; the short one does not: a morph in play blocks it.
        assert!(sp.set_airspeed(&a, 35.0, 1.0, 1.0).is_ok());
        assert!(sp.check_morph(&a, 1.0, 0.0).is_err());
        assert!(matches!(sp.set_altitude(&a, CEILING_M + 1.0, 1.0, 1.0), Err(SetpointError::AboveCeiling { .. })));
        // A runway 3 m above sea level is the ground: targets just above it are the
        // aircraft's (no invented floor), below it are not.
        let field = SetpointSettings { altitude_min_m: 3.0, ..SetpointSettings::default() };
        let mut low = Setpoints::new(field, 50.0, 45.0).unwrap();
        assert!(low.set_altitude(&a, 53.0, 1.0, 1.0).is_ok());
        assert!(matches!(low.set_altitude(&a, 2.0, 1.0, 1.0), Err(SetpointError::BelowGround { .. })));
        assert!(matches!(sp.set_altitude(&a, f64::NAN, 1.0, 1.0), Err(SetpointError::NotFinite { .. })));
        assert!(matches!(sp.set_airspeed(&a, 70.0, 1.0, 1.0), Err(SetpointError::AboveAirspeedLimit { .. })));
        assert_eq!(sp.target_altitude(), 5000.0);
    }

    /// The two trims accept what the speed range accepts (away from its 1 mm/s
    /// tolerance), and a refusal still names the range's limit.
    #[test]
    fn checks_agree_with_the_speed_range() {
        let a = Aircraft::default_aircraft();
        let sp = Setpoints::new(SetpointSettings::default(), 5000.0, 45.0).unwrap();
        let margin = sp.settings().stall_margin;
        for (altitude, xi_lo, xi_hi) in [(5000.0, 0.0, 0.0), (5000.0, 0.3, 1.0), (7500.0, 1.0, 1.0)] {
            let ranges = [xi_lo, xi_hi].map(|xi| envelope::speed_range(&a, altitude, xi, 0.0).unwrap());
            let mut v = 25.0;
            while v <= 60.0 {
                let near_edge =
                    ranges.iter().any(|r| (v - margin * r.min_airspeed).abs() < 0.01 || (v - r.max_airspeed).abs() < 0.01);
                let inside = ranges.iter().all(|r| v >= margin * r.min_airspeed && v <= r.max_airspeed);
                let checked = sp.check(&a, altitude, v, xi_lo, xi_hi);
                if !near_edge {
                    assert_eq!(checked.is_ok(), inside, "{v} m/s at {altitude} m, xi {xi_lo}..{xi_hi}: {checked:?}");
                }
                if let Err(SetpointError::BelowStallMargin { min_mps, xi, .. }) = checked {
                    let r = if xi == xi_lo { ranges[0] } else { ranges[1] };
                    assert_eq!(min_mps, margin * r.min_airspeed);
                }
                v += 0.25;
            }
        }
    }
}
