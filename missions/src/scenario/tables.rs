//! The scenario file's tables: faults, atmosphere, wind, the initial condition, the
//! integration, morph ramps, input offsets and the pass criteria.

use serde::{Deserialize, Serialize};

use super::*;

/// What fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// The elevator holds the deflection it has.
    ElevatorStuck,
    /// The elevator reaches only `fraction` of its travel.
    ElevatorLimited,
    /// The engine delivers at most `fraction` throttle (default 0: no thrust).
    ThrottleLoss,
    /// The morph actuator holds xi where it is.
    MorphJam,
    /// Every QP solve reports failure.
    SolverFailure,
    /// Gaussian noise on the measured states.
    SensorNoise,
    /// Every fault healed, noise off.
    Clear,
}

/// One scheduled fault.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// When it begins, s.
    pub at_s: f64,
    pub kind: FaultKind,
    /// `elevator_limited`: travel left (0..1); `throttle_loss`: the throttle left (0..1, default 0).
    pub fraction: Option<f64>,
    /// `sensor_noise`: standard deviations (0: exact).
    #[serde(default)]
    pub airspeed_mps: f64,
    #[serde(default)]
    pub alpha_deg: f64,
    #[serde(default)]
    pub theta_deg: f64,
    #[serde(default)]
    pub pitch_rate_dps: f64,
    #[serde(default)]
    pub altitude_m: f64,
}

impl FaultSpec {
    /// The noise levels, in the order airspeed, alpha, theta, pitch rate, altitude.
    pub fn noise(&self) -> [(&'static str, f64); 5] {
        [
            ("airspeed_mps", self.airspeed_mps),
            ("alpha_deg", self.alpha_deg),
            ("theta_deg", self.theta_deg),
            ("pitch_rate_dps", self.pitch_rate_dps),
            ("altitude_m", self.altitude_m),
        ]
    }

    /// Checks the values; returns the offending key (after `fault[n].`) and why.
    pub fn validate(&self, duration_s: f64) -> Result<(), (&'static str, String)> {
        if !(self.at_s.is_finite() && (0.0..=duration_s).contains(&self.at_s)) {
            return Err(("at_s", format!("must be finite and in [0, duration_s = {duration_s}] s")));
        }
        match (self.kind, self.fraction) {
            (FaultKind::ElevatorLimited, None) => return Err(("fraction", "is required for elevator_limited".into())),
            (FaultKind::ElevatorLimited | FaultKind::ThrottleLoss, Some(f)) if !(0.0..=1.0).contains(&f) => {
                return Err(("fraction", "must be in [0, 1]".into()));
            }
            (FaultKind::ElevatorLimited | FaultKind::ThrottleLoss, _) => {}
            (_, Some(_)) => return Err(("fraction", "only for elevator_limited and throttle_loss".into())),
            (_, None) => {}
        }
        for (key, v) in self.noise() {
            if !(v.is_finite() && v >= 0.0) {
                return Err((key, "must be finite and >= 0".into()));
            }
            if v != 0.0 && self.kind != FaultKind::SensorNoise {
                return Err((key, "only for sensor_noise".into()));
            }
        }
        Ok(())
    }
}

pub(super) fn default_controllers() -> Vec<String> {
    vec!["open-loop".into()]
}

/// The day's air: `[atmosphere] isa_offset_c`, the temperature offset from ISA, deg C
/// (a difference, so kelvin alike). Density, the speed of sound, the trims, the
/// envelope and the takeoff roll follow it; the pressure at each altitude stays ISA's.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Atmosphere {
    /// ISA temperature offset, deg C (ISA+20: 20).
    pub isa_offset_c: f64,
}

impl Atmosphere {
    /// The aircraft flying on this day.
    pub fn aircraft_on_the_day(&self, aircraft: &sim::Aircraft) -> sim::Aircraft {
        sim::Aircraft { isa_offset_k: self.isa_offset_c, ..aircraft.clone() }
    }
}

/// A steady wind, as a weather report gives it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// Wind speed, m/s.
    pub speed_mps: f64,
    /// Direction it blows from, deg clockwise from north.
    pub from_deg: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Altitude above mean sea level, m.
    pub altitude_m: f64,
    /// True airspeed, m/s.
    pub airspeed_mps: f64,
    /// Morphing ratio at t = 0.
    #[serde(default)]
    pub xi: f64,
    /// Flight-path angle of the initial trim, deg.
    #[serde(default)]
    pub flight_path_deg: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Integration {
    /// Plant integration step, s.
    #[serde(default = "default_step")]
    pub step_s: f64,
    /// Spacing of the rows of timeseries.csv, s.
    #[serde(default = "default_output_step")]
    pub output_step_s: f64,
}

impl Default for Integration {
    fn default() -> Self {
        Self { step_s: default_step(), output_step_s: default_output_step() }
    }
}

/// The xi command moves linearly from its value at `start_s` to `xi` at `end_s`
/// (a step when they are equal); the morph actuator's rate limit still applies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MorphRamp {
    pub start_s: f64,
    pub end_s: f64,
    pub xi: f64,
}

/// Open-loop offsets added to the actuator commands for start_s <= t < end_s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputOffset {
    pub start_s: f64,
    pub end_s: f64,
    #[serde(default)]
    pub elevator_deg: f64,
    #[serde(default)]
    pub throttle_pct: f64,
}

/// Bounds on each state's deviation, in user units; absent means unchecked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateBounds {
    pub airspeed_mps: Option<f64>,
    pub alpha_deg: Option<f64>,
    pub theta_deg: Option<f64>,
    pub pitch_rate_dps: Option<f64>,
    pub altitude_m: Option<f64>,
}

impl StateBounds {
    /// (key, bound) pairs in state order.
    pub fn entries(&self) -> [(&'static str, Option<f64>); 5] {
        [
            ("airspeed_mps", self.airspeed_mps),
            ("alpha_deg", self.alpha_deg),
            ("theta_deg", self.theta_deg),
            ("pitch_rate_dps", self.pitch_rate_dps),
            ("altitude_m", self.altitude_m),
        ]
    }
}

/// Agreement of the nonlinear plant and the LPV model flown open loop side by side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LpvAgreement {
    /// Judge the difference over t < until_s.
    pub until_s: f64,
    pub max_abs_diff: StateBounds,
}

/// One group of pass criteria.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassCriteria {
    /// Controllers these criteria judge; empty: all flown.
    #[serde(default)]
    pub controllers: Vec<String>,
    /// Judge only t >= after_s (e.g. to skip an initial transient).
    #[serde(default)]
    pub after_s: f64,
    /// Bounds on |x - x_ref| with x_ref the trim at the current xi.
    pub max_abs_dev: Option<StateBounds>,
    /// Every state inside the paper's state box at every output step.
    #[serde(default)]
    pub within_state_limits: bool,
    /// Most controller fallbacks allowed.
    pub max_fallbacks: Option<u64>,
    /// The run must finish without leaving the model's validity.
    #[serde(default = "yes")]
    pub completes: bool,
    pub lpv_agreement: Option<LpvAgreement>,
    /// Mission runs: every waypoint item reached, each within a distance and by a time.
    pub waypoints_reached: Option<WaypointsReached>,
    /// Altitude stays in [low, high] m AMSL.
    pub altitude_band_m: Option<[f64; 2]>,
    /// Airspeed stays in [low, high] m/s.
    pub airspeed_band_mps: Option<[f64; 2]>,
    /// Mission runs: no failsafe during the run, i.e. the autopilot declared
    /// neither the controller emergency (the switch to LQR), underspeed (the
    /// stall protection trading height for airspeed) nor an engine failure.
    #[serde(default)]
    pub no_failsafe: bool,
    /// Mission runs: the flight lands, its touchdown at most `within_m` from the
    /// point aimed at, and ends stopped on the runway, disarmed.
    pub landed: Option<Landed>,
}

/// A landing's touchdown within `within_m` of its aim point, and the flight
/// ending at rest on the runway with the motor disarmed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Landed {
    pub within_m: f64,
}

/// Every NAV_WAYPOINT of the mission reached (each time it comes up), at most
/// `within_m` from its point and `altitude_within_m` from its altitude when
/// reached, all by `by_s`; none refused.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsReached {
    pub within_m: f64,
    pub by_s: f64,
    #[serde(default = "default_altitude_within_m")]
    pub altitude_within_m: f64,
}

/// A waypoint is reached in three dimensions: within this of its altitude, m
/// (ArduPlane's waypoint acceptance is horizontal, and a leg may still be climbing).
pub const WAYPOINT_ALTITUDE_WITHIN_M: f64 = 50.0;

pub(super) fn default_altitude_within_m() -> f64 {
    WAYPOINT_ALTITUDE_WITHIN_M
}

pub(super) fn yes() -> bool {
    true
}
