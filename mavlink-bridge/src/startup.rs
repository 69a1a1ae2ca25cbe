//! ArduPlane's start-up on the runway under its identity: the boot texts, the HEARTBEAT
//! while it initialises, the GPS fix, home, the EKF converging and the arming refusals
//! until its checks pass. Pure: a function of simulation time.
//!
//! The milestones are ArduPlane SITL's, measured from boot in simulated seconds
//! (`../shared/ardupilot-plane-side-by-side.md`, part a, V4.7.0-dev at 90700977):
//! the first HEARTBEAT INITIALISING (custom_mode 16, base_mode 17, system_status 2),
//! GPS_RAW_INT fix_type 0 until 9.5 s, HOME_POSITION from 10 s, EKF_STATUS_REPORT 1024
//! (UNINITIALIZED) to 11.5 s, 0 at 11.5 s, 167 at 12.5 s and 831 at 20.5 s ("EKF3 IMU0
//! is using GPS"), PREARM unhealthy in SYS_STATUS until the checks pass. A wait other
//! than ArduPlane's scales every milestone by the same factor.
//!
//! The texts are the ones of ArduPilot's that make sense for this vehicle (one GPS,
//! one IMU, EKF3), in ArduPilot's wording and order (`Plane::startup_ground` "Ground
//! start"; `AP_Vehicle::setup` "ArduPilot Ready"; AP_GPS's detection; NavEKF3's
//! initialised, tilt and yaw alignment, origin and GPS texts; AP_AHRS's "EKF3 active";
//! AP_Baro's "Field Elevation Set"), each at the measured milestone it belongs to. Left
//! out: the INS calibration, RC failsafe, EKF2, second-IMU and board texts of SITL's
//! simulated hardware. The version banner is sent with AUTOPILOT_VERSION, not at boot.
//!
//! Arming refusals are AP_Arming's `Arm: ` texts (CRITICAL), every failing check in
//! its order (INS/AHRS before GPS). The arm SITL refused at 14 s said "Arm: Gyros
//! inconsistent", a check of SITL's two simulated IMUs this vehicle does not have; the
//! AHRS reason is given instead.
//!
//! The periodic `PreArm: ` texts are [`PrearmReport`]'s: AP_Arming runs its checks at
//! 1 Hz while disarmed and shows every failing one (CRITICAL) every 30 s
//! (PREARM_DISPLAY_PERIOD) from boot, and at once (at least 4 s after the last display)
//! when they go from passing to failing, as on a mission upload with a DO_LAND_START
//! while RTL_AUTOLAND is 0. With ArduPlane's wait the start-up's checks pass at 20.5 s,
//! before the first display at 30 s, so only the vehicle's own checks are shown then.

use mavlink::dialects::ardupilotmega::EkfStatusFlags;

/// ArduPlane SITL's wait, s of simulation time: its EKF reports the full solution
/// (flags 831) at 20.5 s after boot, and its checks pass from then.
pub const ARDUPLANE_WAIT_S: f64 = 20.5;

/// The milestones in ArduPlane's seconds after boot (module docs).
/// INITIALISING: the measurements record the first HEARTBEAT only; it lasts one
/// heartbeat period (1 s at ArduPilot's 1 Hz).
const BOOT_END_S: f64 = 1.0;
const GPS_FIX_S: f64 = 9.5;
const HOME_SET_S: f64 = 10.0;
const EKF_STARTED_S: f64 = 11.5;
const EKF_ATTITUDE_S: f64 = 12.5;
const EKF_USING_GPS_S: f64 = ARDUPLANE_WAIT_S;

/// A boot text: fixed, or "Field Elevation Set" with the home altitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BootText {
    Fixed(&'static str),
    FieldElevation,
}

impl BootText {
    /// The text sent, `home_amsl_m` the home altitude (AP_Baro rounds it to a metre).
    pub fn render(self, home_amsl_m: f64) -> String {
        match self {
            BootText::Fixed(s) => s.to_owned(),
            BootText::FieldElevation => format!("Field Elevation Set: {:.0}m", home_amsl_m),
        }
    }
}

/// The boot texts (all INFO, as ArduPilot sends them) at their ArduPlane time.
const BOOT_TEXTS: [(f64, BootText); 10] = [
    (0.0, BootText::Fixed("Ground start")),
    (BOOT_END_S, BootText::Fixed("ArduPilot Ready")),
    // fix_type 0 is NO_GPS: the receiver is detected with its fix.
    (GPS_FIX_S, BootText::Fixed("GPS 1: detected u-blox")),
    (EKF_STARTED_S, BootText::Fixed("EKF3 IMU0 initialised")),
    (EKF_ATTITUDE_S, BootText::Fixed("EKF3 IMU0 tilt alignment complete")),
    (EKF_ATTITUDE_S, BootText::Fixed("EKF3 IMU0 MAG0 initial yaw alignment complete")),
    (EKF_ATTITUDE_S, BootText::Fixed("AHRS: EKF3 active")),
    (EKF_USING_GPS_S, BootText::Fixed("EKF3 IMU0 origin set")),
    (EKF_USING_GPS_S, BootText::FieldElevation),
    (EKF_USING_GPS_S, BootText::Fixed("EKF3 IMU0 is using GPS")),
];

/// AP_Arming's reason while the EKF has no solution (NavEKF3's via AP_AHRS).
const AHRS_REASON: &str = "AHRS: EKF3 still initialising";
/// AP_Arming's GPS check before a 3D fix.
const GPS_REASON: &str = "GPS 1: Bad fix";

/// AP_Arming's periodic display of failing checks, s (PREARM_DISPLAY_PERIOD).
const PREARM_DISPLAY_PERIOD_S: f64 = 30.0;
/// The shortest gap before a display on checks that have just started failing, s.
const PREARM_IMMEDIATE_GAP_S: f64 = 4.0;
/// AP_Arming::update's rate: once a second.
const PREARM_UPDATE_PERIOD_S: f64 = 1.0;

/// What the start-up shows at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartupState {
    /// HEARTBEAT INITIALISING (custom_mode 16, system_status CALIBRATING).
    pub initialising: bool,
    /// GPS_RAW_INT has its 3D fix (before: fix_type NO_GPS, no satellites, and no GPS
    /// in SYS_STATUS).
    pub gps_fix: bool,
    /// Home is set: HOME_POSITION is sent.
    pub home_set: bool,
    /// EKF_STATUS_REPORT flags; `None`: the full solution.
    pub ekf_flags: Option<EkfStatusFlags>,
    /// The arming checks pass (SYS_STATUS's PREARM healthy).
    pub armable: bool,
}

impl StartupState {
    /// Started: nothing left to wait for.
    pub const READY: Self = Self { initialising: false, gps_fix: true, home_set: true, ekf_flags: None, armable: true };
}

/// ArduPlane's start-up stretched to a wait of `wait_s` (0: none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Startup {
    wait_s: f64,
}

impl Startup {
    pub fn new(wait_s: f64) -> Self {
        Self { wait_s: if wait_s.is_finite() { wait_s.max(0.0) } else { 0.0 } }
    }

    /// ArduPlane time `s` on this start-up's clock.
    fn at(&self, s: f64) -> f64 {
        s * self.wait_s / ARDUPLANE_WAIT_S
    }

    /// The state at simulation time `time_s`; an aircraft that has armed or flown has
    /// started whatever the clock says.
    pub fn state(&self, time_s: f64, armed_or_flying: bool) -> StartupState {
        if self.wait_s <= 0.0 || armed_or_flying || time_s >= self.wait_s {
            return StartupState::READY;
        }
        use EkfStatusFlags as E;
        let ekf = if time_s < self.at(EKF_STARTED_S) {
            E::EKF_UNINITIALIZED
        } else if time_s < self.at(EKF_ATTITUDE_S) {
            E::empty()
        } else {
            // 167: attitude, velocities and height, holding a constant position.
            E::EKF_ATTITUDE | E::EKF_VELOCITY_HORIZ | E::EKF_VELOCITY_VERT | E::EKF_POS_VERT_ABS | E::EKF_CONST_POS_MODE
        };
        StartupState {
            initialising: time_s < self.at(BOOT_END_S),
            gps_fix: time_s >= self.at(GPS_FIX_S),
            home_set: time_s >= self.at(HOME_SET_S),
            ekf_flags: Some(ekf),
            armable: false,
        }
    }

    /// The boot texts, in order, with the simulation time each is due (none without a
    /// wait).
    pub fn texts(&self) -> impl Iterator<Item = (f64, BootText)> + '_ {
        let n = if self.wait_s > 0.0 { BOOT_TEXTS.len() } else { 0 };
        BOOT_TEXTS[..n].iter().map(|&(s, text)| (self.at(s), text))
    }

    /// The start-up's failing checks at `time_s`, in AP_Arming's order, as the reasons
    /// after "Arm: " or "PreArm: " (empty: they pass).
    pub fn failing_checks(&self, time_s: f64, armed_or_flying: bool) -> &'static [&'static str] {
        let state = self.state(time_s, armed_or_flying);
        match (state.armable, state.gps_fix) {
            (true, _) => &[],
            (false, true) => &[AHRS_REASON],
            (false, false) => &[AHRS_REASON, GPS_REASON],
        }
    }
}

/// When AP_Arming shows its failing checks as `PreArm: ` texts (module docs). Fed the
/// checks' result at every telemetry snapshot; it runs them once a second as ArduPilot.
#[derive(Debug, Clone, Copy, Default)]
pub struct PrearmReport {
    /// The last update and display, s of simulation time (None: not yet; a display
    /// counts from boot, as `last_prearm_display_ms` starts at 0).
    updated_s: Option<f64>,
    displayed_s: f64,
    passing: bool,
    report_immediately: bool,
}

impl PrearmReport {
    /// One update at `time_s` with the checks `passing` now: whether to show the
    /// failing checks now.
    pub fn update(&mut self, time_s: f64, passing: bool) -> bool {
        if self.updated_s.is_some_and(|t| time_s - t < PREARM_UPDATE_PERIOD_S && time_s >= t) {
            return false;
        }
        self.updated_s = Some(time_s);
        // As AP_Arming::update: the display is decided before this run's checks, from
        // what the last run changed.
        let since_s = time_s - self.displayed_s;
        let display = (self.report_immediately && since_s > PREARM_IMMEDIATE_GAP_S) || since_s > PREARM_DISPLAY_PERIOD_S;
        if display {
            self.report_immediately = false;
            self.displayed_s = time_s;
        }
        if self.passing && !passing {
            self.report_immediately = true;
        }
        self.passing = passing;
        display && !passing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arduplane_wait_follows_the_measured_milestones() {
        let s = Startup::new(ARDUPLANE_WAIT_S);
        let boot = s.state(0.5, false);
        assert!(boot.initialising && !boot.gps_fix && !boot.home_set && !boot.armable);
        assert_eq!(boot.ekf_flags.map(|f| f.bits()), Some(1024));
        let fixed = s.state(9.6, false);
        assert!(!fixed.initialising && fixed.gps_fix && !fixed.home_set);
        assert!(s.state(10.0, false).home_set);
        assert_eq!(s.state(11.6, false).ekf_flags.map(|f| f.bits()), Some(0));
        assert_eq!(s.state(12.6, false).ekf_flags.map(|f| f.bits()), Some(167));
        assert_eq!(s.state(20.5, false), StartupState::READY);
        assert_eq!(s.failing_checks(5.0, false), [AHRS_REASON, GPS_REASON]);
        assert_eq!(s.failing_checks(15.0, false), [AHRS_REASON]);
        assert!(s.failing_checks(21.0, false).is_empty());
        let texts: Vec<String> = s.texts().map(|(_, t)| t.render(584.09)).collect();
        assert_eq!(texts.first().map(String::as_str), Some("Ground start"));
        assert!(texts.contains(&"Field Elevation Set: 584m".to_owned()));
        assert!(s.texts().map(|(t, _)| t).collect::<Vec<_>>().windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn no_wait_is_ready_at_once_and_says_nothing() {
        let s = Startup::new(0.0);
        assert_eq!(s.state(0.0, false), StartupState::READY);
        assert_eq!(s.texts().count(), 0);
        assert!(s.failing_checks(0.0, false).is_empty());
        assert_eq!(Startup::new(f64::NAN).state(0.0, false), StartupState::READY);
    }

    #[test]
    fn a_shorter_wait_scales_every_milestone() {
        let s = Startup::new(ARDUPLANE_WAIT_S / 2.0);
        assert!(!s.state(4.6, false).gps_fix && s.state(4.8, false).gps_fix);
        assert_eq!(s.state(ARDUPLANE_WAIT_S / 2.0, false), StartupState::READY);
        assert_eq!(s.state(1.0, true), StartupState::READY);
    }

    /// Snapshots every 0.1 s of `passing(t)` from `from_s` to `to_s`: the times shown.
    fn displays(report: &mut PrearmReport, from_s: f64, to_s: f64, passing: impl Fn(f64) -> bool) -> Vec<f64> {
        let mut shown = Vec::new();
        let mut t = from_s;
        while t <= to_s {
            if report.update(t, passing(t)) {
                shown.push(t);
            }
            t += 0.1;
        }
        shown
    }

    #[test]
    fn failing_checks_are_shown_every_30_s_from_boot() {
        let mut r = PrearmReport::default();
        let shown = displays(&mut r, 0.0, 95.0, |_| false);
        assert_eq!(shown.len(), 3, "{shown:?}");
        assert!((shown[0] - 30.0).abs() < 1.2 && (shown[1] - shown[0] - 30.0).abs() < 1.2, "{shown:?}");
        // Passing checks are never shown, nor the period's turn that finds them passing.
        let mut r = PrearmReport::default();
        assert!(displays(&mut r, 0.0, 95.0, |_| true).is_empty());
    }

    #[test]
    fn checks_that_start_failing_are_shown_at_once_then_every_30_s() {
        // ArduPlane's wait passes at 20.5 s; a landing mission arrives at 50 s.
        let mut r = PrearmReport::default();
        let shown = displays(&mut r, 0.0, 120.0, |t| (20.5..50.0).contains(&t));
        // None at 30 s (passing then); within about a second of 50 s; then 30 s on.
        assert_eq!(shown.len(), 3, "{shown:?}");
        assert!(shown[0] > 50.0 && shown[0] < 52.1, "{shown:?}");
        assert!((shown[1] - shown[0] - 30.0).abs() < 1.2, "{shown:?}");
    }

    #[test]
    fn a_failure_soon_after_a_display_waits_4_s() {
        let mut r = PrearmReport::default();
        // Failing to 31 s (shown at 30 s), passing to 32 s, failing again.
        let shown = displays(&mut r, 0.0, 40.0, |t| (31.0..32.0).contains(&t));
        assert_eq!(shown.len(), 2, "{shown:?}");
        assert!(shown[1] - shown[0] > 4.0 && shown[1] - shown[0] < 5.5, "{shown:?}");
    }
}
