//! ArduPlane's arming checks (`AP_Arming_Plane`), run on an arm that is not forced
//! (MAVLink's 21196 forces it, as ArduPilot's does) unless `ARMING_CHECK` is 0:
//!
//! - the battery (`ARMING_CHECK` bit 1 all, or 256): below `BATT_ARM_VOLT`,
//!   `BATT_ARM_MAH` or a failsafe threshold, or a failsafe already reached
//!   ([`crate::pilot::battery::monitor::BatteryMonitor::arming_check`]);
//! - the fence: an enabled fence the aircraft is outside of ("Vehicle breaching
//!   Polygon fence"), or `FENCE_ALT_MAX` below `FENCE_ALT_MIN`;
//! - the mission: a DO_LAND_START while `RTL_AUTOLAND` is 0 ("DO_LAND_START set
//!   and RTL_AUTOLAND disabled": an RTL would not use the landing); in its landing
//!   sequence with no takeoff next ("In landing sequence": after a landing, upload a
//!   mission that starts with NAV_TAKEOFF or make a NAV_TAKEOFF the current item).
//!
//! The refusal is ArduPlane's text after "Arm: ".
//!
//! `RTL_AUTOLAND` 1 makes RTL fly the landing sequence once it reaches home, 2 at
//! once (AUTO from the DO_LAND_START).

use super::*;
use interface::ArmingCheck;

/// `ARMING_CHECK`'s bits that select the checks here (ArduPilot's `AP_Arming::Check`).
const CHECK_ALL: i64 = 1;
const CHECK_BATTERY: i64 = 256;

/// `RTL_AUTOLAND`'s values.
const RTL_AUTOLAND_AT_HOME: i64 = 1;
const RTL_AUTOLAND_IMMEDIATE: i64 = 2;

/// How often the checks run while disarmed, s (ArduPlane's 1 Hz task).
const PREARM_PERIOD_S: f64 = 1.0;

/// The periodic checks' last result.
#[derive(Debug, Clone, Copy, Default)]
pub(in crate::pilot) struct PrearmState {
    checked_at_s: Option<f64>,
    pub(super) failing: Option<ArmingCheck>,
}

impl Autopilot {
    /// Why an arm is refused (None: it may arm).
    pub(super) fn arming_refusal(&mut self, force: bool, obs: &Observation) -> Option<ArmingCheck> {
        let checks = self.params.read(names::ARMING_CHECK) as i64;
        if force || checks == 0 {
            return None;
        }
        if checks & (CHECK_ALL | CHECK_BATTERY) != 0 {
            if let Some(why) = self.battery_arming_check(obs) {
                return Some(ArmingCheck::Battery(why));
            }
        }
        let get = |name| self.params.get(name).unwrap_or(0.0);
        if get(names::FENCE_ENABLE) != 0.0 && get(names::FENCE_ALT_MAX) < get(names::FENCE_ALT_MIN) {
            return Some(ArmingCheck::FenceAltitudes);
        }
        let here = Ne::new(obs.state.north, obs.state.east);
        let fences = self.outside_fences(here, Some(obs.state.altitude));
        if fences != 0 {
            return Some(ArmingCheck::FenceBreach { fences });
        }
        if self.rtl_autoland() == 0 && self.nav.mission.landing_sequence().is_some() {
            return Some(ArmingCheck::LandStartWithoutAutoland);
        }
        if self.nav.mission.in_landing_sequence_without_takeoff() {
            return Some(ArmingCheck::InLandingSequence);
        }
        None
    }

    /// Runs the arming checks once a second of simulation time while disarmed, as
    /// ArduPilot's `AP_Arming::update` does (armed: they pass).
    pub(in crate::pilot) fn update_prearm(&mut self, obs: &Observation) {
        if self.armed {
            self.prearm.failing = None;
            return;
        }
        if self.prearm.checked_at_s.is_some_and(|t| obs.time_s - t < PREARM_PERIOD_S && obs.time_s >= t) {
            return;
        }
        self.prearm.checked_at_s = Some(obs.time_s);
        self.prearm.failing = self.arming_refusal(false, obs);
    }

    /// The arming check failing at the last check (None: armable, or armed).
    pub fn prearm_failure(&self) -> Option<ArmingCheck> {
        self.prearm.failing
    }

    fn rtl_autoland(&self) -> i64 {
        self.params.read(names::RTL_AUTOLAND).round() as i64
    }

    /// RTL flies the landing sequence now (`RTL_AUTOLAND`; `at_home`: RTL has reached
    /// home). Returns the outcome when it does.
    pub(in crate::pilot) fn rtl_autoland_now(&mut self, at_home: bool, obs: &Observation) -> Option<CommandOutcome> {
        let wanted = if at_home { RTL_AUTOLAND_AT_HOME } else { RTL_AUTOLAND_IMMEDIATE };
        if self.rtl_autoland() != wanted || self.nav.mission.landing_sequence().is_none() || obs.on_ground {
            return None;
        }
        Some(self.go_to_landing_sequence(obs))
    }

    /// RTL has reached home: the landing sequence with `RTL_AUTOLAND` 1.
    pub(in crate::pilot) fn rtl_autoland_at_home(&mut self, obs: &Observation) {
        if let Some(why) = self.rtl_autoland_now(true, obs).as_ref().and_then(CommandOutcome::reason) {
            let text = format!("RTL_AUTOLAND refused: {why}");
            self.notify(Severity::Warning, text);
        }
    }
}
