//! What a vehicle is built from: the pilot, the start, the scenario's timetable and
//! the parameters written before the first step.

use autopilot::control::{ControllerKind, ControllerSettings};
use autopilot::pilot::builds::worker::Builds;
use autopilot::vehicle::Home;
use missions::{HomeLocation, Mission, Scenario, Start, Timetable};
use sim::disturbance::DisturbanceSpec;
use sim::lpv::LpvModel;
use sim::Aircraft;

use crate::sim_vehicle::STEP_S;

/// What the vehicle does when the plant leaves the model's validity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OnLeavingValidity {
    /// Put the aircraft back at the trim of its reference and fly on, saying so
    /// (a served vehicle: the ground station stays connected to something).
    #[default]
    ResetToTrim,
    /// Stop: the world no longer moves and [`SimVehicle::ended`] says why (a
    /// headless flight, whose record ends there).
    End,
}

/// Who flies the vehicle.
#[derive(Clone, Debug, Default)]
pub enum PilotSetup {
    /// The autopilot, with the controller `CTRL_TYPE` selects.
    #[default]
    Autopilot,
    /// One controller at the initial condition's operating point, with these
    /// settings, on this model ([`crate::pilot`]).
    Bare { kind: ControllerKind, settings: Box<ControllerSettings>, lpv: Box<LpvModel> },
}

/// Where and how the vehicle starts.
#[derive(Clone, Debug)]
pub struct VehicleSetup {
    pub pilot: PilotSetup,
    /// The scenario's morph ramps, input offsets and faults, played at their ticks.
    pub timetable: Timetable,
    pub aircraft: Aircraft,
    pub altitude_m: f64,
    pub airspeed_mps: f64,
    pub xi: f64,
    /// Flight-path angle of the initial trim, rad.
    pub flight_path_rad: f64,
    pub disturbances: Vec<DisturbanceSpec>,
    pub seed: u64,
    pub home: Home,
    /// The runway's length and width from home along its heading, and the
    /// touchdown's alignment limit ([`sim::runway`]).
    pub runway: sim::runway::RunwaySize,
    /// In the air at the initial condition, armed; or on the runway at home, disarmed.
    pub start: Start,
    /// Mission loaded at start (a scenario's `mission_file`), checked like an upload.
    pub mission: Option<Mission>,
    /// Steady wind at start (a scenario's `[wind]`): `SIM_WIND_SPD`, `SIM_WIND_DIR`.
    pub wind: Option<missions::scenario::Wind>,
    /// Parameters written before the autopilot is built (the autopilot's and SIM_
    /// ones), as PARAM_SETs would be.
    pub params: Vec<(String, f64)>,
    /// Integration step, s.
    pub step_s: f64,
    pub on_leaving_validity: OnLeavingValidity,
    /// Where controller builds run ([`Builds::Inline`]: at the request, replayable;
    /// [`Builds::Threaded`]: off the control step, for a vehicle paced in real time).
    /// The autopilot's first controller is built inline either way.
    pub builds: Builds,
}

impl VehicleSetup {
    /// The paper's start: 5000 m, 40 m/s, xi = 0.
    pub fn paper(aircraft: Aircraft) -> Self {
        Self {
            pilot: PilotSetup::Autopilot,
            timetable: Timetable::default(),
            aircraft,
            altitude_m: 5000.0,
            airspeed_mps: 40.0,
            xi: 0.0,
            flight_path_rad: 0.0,
            disturbances: Vec::new(),
            seed: 0,
            home: Home::default(),
            runway: sim::runway::RunwaySize::default(),
            start: Start::Air,
            mission: None,
            wind: None,
            params: Vec::new(),
            step_s: STEP_S,
            on_leaving_validity: OnLeavingValidity::ResetToTrim,
            builds: Builds::Inline,
        }
    }

    /// The start of a scenario file, flown by the autopilot ([`Self::pilot`] makes
    /// it a bare controller's), its timetable played by the vehicle.
    pub fn from_scenario(aircraft: Aircraft, scenario: &Scenario) -> Self {
        Self {
            pilot: PilotSetup::Autopilot,
            timetable: Timetable::of(scenario),
            aircraft: scenario.atmosphere.aircraft_on_the_day(&aircraft),
            altitude_m: scenario.initial.altitude_m,
            airspeed_mps: scenario.initial.airspeed_mps,
            xi: scenario.initial.xi,
            flight_path_rad: scenario.initial.flight_path_deg.to_radians(),
            disturbances: scenario.disturbance.clone(),
            seed: scenario.seed,
            home: scenario_home(scenario),
            runway: scenario.runway,
            start: scenario.start,
            mission: scenario.mission(),
            wind: scenario.wind,
            params: scenario.params.iter().map(|(k, v)| (k.clone(), *v)).collect(),
            step_s: scenario.integration.step_s,
            on_leaving_validity: OnLeavingValidity::ResetToTrim,
            builds: Builds::Inline,
        }
    }
}

/// Home of a scenario: its `home` key, else its mission file's planned home (where
/// relative altitudes count from), else the default.
pub fn scenario_home(scenario: &Scenario) -> Home {
    if let Some(h) = scenario.home {
        return home_at(&h);
    }
    match scenario.mission.as_ref().and_then(|m| m.home) {
        Some(h) => Home { lat_deg: h.lat_deg, lon_deg: h.lon_deg, altitude_amsl_m: h.altitude_m, ..Home::default() },
        None => Home::default(),
    }
}

/// Home from ArduPilot SITL's `LAT,LON,ALT_M,HEADING_DEG`.
pub fn home_at(h: &HomeLocation) -> Home {
    Home {
        lat_deg: h.lat_deg,
        lon_deg: h.lon_deg,
        altitude_amsl_m: h.altitude_m,
        heading_rad: h.heading_deg.to_radians().rem_euclid(std::f64::consts::TAU),
    }
}
