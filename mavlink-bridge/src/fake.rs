//! A stand-in vehicle for tests and for `morphsim serve` until the real one (plant +
//! MPC + modes) is wired: **not the flight model**. Altitude, airspeed and xi follow
//! their setpoints as rate-limited first-order lags; attitude and actuators are the
//! paper's trim curves (eq. 9, 10) at the current xi. It implements the whole
//! [`Vehicle`] contract (modes, arming rules, parameter side effects, validation), so
//! the bridge can be tested end to end against it. Missions are validated and stored;
//! in AUTO each item counts as reached after [`FAKE_ITEM_S`] of simulation time (no
//! guidance), so the mission progress messages can be tested too.

use std::collections::VecDeque;

use autopilot::vehicle::{
    names, CommandOutcome, ControllerKind, FlightMode, Home, ParamTable, Vehicle, VehicleCommand, VehicleTelemetry,
};
use missions::Mission;

/// Time constant of the altitude and airspeed lags, s.
const TAU_S: f64 = 2.0;
/// Simulation time an item of the mission takes in AUTO, s.
pub const FAKE_ITEM_S: f64 = 2.0;

/// The stand-in vehicle.
#[derive(Debug, Clone)]
pub struct FakeVehicle {
    params: ParamTable,
    t: VehicleTelemetry,
    step_s: f64,
    mission: Mission,
    /// Simulation time at which the current item was started (AUTO).
    item_started_s: f64,
    reached: VecDeque<u16>,
}

impl FakeVehicle {
    /// Level flight at `altitude_amsl_m` and `airspeed_mps` over `home`, CRUISE, armed,
    /// stepping every `step_s` seconds of simulation time.
    pub fn new(altitude_amsl_m: f64, airspeed_mps: f64, home: Home, step_s: f64) -> Self {
        let params = ParamTable::with_defaults();
        let mut t = VehicleTelemetry::level_at(altitude_amsl_m, airspeed_mps, home);
        t.controller =
            params.get(names::CTRL_TYPE).and_then(autopilot::pilot::controller_for_param).unwrap_or(ControllerKind::Rmpc);
        let mut v = FakeVehicle { params, t, step_s, mission: Mission::default(), item_started_s: 0.0, reached: VecDeque::new() };
        v.apply_trim();
        v
    }

    /// The paper's start: 5000 m, 40 m/s, xi = 0, over the default home.
    pub fn paper_start(step_s: f64) -> Self {
        Self::new(5000.0, 40.0, Home::default(), step_s)
    }

    fn param(&self, name: &str, fallback: f64) -> f64 {
        self.params.get(name).unwrap_or(fallback)
    }

    /// Attitude and actuators at trim for the current xi (paper eq. 9, 10, signs as
    /// restored in paper-facts.md), plus the flight-path angle of the current climb.
    fn apply_trim(&mut self) {
        let xi = self.t.xi;
        let alpha = -0.0546 * xi.powi(3) + 0.1626 * xi.powi(2) - 0.2282 * xi + 0.1655;
        let elevator = -0.0071 * xi.powi(3) - 0.0254 * xi.powi(2) - 0.0969 * xi - 0.2687;
        let throttle_pct = -31.4718 * xi.powi(3) + 79.9797 * xi.powi(2) - 75.5495 * xi + 54.9813;
        let v = self.t.airspeed_mps.max(1.0);
        let gamma = (self.t.climb_rate_mps / v).clamp(-1.0, 1.0).asin();
        self.t.alpha_rad = alpha;
        self.t.theta_rad = alpha + gamma;
        self.t.elevator_rad = elevator;
        self.t.throttle = (throttle_pct / 100.0).clamp(0.0, 1.0);
        self.t.groundspeed_mps = v * gamma.cos();
    }

    fn set_xi_command(&mut self, xi: f64) {
        self.t.xi_cmd = xi;
        self.t.setpoints.xi = xi;
        if let Some(i) = self.params.index_of(names::MORPH_XI) {
            // Keep MORPH_XI equal to the command whichever way it was given; the value
            // is in range because the command was validated against the same [0, 1].
            let _ = self.params.set(i, xi);
        }
    }

    fn set_mode(&mut self, mode: FlightMode) -> CommandOutcome {
        match mode {
            FlightMode::Auto if self.mission.items.is_empty() => CommandOutcome::failed("AUTO: no mission loaded"),
            FlightMode::Auto => {
                self.t.mode = mode;
                self.item_started_s = self.t.time_s;
                CommandOutcome::Accepted
            }
            FlightMode::Rtl => {
                self.t.mode = mode;
                self.t.setpoints.airspeed_mps = self.param(names::ARSPD_CRUISE, 40.0);
                CommandOutcome::Accepted
            }
            _ => {
                if mode.is_hold() {
                    // A hold mode holds what the vehicle is doing now.
                    self.t.setpoints.altitude_amsl_m = self.t.altitude_amsl_m;
                    self.t.setpoints.airspeed_mps = self.t.airspeed_mps;
                }
                self.t.mode = mode;
                CommandOutcome::Accepted
            }
        }
    }
}

/// Moves `value` towards `target` with time constant [`TAU_S`], at most `rate` per s.
fn lag(value: f64, target: f64, rate: f64, dt: f64) -> f64 {
    let wanted = (target - value) * (dt / TAU_S).min(1.0);
    let limit = rate * dt;
    value + wanted.clamp(-limit, limit)
}

impl Vehicle for FakeVehicle {
    fn command(&mut self, command: VehicleCommand) -> CommandOutcome {
        let limits = self.params.setpoint_limits();
        if let Err(rejection) = command.validate(&limits) {
            return rejection.into();
        }
        match command {
            VehicleCommand::SetMode(mode) => self.set_mode(mode),
            VehicleCommand::Arm { arm: true, .. } => CommandOutcome::Accepted,
            VehicleCommand::Arm { arm: false, .. } => CommandOutcome::denied("Disarm refused: simulator starts in the air"),
            VehicleCommand::Takeoff => CommandOutcome::denied("Takeoff refused: simulator starts in the air"),
            VehicleCommand::Land => CommandOutcome::denied("Land refused: simulator starts in the air"),
            VehicleCommand::SetAltitudeAmsl { altitude_m } => {
                if !self.t.mode.accepts_setpoints() {
                    return CommandOutcome::denied(format!("{} ignores altitude", self.t.mode));
                }
                self.t.setpoints.altitude_amsl_m = altitude_m;
                CommandOutcome::Accepted
            }
            VehicleCommand::SetAirspeed { airspeed_mps } => {
                if !self.t.mode.accepts_setpoints() {
                    return CommandOutcome::denied(format!("{} ignores airspeed", self.t.mode));
                }
                self.t.setpoints.airspeed_mps = airspeed_mps;
                CommandOutcome::Accepted
            }
            VehicleCommand::SetXi { xi } => {
                self.set_xi_command(xi);
                CommandOutcome::Accepted
            }
            VehicleCommand::GroundLink { .. } => CommandOutcome::Accepted,
            VehicleCommand::SetParam { index, value } => {
                let Some(name) = self.params.descriptor(index).map(|d| d.name) else {
                    return CommandOutcome::denied(format!("no parameter at index {index}"));
                };
                let mut trial = self.params.clone();
                if let Err(e) = trial.set(index, value) {
                    return CommandOutcome::denied(e.to_string());
                }
                if name == names::MORPH_XI {
                    self.set_xi_command(value);
                } else if name == names::CTRL_TYPE {
                    match autopilot::pilot::controller_for_param(value) {
                        Some(c) => self.t.controller = c,
                        None => return CommandOutcome::denied("CTRL_TYPE: no such controller"),
                    }
                }
                self.params = trial;
                CommandOutcome::Accepted
            }
            VehicleCommand::SetMission(mission) => self.set_mission(mission),
            VehicleCommand::ClearMission => self.set_mission(Mission::default()),
            VehicleCommand::SetCurrentItem(seq) => {
                if usize::from(seq) >= self.mission.items.len() {
                    return CommandOutcome::denied(format!("Mission item {seq} does not exist"));
                }
                self.t.mission_seq = seq;
                self.item_started_s = self.t.time_s;
                CommandOutcome::Accepted
            }
        }
    }

    fn step(&mut self) {
        let dt = self.step_s;
        let climb_max = self.param("CLMB_RATE_MAX", 2.0);
        let accel_max = self.param("ARSPD_RATE_MAX", 1.0);
        let morph_rate = self.param(names::MORPH_RATE, 1.0 / 30.0);
        let h0 = self.t.altitude_amsl_m;
        self.t.altitude_amsl_m = lag(h0, self.t.setpoints.altitude_amsl_m, climb_max, dt);
        self.t.climb_rate_mps = (self.t.altitude_amsl_m - h0) / dt;
        self.t.airspeed_mps = lag(self.t.airspeed_mps, self.t.setpoints.airspeed_mps, accel_max, dt);
        let dxi = (self.t.xi_cmd - self.t.xi).clamp(-morph_rate * dt, morph_rate * dt);
        self.t.xi = (self.t.xi + dxi).clamp(0.0, 1.0);
        self.apply_trim();
        self.t.downrange_m += self.t.groundspeed_mps * dt;
        (self.t.lat_deg, self.t.lon_deg) = self.t.home.position_at(self.t.downrange_m);
        self.t.tick += 1;
        self.t.time_s = self.t.tick as f64 * dt;
        let last = self.mission.items.len().saturating_sub(1);
        if self.t.mode == FlightMode::Auto
            && usize::from(self.t.mission_seq) < last
            && self.t.time_s - self.item_started_s >= FAKE_ITEM_S
        {
            // Bounded: at most one item per step, and the queue is drained every step.
            self.reached.push_back(self.t.mission_seq);
            self.t.mission_seq += 1;
            self.item_started_s = self.t.time_s;
        }
    }

    fn step_s(&self) -> f64 {
        self.step_s
    }

    fn telemetry(&self) -> VehicleTelemetry {
        self.t
    }

    fn params(&self) -> &ParamTable {
        &self.params
    }

    fn mission(&self) -> &Mission {
        &self.mission
    }

    fn poll_reached(&mut self) -> Option<u16> {
        self.reached.pop_front()
    }
}

impl FakeVehicle {
    fn set_mission(&mut self, mission: Mission) -> CommandOutcome {
        if let Err(e) = mission.validate(&self.params.setpoint_limits().mission_limits()) {
            return CommandOutcome::denied(format!("Mission refused: {e}"));
        }
        self.mission = mission;
        self.t.mission_seq = 0;
        self.t.mission_count = u16::try_from(self.mission.items.len()).unwrap_or(u16::MAX);
        self.item_started_s = self.t.time_s;
        if self.mission.items.is_empty() && self.t.mode == FlightMode::Auto {
            // Nothing left to fly: hold what the vehicle is doing.
            self.t.mode = FlightMode::Loiter;
        }
        CommandOutcome::Accepted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_altitude_in_guided_and_refuses_bad_values() {
        let mut v = FakeVehicle::paper_start(0.02);
        assert_eq!(v.command(VehicleCommand::SetMode(FlightMode::Guided)), CommandOutcome::Accepted);
        assert_eq!(v.command(VehicleCommand::SetAltitudeAmsl { altitude_m: 5050.0 }), CommandOutcome::Accepted);
        let before = v.telemetry().setpoints;
        assert!(matches!(v.command(VehicleCommand::SetAltitudeAmsl { altitude_m: f64::NAN }), CommandOutcome::Denied { .. }));
        assert_eq!(v.telemetry().setpoints, before);
        for _ in 0..(60.0 / 0.02) as usize {
            v.step();
        }
        assert!((v.telemetry().altitude_amsl_m - 5050.0).abs() < 1.0);
    }

    #[test]
    fn morphs_at_the_rate_limit_and_keeps_morph_xi_in_step() {
        let mut v = FakeVehicle::paper_start(0.1);
        assert_eq!(v.command(VehicleCommand::SetXi { xi: 1.0 }), CommandOutcome::Accepted);
        assert_eq!(v.params().get(names::MORPH_XI), Some(1.0));
        for _ in 0..100 {
            v.step();
        }
        // 10 s at 1/30 per s.
        assert!((v.telemetry().xi - 1.0 / 3.0).abs() < 1e-9);
        for _ in 0..300 {
            v.step();
        }
        assert_eq!(v.telemetry().xi, 1.0);
    }

    #[test]
    fn air_start_rules() {
        let mut v = FakeVehicle::paper_start(0.1);
        let t = v.telemetry();
        assert!(t.armed && t.in_air && t.mode.is_hold());
        assert_eq!(v.command(VehicleCommand::Arm { arm: true, force: false }), CommandOutcome::Accepted);
        for c in [VehicleCommand::Arm { arm: false, force: false }, VehicleCommand::Takeoff, VehicleCommand::Land] {
            let out = v.command(c);
            assert!(out.reason().is_some_and(|r| r.contains("in the air")), "{out:?}");
        }
        assert!(matches!(v.command(VehicleCommand::SetMode(FlightMode::Auto)), CommandOutcome::Failed { .. }));
    }
}
