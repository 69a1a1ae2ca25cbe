//! Manual flying from the RC sticks ([`crate::pilot::manual::rc`]), as ArduPlane's MANUAL,
//! STABILIZE and FBWA. The roll axis is flown by the inner loops ([`crate::pilot::attitude`]):
//!
//! ```text
//! MANUAL     aileron = s_roll full travel, rudder = s_yaw full travel
//!            de = de_trim + s_pitch (de_up or de_down - de_trim)
//! STABILIZE  phi_dem' = s_roll w_roll - phi_dem / tau_level  (the roll loop flies phi_dem)
//!            de = pitch_hold(theta_cmd = PTCH_TRIM_DEG) + the MANUAL stick term
//! FBWA       phi_dem = s_roll phi_lim,  theta_cmd = PTCH_TRIM_DEG + s_pitch PTCH_LIM_MAX_DEG (back)
//!                                                 or -s_pitch PTCH_LIM_MIN_DEG (forward)
//!            de = pitch_hold(theta_cmd)
//! MANUAL     throttle = s_throttle
//! the others throttle = s_throttle within THR_MIN..THR_MAX
//! ```
//! `w_roll` is [`MANUAL_ROLL_RATE_RAD_S`], `tau_level` [`STABILIZE_LEVEL_TIME_S`],
//! `de_trim` the elevator of the start trim (where a rigger sets `SERVO2_TRIM`),
//! `pitch_hold` ArduPlane's pitch attitude controller ([`crate::pilot::attitude::pitch`])
//! and `phi_lim` the guidance's bank limit: `ROLL_LIMIT_DEG`, the airframe's limit
//! and, with `STALL_PREVENTION`, the stall margin's load factor. With
//! `STALL_PREVENTION` STABILIZE and FBWA also keep the angle-of-attack limiter
//! ([`crate::pilot::protection::energy::limit_elevator`]); MANUAL has no protection, as ArduPlane's.
//!
//! Without RC input the sticks read as ArduPlane SITL's receiver sets them
//! (centred, throttle idle), and a manual mode is entered without it, as ArduPlane's.
//! Overrides that stop for [`RC_FAILSAFE_S`] (ArduPlane's short failsafe,
//! `FS_SHORT_TIMEOUT`) in the air make the aircraft circle in LOITER, as ArduPlane's
//! short-failsafe action CIRCLE.

pub mod rc;

use super::*;
use crate::pilot::manual::rc::{StickInput, Sticks};

/// The RC overrides and what the manual modes keep between steps.
pub(in crate::pilot) struct ManualRoom {
    /// Stick inputs from the ground stations.
    pub(in crate::pilot) rc: crate::pilot::manual::rc::StickState,
    /// Time in a manual mode in the air without RC input, s.
    pub(in crate::pilot) rc_lost_s: f64,
    /// The elevator at centred stick in MANUAL, rad: the start trim's.
    pub(in crate::pilot) elevator_trim_rad: f64,
}

/// Roll rate at full aileron stick in MANUAL and STABILIZE, rad/s (90 deg/s: an
/// assumption, a brisk light aircraft).
pub const MANUAL_ROLL_RATE_RAD_S: f64 = std::f64::consts::FRAC_PI_2;
/// STABILIZE's levelling time constant, s: full roll stick holds
/// `MANUAL_ROLL_RATE_RAD_S` x this much bank (45 deg).
pub const STABILIZE_LEVEL_TIME_S: f64 = 0.5;
/// RC silence in a manual mode in the air before the RC failsafe, s (ArduPlane's
/// `FS_SHORT_TIMEOUT` default).
pub const RC_FAILSAFE_S: f64 = 1.5;

impl Autopilot {
    /// `RC_OVERRIDE_TIME`, s.
    fn rc_timeout_s(&self) -> f64 {
        self.params.read(names::RC_OVERRIDE_TIME)
    }

    /// The sticks now.
    pub fn sticks(&self, now_s: f64) -> Sticks {
        self.manual.rc.sticks(now_s, self.rc_timeout_s())
    }

    /// Whether a flight axis has live stick input.
    pub fn rc_live(&self, now_s: f64) -> bool {
        self.manual.rc.live(now_s, self.rc_timeout_s())
    }

    /// Takes a stick input; one with an axis out of range is refused whole.
    pub(super) fn stick_input(&mut self, input: &StickInput, obs: &Observation) -> CommandOutcome {
        if let Err(e) = input.check() {
            return CommandOutcome::denied(e.to_string());
        }
        self.manual.rc.apply(input, obs.time_s);
        CommandOutcome::Accepted
    }

    /// Enters a manual mode's stick state. Accepted without RC input, as ArduPlane
    /// (whose SITL receiver then reads centred sticks and idle throttle, as here).
    pub(super) fn manual_entry(&mut self, mode: FlightMode, obs: &Observation) -> Result<(), CommandOutcome> {
        if !mode.is_manual() {
            return Ok(());
        }
        if !self.mode.is_manual() {
            // The sticks take the aircraft from the bank it flies.
            self.lateral = attitude::LateralDemand::bank(obs.state.bank);
        }
        self.pitch.reset();
        // The RC failsafe counts from a loss of overrides, not from their absence.
        self.manual.rc_lost_s = if self.rc_live(obs.time_s) { 0.0 } else { f64::NEG_INFINITY };
        Ok(())
    }

    /// Leaving a manual mode in the air: the reference restarts from the state
    /// the pilot left, and heads back to the cruise airspeed.
    pub(super) fn leave_manual(&mut self, obs: &Observation) {
        if !self.mode.is_manual() || obs.on_ground {
            return;
        }
        let s = &obs.state;
        self.setpoints.restart_at(s.altitude, s.airspeed, s.climb_rate_mps());
        let cruise = self.params.read(names::AIRSPEED_CRUISE);
        if let Err(e) = self.setpoints.set_airspeed(&self.aircraft, cruise, obs.xi, self.xi_command) {
            self.notify(Severity::Warning, format!("Cruise airspeed refused: {e}"));
        }
    }

    /// One step of a manual mode, armed.
    pub(super) fn manual_step(&mut self, obs: &Observation, dt: f64) -> PilotOutput {
        self.watch_engine(obs, dt);
        self.watch_elevator(obs, dt);
        self.nav.guidance = None;
        self.tick += 1;
        let sticks = self.sticks(obs.time_s);
        let s = &obs.state;
        let trim = self.manual.elevator_trim_rad;
        let (up, down) = (self.aircraft.elevator_min(), self.aircraft.elevator_max());
        let stick_elevator = if sticks.pitch >= 0.0 { sticks.pitch * (up - trim) } else { -sticks.pitch * (down - trim) };
        let bank_max = self.aircraft.bank_max();
        let protect = self.stall_prevention();
        let pitch_trim = self.params.read(names::PTCH_TRIM_DEG).to_radians();
        let elevator = match self.mode {
            FlightMode::Fbwa => {
                let limit = self.fbwa_bank_limit(obs);
                self.lateral = attitude::LateralDemand::bank(sticks.roll * limit);
                let pitch = fbwa_pitch_rad(
                    sticks.pitch,
                    self.params.read(names::PTCH_LIM_MAX_DEG).to_radians(),
                    self.params.read(names::PTCH_LIM_MIN_DEG).to_radians(),
                );
                self.pitch.step(&self.aircraft, obs.xi, s, obs.air_density_kgpm3, pitch + pitch_trim, dt)
            }
            FlightMode::Stabilize => {
                let held = self.lateral.bank_rad();
                let rate = sticks.roll * MANUAL_ROLL_RATE_RAD_S - held / STABILIZE_LEVEL_TIME_S;
                self.lateral = attitude::LateralDemand::bank((held + rate * dt).clamp(-bank_max, bank_max));
                self.pitch.step(&self.aircraft, obs.xi, s, obs.air_density_kgpm3, pitch_trim, dt) + stick_elevator
            }
            _ => {
                // ArduPlane's MANUAL: the sticks move the surfaces.
                self.lateral = attitude::LateralDemand::Direct { aileron: 45.0 * sticks.roll, rudder: 45.0 * sticks.yaw };
                trim + stick_elevator
            }
        };
        let elevator = elevator.clamp(up, down);
        self.held.elevator = if protect && self.mode != FlightMode::Manual {
            let margin = self.setpoints.settings().stall_margin;
            crate::pilot::protection::energy::limit_elevator(
                &self.aircraft,
                obs.xi,
                &s.lon(),
                obs.throttle_applied,
                elevator,
                margin,
            )
        } else {
            elevator
        };
        self.held.throttle = if self.mode == FlightMode::Manual {
            sticks.throttle
        } else {
            let (min, max) = self.throttle_limits();
            sticks.throttle.clamp(min, max)
        };
        self.held.xi = self.xi_command;
        self.watch_morph(obs, dt);
        self.watch_rc(obs, dt);
        PilotOutput { command: self.held, ran_controller: false, status: self.status }
    }

    /// FBWA's bank at full stick, rad.
    fn fbwa_bank_limit(&self, obs: &Observation) -> f64 {
        if self.stall_prevention() {
            self.bank_limit(obs)
        } else {
            let roll_limit = self.params.read(names::ROLL_LIMIT_DEG).to_radians();
            roll_limit.min(self.aircraft.bank_max())
        }
    }

    /// The RC failsafe (see the module docs).
    fn watch_rc(&mut self, obs: &Observation, dt: f64) {
        if obs.on_ground || self.rc_live(obs.time_s) {
            self.manual.rc_lost_s = 0.0;
            return;
        }
        self.manual.rc_lost_s += dt;
        if self.manual.rc_lost_s < RC_FAILSAFE_S {
            return;
        }
        self.notify(Severity::Critical, format!("RC failsafe: no RC input for {RC_FAILSAFE_S} s, LOITER"));
        if let CommandOutcome::Denied { reason } | CommandOutcome::Failed { reason } = self.set_mode(FlightMode::Loiter, obs) {
            self.notify(Severity::Critical, format!("Failsafe refused: {reason}"));
        }
    }
}

/// FBWA's pitch target, rad, for the pitch stick in [-1, 1] (back positive) and
/// the limits `PTCH_LIM_MAX_DEG` (positive) and `PTCH_LIM_MIN_DEG` (negative), as
/// ArduPlane's `nav_pitch_cd`.
pub fn fbwa_pitch_rad(stick: f64, max_rad: f64, min_rad: f64) -> f64 {
    let stick = stick.clamp(-1.0, 1.0);
    if stick > 0.0 {
        stick * max_rad
    } else {
        -stick * min_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fbwa_pitch_maps_the_stick_onto_ardupilots_limits() {
        let (max, min) = (20f64.to_radians(), -25f64.to_radians());
        assert_eq!(fbwa_pitch_rad(0.0, max, min), 0.0);
        assert!((fbwa_pitch_rad(1.0, max, min) - max).abs() < 1e-12);
        assert!((fbwa_pitch_rad(-1.0, max, min) - min).abs() < 1e-12);
        assert!((fbwa_pitch_rad(0.5, max, min) - 10f64.to_radians()).abs() < 1e-12);
        assert!((fbwa_pitch_rad(-0.5, max, min) + 12.5f64.to_radians()).abs() < 1e-12);
        assert!((fbwa_pitch_rad(3.0, max, min) - max).abs() < 1e-12, "clamped");
    }
}
