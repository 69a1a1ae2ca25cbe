//! The scenario file: initial condition, morph schedule, open-loop input
//! offsets, disturbances, controller choice and pass criteria. TOML, parsed
//! with serde and validated; every error names the offending key.
//!
//! ```toml
//! name = "model-check"
//! duration_s = 70.0
//! controllers = ["open-loop"]
//! [initial]
//! altitude_m = 5000.0
//! airspeed_mps = 40.0
//! xi = 0.0
//! [[morph]]                # xi command ramps linearly to `xi` over [start_s, end_s]
//! start_s = 10.0
//! end_s = 40.0
//! xi = 1.0
//! [[input_offset]]         # added to the controller's (or trim) command
//! start_s = 20.0
//! end_s = 25.0
//! elevator_deg = 1.0
//! [[disturbance]]          # see sim::disturbance
//! kind = "periodic"
//! period_s = 6.283185307179586
//! lift_n = 50.0
//! [[pass]]                 # criteria; `controllers` limits which runs they judge
//! max_abs_dev = { airspeed_mps = 0.5, altitude_m = 1.0 }
//! ```
//!
//! Faults are scheduled with `[[fault]]` (applied at `at_s` in headless
//! flights, as the SIM_FLT_* parameters of a served vehicle would be set):
//!
//! ```toml
//! [[fault]]
//! at_s = 20.0
//! kind = "elevator_limited"  # elevator_stuck, elevator_limited, throttle_loss,
//! fraction = 0.25            # morph_jam, solver_failure, sensor_noise, clear
//! [[fault]]
//! at_s = 30.0
//! kind = "sensor_noise"      # standard deviations, user units
//! airspeed_mps = 0.5
//! altitude_m = 2.0
//! ```
//! `fraction` is the travel left to a limited elevator, or the throttle a
//! `throttle_loss` leaves (0, the default: no thrust at all); `clear` heals everything.
//!
//! `[params]` sets autopilot parameters by their names for the flight, as a
//! ground station would before take-off (names and ranges are the vehicle's
//! parameter table's to check; here only that the values are finite):
//!
//! ```toml
//! [params]
//! STALL_PREVENTION = 0
//! ```
//!
//! `MORPH_MODE = 1` there has the autopilot choose the span (its automatic schedule):
//! a scenario without a mission is then flown by the autopilot in CRUISE at the
//! initial condition, and `[[morph]]` ramps are refused.
//!
//! `mission_file = "circuit.plan"` (a top-level key, relative to the scenario's
//! directory) loads a QGroundControl `.plan` or `QGC WPL 110` mission into
//! [`Scenario::mission`]. [`Scenario::from_file`] also takes a mission file
//! itself and wraps it in [`Scenario::from_mission`]'s default scenario.

//! A scenario with a mission is flown in AUTO by the autopilot (guidance,
//! mission executor and the controller in the loop) from home (47.397742 N,
//! 8.545594 E, heading north) instead of by the bare controller:
//!
//! ```toml
//! [[mission_item]]         # a missions::MissionCommand; `kind` names the item
//! kind = "waypoint"
//! lat_deg = 47.4247
//! lon_deg = 8.545594
//! altitude_m = 5000.0
//! acceptance_radius_m = 100.0
//! [[pass]]
//! waypoints_reached = { within_m = 150.0, by_s = 600.0 }
//! landed = { within_m = 300.0 }      # touchdown near the aim point, then stopped and disarmed
//! altitude_band_m = [4995.0, 5005.0]
//! no_failsafe = true
//! airspeed_band_mps = [38.0, 47.0]
//! ```
//! `mission_file` names a mission file instead (read by the mission-file
//! parsers; inline items and a file exclude each other).

use serde::{Deserialize, Serialize};
use sim::atmosphere::{CEILING_M, FLOOR_M};
use sim::disturbance::DisturbanceSpec;
use std::path::{Path, PathBuf};

use crate::mission::{Mission, MissionCommand, MissionLimits};
use thiserror::Error;

use crate::file::{looks_like_mission, MissionFile, MissionFileError, DEFAULT_CRUISE_MPS};

mod read;
mod start;
mod tables;
#[cfg(test)]
mod tests;

pub use read::*;
pub use start::*;
pub use tables::*;

#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error("cannot read scenario {path}: {source}")]
    Io { path: String, source: std::io::Error },
    #[error("scenario {path}: {message}")]
    Parse { path: String, message: String },
    #[error("scenario {path}: `{key}` {reason}")]
    Invalid { path: String, key: String, reason: String },
    #[error(transparent)]
    Mission(#[from] MissionFileError),
}

/// Length of the default scenario around a bare mission file, s.
pub const MISSION_DURATION_S: f64 = 1800.0;

/// Most integration steps a flight may take (duration_s / integration.step_s): one
/// day at the default step. A flight's memory does not grow with its steps; this
/// bounds its run time.
pub const MAX_INTEGRATION_STEPS: f64 = 8_640_000.0;

fn default_step() -> f64 {
    0.01
}
fn default_output_step() -> f64 {
    0.1
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Flight length, s.
    pub duration_s: f64,
    /// Seed of every random process in the run (gusts).
    #[serde(default)]
    pub seed: u64,
    /// Controllers flown when the command line names none ("mpc", "rmpc", "tube", "lqr", "open-loop").
    #[serde(default = "default_controllers")]
    pub controllers: Vec<String>,
    pub initial: Initial,
    #[serde(default)]
    pub integration: Integration,
    #[serde(default)]
    pub morph: Vec<MorphRamp>,
    #[serde(default)]
    pub input_offset: Vec<InputOffset>,
    #[serde(default)]
    pub disturbance: Vec<DisturbanceSpec>,
    /// Overrides of the controller settings (keys of autopilot's ControllerSettings).
    #[serde(default)]
    pub controller: toml::Table,
    #[serde(default)]
    pub pass: Vec<PassCriteria>,
    /// Faults injected during the flight, in time order (see the module docs).
    #[serde(default)]
    pub fault: Vec<FaultSpec>,
    /// Vehicle parameters set at the start of the flight, by name (see the module docs).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub params: std::collections::BTreeMap<String, f64>,
    /// A steady wind for mission flights: the air mass drifts over the ground and
    /// the guidance, which sees the ground position, has to correct for it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<Wind>,
    /// The day's air (`[atmosphere]`): ISA unless given.
    #[serde(default)]
    pub atmosphere: Atmosphere,
    /// An inline mission, flown in AUTO (see the module docs).
    #[serde(default)]
    pub mission_item: Vec<MissionCommand>,
    /// Mission file (`.plan` or `QGC WPL 110`), relative to the scenario's directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mission_file: Option<PathBuf>,
    /// The mission read from `mission_file` (not a key of the file).
    #[serde(skip)]
    pub mission: Option<MissionFile>,
    /// Always-on criteria this scenario waives, each with the reason
    /// (`[waive] no_stall = "built to show a stall"`).
    #[serde(default)]
    pub waive: std::collections::BTreeMap<String, String>,
    /// Home, ArduPilot SITL's `LAT,LON,ALT_M,HEADING_DEG` (the runway for a ground
    /// start; over the mission file's planned home).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home: Option<HomeLocation>,
    /// `air` (the initial condition, armed) or `ground` (on the runway at home, disarmed).
    #[serde(default)]
    pub start: Start,
    /// The runway (`[runway] length_m`, `width_m`, `alignment_limit_deg`): from home
    /// along its heading; the runway criteria judge the wheels against it.
    #[serde(default)]
    pub runway: sim::runway::RunwaySize,
}

/// The criteria every flight is judged by, whatever its `[[pass]]` tables ask:
/// the aircraft never stalled, never departed (lost pitch control), never flew
/// past its never-exceed speed, never touched down hard, the plant never left
/// the model's validity, no item was refused, it lifted off before the runway's end,
/// its wheels never left the runway, and every touchdown was on the runway and
/// aligned with it ([`sim::runway`]). A scenario may waive one only with a reason.
pub const ALWAYS_ON_CRITERIA: [&str; 10] = [
    "no_stall",
    "no_departure",
    "no_overspeed",
    "no_hard_landing",
    "stays_valid",
    "no_refused_item",
    "lifts_off_within_runway",
    "no_runway_excursion",
    "touchdown_on_runway",
    "touchdown_aligned",
];

/// The envelope inline missions are checked against as they are read: the
/// atmosphere model's altitudes and the default AIRSPEED_MIN, AIRSPEED_MAX. The vehicle
/// checks them again against its home field and the aircraft's ceiling as it loads them.
pub const SCENARIO_MISSION_LIMITS: MissionLimits =
    MissionLimits { altitude_min_m: FLOOR_M, altitude_max_m: CEILING_M, airspeed_min_mps: 25.0, airspeed_max_mps: 60.0 };

impl Scenario {
    /// Reads a scenario (TOML), or a mission file wrapped in [`Scenario::from_mission`].
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let shown = path.display().to_string();
        let text = read_bounded(path).map_err(|source| ScenarioError::Io { path: shown.clone(), source })?;
        if looks_like_mission(path, &text) {
            let file = MissionFile::from_str_auto(&text, &shown)?;
            let s = Self::from_mission(file);
            s.validate().map_err(|(key, reason)| ScenarioError::Invalid { path: shown, key, reason })?;
            return Ok(s);
        }
        Self::from_toml_str(&text, &shown)
    }

    /// Parses a scenario; `path` names it in errors and is the base of `mission_file`.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Self, ScenarioError> {
        if text.len() > MAX_FILE_BYTES {
            return Err(ScenarioError::Parse { path: path.to_owned(), message: too_long(text.len() as u64) });
        }
        let mut s: Scenario = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse { path: path.to_owned(), message: short_lines(&e.to_string()) })?;
        s.validate().map_err(|(key, reason)| ScenarioError::Invalid { path: path.to_owned(), key, reason })?;
        if let Some(file) = &s.mission_file {
            let dir = Path::new(path).parent().unwrap_or(Path::new(""));
            s.mission = Some(MissionFile::from_file(&dir.join(file))?);
        }
        Ok(s)
    }

    /// The default scenario around a bare mission: named after the file, flown for
    /// [`MISSION_DURATION_S`] by the MPC (the served vehicle's default), starting
    /// level at the first item's altitude (else home's, else the paper's 5000 m), at
    /// the cruise airspeed (40 m/s) with xi = 0. Where it starts horizontally is the
    /// flight's business (the planned home, when the file has one).
    pub fn from_mission(file: MissionFile) -> Self {
        let name = Path::new(&file.path).file_stem().and_then(|s| s.to_str()).unwrap_or("mission").to_owned();
        Scenario {
            name,
            description: format!("mission {}", file.path),
            duration_s: MISSION_DURATION_S,
            seed: 0,
            controllers: vec!["mpc".into()],
            initial: Initial {
                altitude_m: file.first_altitude_m().unwrap_or(5000.0),
                airspeed_mps: DEFAULT_CRUISE_MPS,
                xi: 0.0,
                flight_path_deg: 0.0,
            },
            integration: Integration::default(),
            morph: Vec::new(),
            input_offset: Vec::new(),
            disturbance: Vec::new(),
            controller: toml::Table::new(),
            pass: Vec::new(),
            fault: Vec::new(),
            params: Default::default(),
            wind: None,
            atmosphere: Atmosphere::default(),
            mission_item: Vec::new(),
            mission_file: Some(PathBuf::from(&file.path)),
            mission: Some(file),
            waive: Default::default(),
            home: None,
            start: Start::Air,
            runway: Default::default(),
        }
    }

    /// Checks values serde cannot; returns the offending key and why.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |key: &str, reason: &str| Err((key.to_owned(), reason.to_owned()));
        for (name, reason) in &self.waive {
            if !ALWAYS_ON_CRITERIA.contains(&name.as_str()) {
                return Err((format!("waive.{name}"), format!("only {} can be waived", ALWAYS_ON_CRITERIA.join(", "))));
            }
            if reason.trim().is_empty() {
                return Err((format!("waive.{name}"), "needs the reason, as a non-empty string".into()));
            }
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 86_400.0) {
            return bad("duration_s", "must be finite, > 0 and at most one day");
        }
        for (name, v) in &self.params {
            if !v.is_finite() {
                return bad(&format!("params.{name}"), "must be a finite number");
            }
            if !(1..=crate::params::NAME_MAX_CHARS).contains(&name.len()) {
                let reason =
                    format!("a parameter name has 1 to {} characters (MAVLink's param_id)", crate::params::NAME_MAX_CHARS);
                return Err((format!("params.{}", crate::excerpt(name)), reason));
            }
        }
        if let Some(w) = self.wind {
            if self.mission_item.is_empty() && self.mission_file.is_none() {
                return bad("wind", "only mission flights (mission_item or mission_file) have a ground track to drift");
            }
            if !(w.speed_mps.is_finite() && (0.0..=30.0).contains(&w.speed_mps)) {
                return bad("wind.speed_mps", "must be finite and in [0, 30] m/s");
            }
            if !w.from_deg.is_finite() {
                return bad("wind.from_deg", "must be a finite direction");
            }
        }
        if let Err(sim::runway::RunwayError::Invalid { field, reason }) = self.runway.validate() {
            return bad(&format!("runway.{field}"), &reason);
        }
        let offset = self.atmosphere.isa_offset_c;
        if !(offset.is_finite() && offset.abs() <= sim::atmosphere::ISA_OFFSET_ABS_MAX_K) {
            let reason = format!("must be finite, within {} deg C of ISA", sim::atmosphere::ISA_OFFSET_ABS_MAX_K);
            return bad("atmosphere.isa_offset_c", &reason);
        }
        if !(0.0..=1.0).contains(&self.initial.xi) {
            return bad("initial.xi", "must be in [0, 1]");
        }
        if !(self.initial.altitude_m.is_finite() && (0.0..=20_000.0).contains(&self.initial.altitude_m)) {
            return bad("initial.altitude_m", "must be in 0..20000 m");
        }
        if !(self.initial.airspeed_mps.is_finite() && self.initial.airspeed_mps > 5.0) {
            return bad("initial.airspeed_mps", "must be finite and > 5 m/s");
        }
        if !(self.initial.flight_path_deg.is_finite() && self.initial.flight_path_deg.abs() < 20.0) {
            return bad("initial.flight_path_deg", "must be finite, |gamma| < 20 deg");
        }
        let i = &self.integration;
        if !(i.step_s.is_finite() && i.step_s > 0.0 && i.step_s <= 0.1) {
            return bad("integration.step_s", "must be in (0, 0.1] s");
        }
        if !(i.output_step_s.is_finite() && i.output_step_s >= i.step_s) {
            return bad("integration.output_step_s", "must be finite and >= integration.step_s");
        }
        if self.duration_s / i.step_s > MAX_INTEGRATION_STEPS {
            return Err((
                "duration_s, integration.step_s".to_owned(),
                format!(
                    "duration_s / integration.step_s = {:.3e} integration steps, at most {MAX_INTEGRATION_STEPS:.3e} (one day at the default 0.01 s step)",
                    self.duration_s / i.step_s
                ),
            ));
        }
        let mut last_end = 0.0;
        for (n, m) in self.morph.iter().enumerate() {
            if !(m.start_s.is_finite() && m.start_s >= last_end) {
                return bad(&format!("morph[{n}].start_s"), "must be finite, >= 0 and not before the previous ramp's end");
            }
            if !(m.end_s.is_finite() && m.end_s >= m.start_s) {
                return bad(&format!("morph[{n}].end_s"), "must be finite and >= start_s");
            }
            if !(0.0..=1.0).contains(&m.xi) {
                return bad(&format!("morph[{n}].xi"), "must be in [0, 1]");
            }
            last_end = m.end_s;
        }
        for (n, o) in self.input_offset.iter().enumerate() {
            if !(o.start_s.is_finite() && o.start_s >= 0.0 && o.end_s.is_finite() && o.end_s > o.start_s) {
                return bad(&format!("input_offset[{n}].end_s"), "the window must be finite with end_s > start_s >= 0");
            }
            if !(o.elevator_deg.is_finite() && o.elevator_deg.abs() <= 80.0) {
                return bad(&format!("input_offset[{n}].elevator_deg"), "must be finite, |offset| <= 80 deg");
            }
            if !(o.throttle_pct.is_finite() && o.throttle_pct.abs() <= 100.0) {
                return bad(&format!("input_offset[{n}].throttle_pct"), "must be finite, |offset| <= 100 %");
            }
        }
        for (n, d) in self.disturbance.iter().enumerate() {
            d.validate(n).map_err(|e| (format!("disturbance[{n}].{}", e.field), e.reason))?;
        }
        if self.name.chars().count() > MAX_NAME_CHARS {
            return bad("name", &format!("{:?} is longer than {MAX_NAME_CHARS} characters", crate::excerpt(&self.name)));
        }
        for (n, name) in self.controllers.iter().enumerate() {
            if !CONTROLLER_NAMES.contains(&name.as_str()) {
                return bad(
                    &format!("controllers[{n}]"),
                    &format!("unknown controller {:?}; expected one of {CONTROLLER_NAMES:?}", crate::excerpt(name)),
                );
            }
            if let Some(first) = self.controllers[..n].iter().position(|c| c == name) {
                return bad(&format!("controllers[{n}]"), &format!("{name:?} is also controllers[{first}]"));
            }
        }
        for (n, p) in self.pass.iter().enumerate() {
            for (k, name) in p.controllers.iter().enumerate() {
                if !CONTROLLER_NAMES.contains(&name.as_str()) {
                    return bad(
                        &format!("pass[{n}].controllers[{k}]"),
                        &format!("unknown controller {:?}", crate::excerpt(name)),
                    );
                }
            }
            if !(p.after_s.is_finite() && p.after_s >= 0.0) {
                return bad(&format!("pass[{n}].after_s"), "must be finite and >= 0");
            }
            let mut bounds: Vec<(String, StateBounds)> = Vec::new();
            if let Some(b) = p.max_abs_dev {
                bounds.push((format!("pass[{n}].max_abs_dev"), b));
            }
            if let Some(l) = p.lpv_agreement {
                if !(l.until_s.is_finite() && l.until_s > 0.0) {
                    return bad(&format!("pass[{n}].lpv_agreement.until_s"), "must be finite and > 0");
                }
                bounds.push((format!("pass[{n}].lpv_agreement.max_abs_diff"), l.max_abs_diff));
            }
            if let Some(w) = p.waypoints_reached {
                if ![w.within_m, w.by_s, w.altitude_within_m].iter().all(|x| x.is_finite() && *x > 0.0) {
                    return bad(
                        &format!("pass[{n}].waypoints_reached"),
                        "within_m, altitude_within_m and by_s must be finite and > 0",
                    );
                }
            }
            if let Some(l) = p.landed {
                if !(l.within_m.is_finite() && l.within_m > 0.0) {
                    return bad(&format!("pass[{n}].landed"), "within_m must be finite and > 0");
                }
            }
            for (key, band) in [("altitude_band_m", p.altitude_band_m), ("airspeed_band_mps", p.airspeed_band_mps)] {
                if let Some([lo, hi]) = band {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return bad(&format!("pass[{n}].{key}"), "must be [low, high], finite, low < high");
                    }
                }
            }
            for (prefix, b) in bounds {
                for (key, v) in b.entries() {
                    if let Some(v) = v {
                        if !(v.is_finite() && v >= 0.0) {
                            return bad(&format!("{prefix}.{key}"), "must be finite and >= 0");
                        }
                    }
                }
            }
        }
        let mut last_at = 0.0;
        for (n, f) in self.fault.iter().enumerate() {
            f.validate(self.duration_s).map_err(|(key, reason)| (format!("fault[{n}].{key}"), reason))?;
            if f.at_s < last_at {
                return bad(&format!("fault[{n}].at_s"), "faults must be in time order");
            }
            last_at = f.at_s;
        }
        if !self.mission_item.is_empty() || self.mission_file.is_some() {
            // The autopilot flies a mission: its morph and its controller are commanded and tuned
            // as a ground station would (DO_SET_ACTUATOR items, CTRL_* in [params]).
            if !self.morph.is_empty() {
                return bad("morph", "schedules a bare controller's morph; in a mission use a set_morph item");
            }
            if !self.controller.is_empty() {
                return bad(
                    "controller",
                    "tunes a bare controller; the autopilot's is tuned by the CTRL_* parameters in [params]",
                );
            }
        }
        if !self.mission_item.is_empty() && self.mission_file.is_some() {
            return bad("mission_file", "give either mission_file or [[mission_item]], not both");
        }
        if let Some(m) = self.mission() {
            m.validate(&SCENARIO_MISSION_LIMITS).map_err(|e| {
                let key = e.item().map_or("mission_item".to_owned(), |i| format!("mission_item[{i}]"));
                (key, e.to_string())
            })?;
        }
        Ok(())
    }

    /// The inline mission, if the scenario has one.
    pub fn mission(&self) -> Option<Mission> {
        if !self.mission_item.is_empty() {
            return Some(Mission { items: self.mission_item.clone() });
        }
        self.mission.as_ref().map(|f| f.mission.clone())
    }
}

/// The names a scenario may use for controllers.
pub const CONTROLLER_NAMES: [&str; 5] = ["mpc", "rmpc", "tube", "lqr", "open-loop"];
