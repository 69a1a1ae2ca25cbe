//! The battery monitor and its failsafe, as ArduPilot's `AP_BattMonitor`.
//!
//! The monitor reads the pack's voltage, current and charge used
//! ([`sim::propulsion::BatteryReading`]) at [`BATTERY_CHECK_PERIOD_S`] and
//! classifies it as ArduPilot's backend does:
//! - a voltage below `BATT_CRT_VOLT` (`BATT_LOW_VOLT`) for longer than
//!   `BATT_LOW_TIMER` s is critical (low); a timer of 0 turns the voltage checks off;
//! - a charge left, capacity minus used, below `BATT_CRT_MAH` (`BATT_LOW_MAH`)
//!   is critical (low) at once (`BATT_MONITOR` 4, which measures the current);
//! - critical is checked before low, a threshold of 0 is off.
//!
//! The failsafe only rises (none, low, critical) and only while armed; each rise
//! sends ArduPilot's WARNING "Battery 1 is low 10.50V used 1200 mAh" and maps
//! its action (`BATT_FS_LOW_ACT`, `BATT_FS_CRT_ACT`) to a priority, ArduPlane's
//! order terminate, parachute, QLAND, land, RTL, none: an action is taken only
//! when it is at least as severe as the last one taken.
//!
//! `BATT_FS_VOLTSRC` 1 reads the sag-compensated voltage, ArduPilot's resting
//! estimate `V + I R` with R estimated online from how the voltage moves with the
//! current (its two time constants, [`RESISTANCE_TC_FILTER_S`] and
//! [`RESISTANCE_RATE`]).

use interface::{names, BatteryFailsafe, ParamTable};
use sim::propulsion::BatteryReading;

/// How often the monitor reads the pack, s (ArduPlane's 10 Hz battery task).
pub const BATTERY_CHECK_PERIOD_S: f64 = 0.1;

/// Time constant of the voltage and current filters of the resistance estimate, s.
pub const RESISTANCE_TC_FILTER_S: f64 = 0.5;

/// Gain of the resistance estimate per unit of relative current change.
pub const RESISTANCE_RATE: f64 = 0.1;

/// ArduPlane's failsafe actions (`Failsafe_Action`), the values of `BATT_FS_*_ACT`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailsafeAction {
    /// Flag the failsafe, change nothing (0; also 5, parachute, which morphsim lacks).
    None,
    /// RTL (1).
    Rtl,
    /// Land: AUTO from the mission's DO_LAND_START, else RTL (2; also 4 QLAND and
    /// 6 loiter-to-QLAND, which fall through to it on a plane without VTOL motors).
    Land,
    /// Terminate: without ArduPilot's advanced failsafe, disarm (3).
    Terminate,
}

impl FailsafeAction {
    pub fn from_param(value: f64) -> Self {
        match value.round() as i64 {
            1 => Self::Rtl,
            2 | 4 | 6 => Self::Land,
            3 => Self::Terminate,
            _ => Self::None,
        }
    }

    /// Index in ArduPlane's priority list (lower is more severe).
    fn priority(self) -> u8 {
        match self {
            Self::Terminate => 0,
            Self::Land => 3,
            Self::Rtl => 4,
            Self::None => 5,
        }
    }
}

pub use interface::battery::MonitorKind;

/// The monitor's parameters, read from the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatterySettings {
    pub kind: MonitorKind,
    pub low_voltage_v: f64,
    pub low_mah: f64,
    pub critical_voltage_v: f64,
    pub critical_mah: f64,
    pub low_action: FailsafeAction,
    pub critical_action: FailsafeAction,
    pub low_timer_s: f64,
    pub sag_compensated: bool,
    pub arm_voltage_v: f64,
    pub arm_mah: f64,
}

impl BatterySettings {
    pub fn from_params(params: &ParamTable) -> Self {
        let get = |name| params.get(name).unwrap_or(0.0);
        Self {
            kind: MonitorKind::from_param(get(names::BATT_MONITOR)),
            low_voltage_v: get(names::BATT_LOW_VOLT),
            low_mah: get(names::BATT_LOW_MAH),
            critical_voltage_v: get(names::BATT_CRT_VOLT),
            critical_mah: get(names::BATT_CRT_MAH),
            low_action: FailsafeAction::from_param(get(names::BATT_FS_LOW_ACT)),
            critical_action: FailsafeAction::from_param(get(names::BATT_FS_CRT_ACT)),
            low_timer_s: get(names::BATT_LOW_TIMER),
            sag_compensated: get(names::BATT_FS_VOLTSRC).round() as i64 == 1,
            arm_voltage_v: get(names::BATT_ARM_VOLT),
            arm_mah: get(names::BATT_ARM_MAH),
        }
    }
}

/// Which thresholds the pack is under now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Under {
    low_voltage: bool,
    low_capacity: bool,
    critical_voltage: bool,
    critical_capacity: bool,
}

/// A rise of the failsafe: the text to send and the action to take (None when a
/// more severe action was taken before).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FailsafeEvent {
    pub level: BatteryFailsafe,
    pub voltage_v: f64,
    pub consumed_mah: f64,
    pub action: Option<FailsafeAction>,
}

impl FailsafeEvent {
    /// ArduPilot's text (WARNING).
    pub fn text(&self) -> String {
        let kind = if self.level == BatteryFailsafe::Critical { "critical" } else { "low" };
        format!("Battery 1 is {kind} {:.2}V used {:.0} mAh", self.voltage_v, self.consumed_mah)
    }
}

/// The monitor's state between reads (no allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryMonitor {
    failsafe: BatteryFailsafe,
    low_voltage_since_s: Option<f64>,
    critical_voltage_since_s: Option<f64>,
    /// Priority of the most severe action taken.
    highest_priority: u8,
    next_check_s: f64,
    resistance: ResistanceEstimate,
}

impl Default for BatteryMonitor {
    fn default() -> Self {
        Self {
            failsafe: BatteryFailsafe::None,
            low_voltage_since_s: None,
            critical_voltage_since_s: None,
            highest_priority: u8::MAX,
            next_check_s: f64::NEG_INFINITY,
            resistance: ResistanceEstimate::default(),
        }
    }
}

impl BatteryMonitor {
    /// The failsafe reached (it stays until restart, as ArduPilot's).
    pub fn failsafe(&self) -> BatteryFailsafe {
        self.failsafe
    }

    /// Reads the pack at `time_s` when a check is due; returns the failsafe's rise.
    pub fn update(
        &mut self,
        settings: &BatterySettings,
        reading: &BatteryReading,
        time_s: f64,
        armed: bool,
    ) -> Option<FailsafeEvent> {
        if settings.kind == MonitorKind::Off || time_s < self.next_check_s {
            return None;
        }
        let dt = if self.next_check_s.is_finite() { time_s - self.next_check_s + BATTERY_CHECK_PERIOD_S } else { 0.0 };
        self.next_check_s = time_s + BATTERY_CHECK_PERIOD_S - 1e-9;
        self.resistance.update(reading, dt, settings.kind == MonitorKind::VoltageAndCurrent);
        if !armed {
            return None;
        }
        let level = self.level(settings, reading, time_s);
        if level <= self.failsafe {
            return None;
        }
        self.failsafe = level;
        let action = if level == BatteryFailsafe::Critical { settings.critical_action } else { settings.low_action };
        let take = action.priority() <= self.highest_priority;
        if take {
            self.highest_priority = action.priority();
        }
        Some(FailsafeEvent {
            level,
            voltage_v: reading.voltage_v,
            consumed_mah: reading.consumed_mah,
            action: take.then_some(action),
        })
    }

    /// ArduPilot's `update_failsafes`: the voltage checks through their timer.
    fn level(&mut self, settings: &BatterySettings, reading: &BatteryReading, time_s: f64) -> BatteryFailsafe {
        let under = self.under(settings, reading);
        let timed = |since: &mut Option<f64>, under: bool| {
            if !under {
                *since = None;
                return false;
            }
            let start = *since.get_or_insert(time_s);
            settings.low_timer_s > 0.0 && time_s - start > settings.low_timer_s
        };
        if timed(&mut self.critical_voltage_since_s, under.critical_voltage) || under.critical_capacity {
            return BatteryFailsafe::Critical;
        }
        if timed(&mut self.low_voltage_since_s, under.low_voltage) || under.low_capacity {
            return BatteryFailsafe::Low;
        }
        BatteryFailsafe::None
    }

    fn under(&self, settings: &BatterySettings, reading: &BatteryReading) -> Under {
        let voltage = if settings.sag_compensated { self.resistance.resting_v(reading) } else { reading.voltage_v };
        let below_v = |threshold: f64| voltage > 0.0 && threshold > 0.0 && voltage < threshold;
        let current = settings.kind == MonitorKind::VoltageAndCurrent;
        let left_mah = reading.capacity_mah - reading.consumed_mah;
        let below_mah = |threshold: f64| current && threshold > 0.0 && left_mah < threshold;
        Under {
            low_voltage: below_v(settings.low_voltage_v),
            low_capacity: below_mah(settings.low_mah),
            critical_voltage: below_v(settings.critical_voltage_v),
            critical_capacity: below_mah(settings.critical_mah),
        }
    }

    /// ArduPilot's battery arming check: the first reason not to arm, as its text
    /// ("Battery 1 low voltage failsafe"), or None.
    pub fn arming_check(&self, settings: &BatterySettings, reading: &BatteryReading) -> Option<&'static str> {
        if settings.kind == MonitorKind::Off {
            return None;
        }
        if self.failsafe != BatteryFailsafe::None {
            return Some("Battery failsafe");
        }
        let under = self.under(settings, reading);
        let current = settings.kind == MonitorKind::VoltageAndCurrent;
        let left_mah = reading.capacity_mah - reading.consumed_mah;
        let checks = [
            (
                settings.arm_voltage_v > 0.0 && reading.voltage_v < settings.arm_voltage_v,
                "Battery 1 below minimum arming voltage",
            ),
            (current && settings.arm_mah > 0.0 && left_mah < settings.arm_mah, "Battery 1 below minimum arming capacity"),
            (under.low_voltage, "Battery 1 low voltage failsafe"),
            (under.low_capacity, "Battery 1 low capacity failsafe"),
            (under.critical_voltage, "Battery 1 critical voltage failsafe"),
            (under.critical_capacity, "Battery 1 critical capacity failsafe"),
            (
                settings.critical_mah > 0.0 && settings.low_mah > 0.0 && settings.low_mah < settings.critical_mah,
                "Battery 1 capacity failsafe critical >= low",
            ),
            (
                settings.critical_voltage_v > 0.0
                    && settings.low_voltage_v > 0.0
                    && settings.low_voltage_v < settings.critical_voltage_v,
                "Battery 1 voltage failsafe critical >= low",
            ),
        ];
        checks.into_iter().find(|(failed, _)| *failed).map(|(_, text)| text)
    }
}

/// ArduPilot's online estimate of the pack's resistance, for the resting voltage.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct ResistanceEstimate {
    resistance_ohm: f64,
    voltage_filt_v: f64,
    current_filt_a: f64,
    current_max_a: f64,
    voltage_ref_v: f64,
    current_ref_a: f64,
    started: bool,
}

impl ResistanceEstimate {
    fn update(&mut self, r: &BatteryReading, dt: f64, has_current: bool) {
        if !self.started {
            *self = Self { voltage_filt_v: r.voltage_v, current_filt_a: r.current_a, started: true, ..*self };
        }
        if !has_current || r.current_a <= 0.0 {
            return;
        }
        self.current_max_a = self.current_max_a.max(r.current_a);
        let delta_a = r.current_a - self.current_filt_a;
        if delta_a == 0.0 {
            return;
        }
        if r.voltage_v > self.voltage_ref_v {
            self.voltage_ref_v = r.voltage_v;
            self.current_ref_a = r.current_a;
        }
        let filt = (dt / (dt + RESISTANCE_TC_FILTER_S)).clamp(0.0, 0.5);
        let rate = (RESISTANCE_RATE * (delta_a / self.current_max_a).abs()).min(1.0);
        let estimate = -(r.voltage_v - self.voltage_filt_v) / delta_a;
        if estimate > 0.0 {
            self.resistance_ohm = self.resistance_ohm * (1.0 - rate) + estimate * rate;
        }
        if self.voltage_ref_v > r.voltage_v && r.current_a > self.current_ref_a {
            let max = (self.voltage_ref_v - r.voltage_v) / (r.current_a - self.current_ref_a);
            self.resistance_ohm = self.resistance_ohm.min(max);
        }
        self.voltage_filt_v = self.voltage_filt_v * (1.0 - filt) + r.voltage_v * filt;
        self.current_filt_a = self.current_filt_a * (1.0 - filt) + r.current_a * filt;
    }

    /// The voltage without the sag, never below the raw one.
    fn resting_v(&self, r: &BatteryReading) -> f64 {
        r.voltage_v.max(r.voltage_v + r.current_a * self.resistance_ohm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> BatterySettings {
        BatterySettings::from_params(&ParamTable::with_defaults())
    }

    fn reading(voltage_v: f64, consumed_mah: f64) -> BatteryReading {
        BatteryReading { voltage_v, current_a: 10.0, consumed_mah, capacity_mah: 3300.0, ..Default::default() }
    }

    /// Steps the monitor every check period from `from_s` to `to_s`, returning the events.
    fn run(m: &mut BatteryMonitor, s: &BatterySettings, r: &BatteryReading, from_s: f64, to_s: f64) -> Vec<(f64, FailsafeEvent)> {
        let mut out = Vec::new();
        let mut t = from_s;
        while t <= to_s + 1e-9 {
            out.extend(m.update(s, r, t, true).map(|e| (t, e)));
            t += BATTERY_CHECK_PERIOD_S;
        }
        out
    }

    #[test]
    fn the_defaults_are_arduplane_sitls_and_never_trigger() {
        let s = settings();
        assert_eq!(s.kind, MonitorKind::VoltageAndCurrent);
        assert_eq!((s.low_timer_s, s.low_action, s.critical_action), (10.0, FailsafeAction::None, FailsafeAction::None));
        let mut m = BatteryMonitor::default();
        assert!(run(&mut m, &s, &reading(0.1, 1e9), 0.0, 60.0).is_empty());
        assert_eq!(m.arming_check(&s, &reading(0.1, 1e9)), None);
    }

    #[test]
    fn a_low_voltage_triggers_after_the_timer_with_arduplanes_text() {
        let s = BatterySettings { low_voltage_v: 10.5, low_action: FailsafeAction::Rtl, ..settings() };
        let mut m = BatteryMonitor::default();
        let events = run(&mut m, &s, &reading(10.4, 1200.0), 0.0, 20.0);
        assert_eq!(events.len(), 1, "{events:?}");
        let (t, e) = events[0];
        assert!(t > 10.0 && t < 10.0 + 2.0 * BATTERY_CHECK_PERIOD_S, "{t}");
        assert_eq!(e.text(), "Battery 1 is low 10.40V used 1200 mAh");
        assert_eq!((e.level, e.action), (BatteryFailsafe::Low, Some(FailsafeAction::Rtl)));
        assert_eq!(m.failsafe(), BatteryFailsafe::Low);
        // A recovered voltage before the timer resets it.
        let mut m = BatteryMonitor::default();
        assert!(run(&mut m, &s, &reading(10.4, 0.0), 0.0, 9.0).is_empty());
        assert!(run(&mut m, &s, &reading(11.0, 0.0), 9.1, 9.1).is_empty());
        assert!(run(&mut m, &s, &reading(10.4, 0.0), 9.2, 19.0).is_empty());
        // BATT_LOW_TIMER 0 turns the voltage checks off.
        let mut m = BatteryMonitor::default();
        assert!(run(&mut m, &BatterySettings { low_timer_s: 0.0, ..s }, &reading(10.4, 0.0), 0.0, 60.0).is_empty());
    }

    #[test]
    fn capacity_is_immediate_critical_comes_first_and_actions_only_rise() {
        let s = BatterySettings {
            low_mah: 1000.0,
            critical_mah: 500.0,
            low_action: FailsafeAction::Land,
            critical_action: FailsafeAction::Rtl,
            ..settings()
        };
        let mut m = BatteryMonitor::default();
        let e = m.update(&s, &reading(12.0, 2400.0), 0.0, true).unwrap();
        assert_eq!((e.level, e.action), (BatteryFailsafe::Low, Some(FailsafeAction::Land)));
        // Critical after a land: RTL is less severe, so only the text.
        let e = m.update(&s, &reading(12.0, 2900.0), 0.1, true).unwrap();
        assert_eq!((e.level, e.action), (BatteryFailsafe::Critical, None));
        assert_eq!(e.text(), "Battery 1 is critical 12.00V used 2900 mAh");
        assert!(m.update(&s, &reading(12.0, 3000.0), 0.2, true).is_none(), "it stays critical");
        // Straight to critical.
        let mut m = BatteryMonitor::default();
        assert_eq!(m.update(&s, &reading(12.0, 3000.0), 0.0, true).unwrap().level, BatteryFailsafe::Critical);
        // Voltage only: no capacity checks; disarmed: no failsafe; off: nothing.
        let mut m = BatteryMonitor::default();
        assert!(m.update(&BatterySettings { kind: MonitorKind::Voltage, ..s }, &reading(12.0, 3000.0), 0.0, true).is_none());
        assert!(m.update(&s, &reading(12.0, 3000.0), 0.1, false).is_none());
        assert!(m.update(&BatterySettings { kind: MonitorKind::Off, ..s }, &reading(12.0, 3000.0), 0.2, true).is_none());
    }

    #[test]
    fn arming_checks_give_arduplanes_reasons() {
        let s = settings();
        let m = BatteryMonitor::default();
        let r = reading(12.0, 3000.0);
        let with = |s: BatterySettings| m.arming_check(&s, &r);
        assert_eq!(with(BatterySettings { arm_voltage_v: 12.5, ..s }), Some("Battery 1 below minimum arming voltage"));
        assert_eq!(with(BatterySettings { arm_mah: 500.0, ..s }), Some("Battery 1 below minimum arming capacity"));
        assert_eq!(with(BatterySettings { low_voltage_v: 12.5, ..s }), Some("Battery 1 low voltage failsafe"));
        assert_eq!(with(BatterySettings { critical_mah: 500.0, ..s }), Some("Battery 1 critical capacity failsafe"));
        assert_eq!(
            with(BatterySettings { low_voltage_v: 10.0, critical_voltage_v: 11.0, ..s }),
            Some("Battery 1 voltage failsafe critical >= low")
        );
        assert_eq!(with(s), None);
    }

    #[test]
    fn the_resting_estimate_removes_the_sag() {
        // A pack of 12.6 V open-circuit and 0.05 ohm, the current stepping between 5 and 40 A.
        let (u_oc, r_ohm) = (12.6, 0.05);
        let mut est = ResistanceEstimate::default();
        let mut last = BatteryReading::default();
        for i in 0..600 {
            let current_a = if (i / 20) % 2 == 0 { 5.0 } else { 40.0 };
            last = BatteryReading { voltage_v: u_oc - current_a * r_ohm, current_a, ..Default::default() };
            est.update(&last, BATTERY_CHECK_PERIOD_S, true);
        }
        let sag = u_oc - last.voltage_v;
        let left = u_oc - est.resting_v(&last);
        assert!(left.abs() < 0.2 * sag, "resistance {} ohm, sag {sag} V, left {left} V", est.resistance_ohm);
    }
}
