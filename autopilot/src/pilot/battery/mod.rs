//! The battery failsafe's actions, as ArduPlane's `handle_battery_failsafe`
//! (the monitor itself is [`monitor`]):
//!
//! - RTL: RTL, unless a landing is under way (a committed landing is never stopped);
//! - land: in AUTO already past the mission's DO_LAND_START, the mission goes on;
//!   else AUTO from the DO_LAND_START; without one, as RTL;
//! - terminate: disarmed (ArduPlane without its advanced failsafe);
//! - none: only the text and the failsafe flag (HEARTBEAT CRITICAL,
//!   BATTERY_STATUS charge state).
//!
//! The monitor runs in every mode, in the air and on the ground, while armed; the
//! arming check refuses to arm below a threshold with ArduPlane's "Arm: ..." text.

pub mod monitor;

use super::*;
use monitor::{BatterySettings, FailsafeAction};

impl Autopilot {
    /// Reads the battery and carries out the failsafe's action on a rise.
    pub(super) fn watch_battery(&mut self, obs: &Observation) {
        let settings = BatterySettings::from_params(&self.params);
        let Some(event) = self.battery.update(&settings, &obs.battery, obs.time_s, self.armed) else {
            return;
        };
        self.notify(Severity::Warning, event.text());
        let outcome = match event.action {
            None | Some(FailsafeAction::None) => return,
            Some(FailsafeAction::Terminate) => self.arm(false, true, obs),
            Some(FailsafeAction::Land) => self.battery_land(obs),
            Some(FailsafeAction::Rtl) => self.battery_rtl(obs),
        };
        if let Some(why) = outcome.reason() {
            let text = format!("Battery failsafe action refused: {why}");
            self.notify(Severity::Critical, text);
        }
    }

    fn battery_rtl(&mut self, obs: &Observation) -> CommandOutcome {
        if self.landing.is_some() || self.mode == FlightMode::Rtl {
            return CommandOutcome::Accepted;
        }
        self.set_mode(FlightMode::Rtl, obs)
    }

    fn battery_land(&mut self, obs: &Observation) -> CommandOutcome {
        if self.landing.is_some() {
            return CommandOutcome::Accepted;
        }
        match self.nav.mission.landing_sequence() {
            Some(seq) if self.mode == FlightMode::Auto && self.nav.mission.current_item() >= seq => CommandOutcome::Accepted,
            Some(_) => self.go_to_landing_sequence(obs),
            None => self.battery_rtl(obs),
        }
    }

    /// The battery failsafe reached (none, low, critical).
    pub fn battery_failsafe(&self) -> BatteryFailsafe {
        self.battery.failsafe()
    }

    /// ArduPlane's battery arming check: why not to arm now (None: armable).
    pub(super) fn battery_arming_check(&self, obs: &Observation) -> Option<&'static str> {
        self.battery.arming_check(&BatterySettings::from_params(&self.params), &obs.battery)
    }
}
