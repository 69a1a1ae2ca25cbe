//! The automatic span schedule (`MORPH_MODE` 1): the autopilot chooses xi for the
//! phase it flies, and the actuator moves there at `MORPH_RATE`.
//!
//! - **Cruise and loiter**: the span of least power at the altitude flown and the
//!   reference's airspeed ([`table`]: the aircraft's own level trims, at its mass).
//!   At a given airspeed this is also the least energy per km over the ground, with
//!   or without wind, and the best rate of **climb** (most excess thrust), which
//!   climbs use; the takeoff's **climb-out** uses it at the airspeed flown, where it
//!   is the best angle of climb.
//! - **Turns**: the bank the guidance asks for (or the bank flown, if steeper)
//!   must keep the stall margin, `STALL_MARGIN` x stall at the load factor
//!   ([`sim::stall::stall_limited_bank_rad`]); the shortest span that allows it is
//!   the shortest the schedule flies.
//! - **On the runway, approach and landing**: the span of the lowest stall speed
//!   (the shortest roll, the slowest approach).
//! - **Engine failure** (a flat battery included): the glide planner's shape
//!   ([`crate::pilot::protection::glide`]); a stuck elevator's trim and a jammed
//!   actuator are the protections', which the schedule leaves alone.
//!
//! **Safe**: every target is inside the controller's model (the shapes that trim at
//! its operating point) and, when it shortens the wing, keeps the stall margin at the
//! airspeed and load factor flown and at the current targets (the stall speed falls
//! with xi, so the target decides; a longer span only lowers it). A target
//! that would cross a limit is not flown: xi holds where it is commanded, with one
//! WARNING per hold. Targets closer than [`DEADBAND`] to the command are not
//! flown either, so the actuator rests in steady flight.
//!
//! **Commands**: in automatic mode a morph command (MORPH_XI, DO_SET_ACTUATOR,
//! DO_SET_SERVO, a mission's DO_SET_SERVO) is refused with the reason; writing
//! `MORPH_MODE` 0 gives the span back to the operator where it is.
//!
//! **Telemetry**: the target and the reason ([`MorphStatus`]); a reason that
//! changes is said in a STATUSTEXT at most every [`REASON_NOTICE_S`] s.

pub mod table;

use super::*;
use crate::pilot::navigation::over_ground::TURN_RADIUS_MARGIN;
use crate::vehicle::{MorphMode, MorphReason, MorphStatus};
use sim::atmosphere::G0;
use table::MinPowerTable;

/// A target this close to the command is not flown (the actuator rests).
pub const DEADBAND: f64 = 0.02;
/// Reference climb rate above which the schedule flies for the climb, m/s.
pub const CLIMB_RATE_MPS: f64 = 0.5;
/// Shortest time between two STATUSTEXTs of the schedule's reason, s.
pub const REASON_NOTICE_S: f64 = 10.0;
/// Shapes searched for the shortest span a turn's bank allows.
const TURN_XI_STEPS: usize = 40;

/// What the schedule keeps between steps.
#[derive(Clone, Debug)]
pub struct MorphRoom {
    table: MinPowerTable,
    /// The span of the lowest 1 g stall speed at home's elevation.
    slow_xi: f64,
    status: MorphStatus,
    /// The reason last said, and when.
    said: Option<(MorphReason, f64)>,
    /// A hold already said (said once per hold).
    hold_said: bool,
}

impl MorphRoom {
    pub fn new(aircraft: &Aircraft, envelope: &AltitudeEnvelope, xi: f64) -> Self {
        let slow_xi = lowest_stall_xi(aircraft, Home::default().altitude_amsl_m);
        Self {
            table: MinPowerTable::new(envelope.floor_m, envelope.ceiling_m),
            slow_xi,
            status: MorphStatus { mode: MorphMode::Commanded, target_xi: xi, reason: MorphReason::Commanded },
            said: None,
            hold_said: false,
        }
    }

    pub fn status(&self) -> MorphStatus {
        self.status
    }
}

/// The xi (of [`TURN_XI_STEPS`] + 1 shapes) of the lowest 1 g stall speed at `altitude_m`.
fn lowest_stall_xi(aircraft: &Aircraft, altitude_m: f64) -> f64 {
    (0..=TURN_XI_STEPS)
        .map(|i| i as f64 / TURN_XI_STEPS as f64)
        .min_by(|a, b| {
            sim::stall::stall_speed_1g(aircraft, altitude_m, *a).total_cmp(&sim::stall::stall_speed_1g(aircraft, altitude_m, *b))
        })
        .unwrap_or(1.0)
}

impl Autopilot {
    /// The morph's mode, target and reason now.
    pub fn morph_status(&self) -> MorphStatus {
        MorphStatus {
            target_xi: if self.morph_automatic() { self.morph.status.target_xi } else { self.xi_command },
            ..self.morph.status
        }
    }

    pub(in crate::pilot) fn morph_automatic(&self) -> bool {
        MorphMode::from_param(self.params.read(names::MORPH_MODE)) == MorphMode::Automatic
    }

    /// One sample of the schedule (see the module docs): the target and its reason,
    /// checked, then flown or held.
    pub(in crate::pilot) fn schedule_morph(&mut self, obs: &Observation) {
        if !self.morph_automatic() {
            self.morph.status =
                MorphStatus { mode: MorphMode::Commanded, target_xi: self.xi_command, reason: MorphReason::Commanded };
            self.morph.hold_said = false;
            return;
        }
        self.morph.status.mode = MorphMode::Automatic;
        let Some((target, reason)) = self.morph_choice(obs) else {
            // The protections own the span now.
            let reason = if self.protection.engine.failed() { MorphReason::Glide } else { MorphReason::Protection };
            self.morph.status = MorphStatus { mode: MorphMode::Automatic, target_xi: self.xi_command, reason };
            self.say_morph_reason(obs.time_s);
            return;
        };
        self.morph.status.target_xi = target;
        if (target - self.xi_command).abs() < DEADBAND {
            if self.morph.status.reason != MorphReason::Held {
                self.morph.status.reason = reason;
            }
            self.say_morph_reason(obs.time_s);
            return;
        }
        match self.morph_limit(obs, target) {
            None => {
                self.morph.hold_said = false;
                self.morph.status.reason = reason;
                self.xi_command = target;
                self.sync_xi_param();
            }
            Some(why) => {
                self.morph.status.reason = MorphReason::Held;
                if !self.morph.hold_said {
                    self.morph.hold_said = true;
                    let text = format!("Morph holds at xi {:.2} ({} wants {target:.2}): {why}", self.xi_command, reason.as_str());
                    self.notify(Severity::Warning, text);
                }
            }
        }
        self.say_morph_reason(obs.time_s);
    }

    /// The phase's target and reason (before the limits); None where a protection owns the span.
    fn morph_choice(&mut self, obs: &Observation) -> Option<(f64, MorphReason)> {
        if self.protection.engine.failed() || self.protection.elevator_watch.failed() || self.protection.morph_jammed {
            return None;
        }
        let slow = (self.morph.slow_xi, MorphReason::SlowFlight);
        if obs.on_ground || self.landing.is_some() || self.mode == FlightMode::Land {
            return Some(slow);
        }
        let h = obs.state.altitude;
        let (airspeed, reason) = if self.climbing_out() {
            (obs.state.airspeed, MorphReason::ClimbOut)
        } else if self.setpoints.reference().climb_rate > CLIMB_RATE_MPS {
            (self.setpoints.reference().airspeed, MorphReason::Climb)
        } else {
            (self.setpoints.reference().airspeed, MorphReason::MinPower)
        };
        // Where no shape trims at the reference, the span of the lowest stall speed is the safe one.
        let Some(best) = self.morph.table.best_xi(&self.aircraft, h, airspeed) else { return Some(slow) };
        let turn = self.turn_xi(obs);
        Some(if turn > best { (turn, MorphReason::Turn) } else { (best, reason) })
    }

    /// The span loiter circles are planned for: in automatic mode the one of the
    /// steepest stall-margin bank where the schedule may fly it (the schedule then
    /// morphs to the span the circle needs, [`Self::turn_xi`]), else the shorter of
    /// the measured and the commanded span.
    pub(in crate::pilot) fn circle_planning_xi(&self, obs: &Observation) -> f64 {
        let flown = obs.xi.min(self.xi_command);
        let schedule_free =
            !(self.protection.engine.failed() || self.protection.elevator_watch.failed() || self.protection.morph_jammed);
        if self.morph_automatic() && schedule_free && self.lpv.covers(self.morph.slow_xi) {
            self.morph.slow_xi.max(flown)
        } else {
            flown
        }
    }

    /// The shortest span whose stall-margin bank allows the bank the guidance asks
    /// for (or the bank flown, if steeper), within the roll limits, with the circles'
    /// radius margin; 0 wings level.
    fn turn_xi(&self, obs: &Observation) -> f64 {
        let asked = self.nav.guidance.map_or(0.0, |g| (TURN_RADIUS_MARGIN * g.lateral_acceleration.abs() / G0).atan());
        let roll_limit = self.params.read(names::ROLL_LIMIT_DEG).to_radians().min(self.aircraft.bank_max());
        // The bank the roll loop will hold for the demand: past it by its overbank.
        let tconst = self.params.read(names::RLL2SRV_TCONST);
        let demand = asked.min(roll_limit);
        let held = demand + crate::pilot::navigation::overbank_rad(tconst, obs.state.airspeed, demand, obs.state.alpha);
        let bank = held.max(obs.state.bank.abs());
        if bank <= 0.0 {
            return 0.0;
        }
        let margin = self.setpoints.settings().stall_margin;
        let airspeed = self.setpoints.reference().airspeed.min(obs.state.airspeed);
        (0..=TURN_XI_STEPS)
            .map(|i| i as f64 / TURN_XI_STEPS as f64)
            .find(|&xi| sim::stall::stall_limited_bank_rad(&self.aircraft, airspeed, obs.state.altitude, xi, margin) >= bank)
            .unwrap_or(1.0)
    }

    /// Why a morph from the measured xi to `target` may not be flown (None: it may).
    fn morph_limit(&self, obs: &Observation, target: f64) -> Option<String> {
        if !self.lpv.covers(target) {
            let [lo, hi] = self.lpv.xi_range;
            return Some(format!("outside {lo:.2}..{hi:.2}, the shapes the controller's model covers"));
        }
        // A longer span only lowers the stall speed: the margin is a shortening's question.
        if target >= obs.xi {
            return None;
        }
        let shortest = target;
        let margin = self.setpoints.settings().stall_margin;
        let load = 1.0 / obs.state.bank.cos().max(0.1);
        let stall_mps = sim::stall::stall_speed_1g(&self.aircraft, obs.state.altitude, shortest) * load.sqrt();
        if !obs.on_ground && obs.state.airspeed < margin * stall_mps {
            return Some(format!(
                "xi {shortest:.2} stalls at {stall_mps:.1} m/s here, {:.1} m/s is inside the {margin} margin",
                obs.state.airspeed
            ));
        }
        if !obs.on_ground {
            if let Err(e) = self.setpoints.check_morph(&self.aircraft, obs.xi, target) {
                return Some(e.to_string());
            }
        }
        None
    }

    /// A STATUSTEXT when the reason has changed, at most every [`REASON_NOTICE_S`].
    fn say_morph_reason(&mut self, time_s: f64) {
        let reason = self.morph.status.reason;
        let due = match self.morph.said {
            Some((said, at)) => said != reason && time_s - at >= REASON_NOTICE_S,
            None => true,
        };
        // A hold has its own warning.
        if due && reason != MorphReason::Held {
            self.morph.said = Some((reason, time_s));
            let text = format!("Morph auto: xi {:.2} for {}", self.morph.status.target_xi, reason.as_str());
            self.notify(Severity::Info, text);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_long_wing_stalls_slowest() {
        let a = Aircraft::default_aircraft();
        let xi = lowest_stall_xi(&a, 488.0);
        assert!(xi > 0.9, "{xi}");
    }
}
