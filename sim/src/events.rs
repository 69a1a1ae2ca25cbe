//! Typed flight events from the truth state: stall, departure (loss of pitch
//! control) and overspeed. A small pure monitor, allocation-free per observation.
//!
//! ```text
//! let mut monitor = FlightEventMonitor::new(&aircraft, EventSettings::default())?;
//! // each tick, after the plant's step:
//! for event in monitor.observe(plant.state(), plant.xi(), density_kgpm3, dt) { ... }
//! ```
//! [`FlightEventMonitor::observe`] returns at most one event of each kind per
//! call ([`MAX_EVENTS_PER_STEP`] in all), each once, when it starts or ends:
//! - Stall: alpha above the stall angle at the current xi
//!   ([`crate::stall::stall_alpha`]) or below the negative stall angle, for
//!   longer than [`EventSettings::stall_dwell_s`] (0.5 s: about one short-period
//!   cycle of this aircraft, 2.4 rad/s; a gust that crosses the stall angle and
//!   recovers within it is no stall). It ends as soon as alpha is back inside.
//! - Departure: |theta| beyond [`EventSettings::departure_pitch_deg`] at once
//!   (80 deg: the steepest steady climb this aircraft can hold is asin(T/W) =
//!   14 deg, and no mission dives steeper than a few tens of degrees, so 80 deg
//!   means looping or diving vertically), or |q| beyond
//!   [`EventSettings::departure_pitch_rate_dps`] (60 deg/s) sustained for
//!   [`EventSettings::departure_rate_dwell_s`] (0.5 s). A steady pull-up at q
//!   needs a load factor 1 + q V / g: 60 deg/s at 40 m/s is 5.3 g, beyond
//!   both the structure and the lift the wing has (about 1 g at 40 m/s for the
//!   short wing), so a sustained 60 deg/s is rotation the path does not follow:
//!   tumbling. It ends when both are back inside their bounds.
//! - Overspeed: the equivalent airspeed, in the day's density, above the
//!   aircraft's never-exceed speed ([`Aircraft::never_exceed_eas_mps`]) at once (a structural limit has no
//!   dwell); it ends when back below.
//!
//! Ground contact (liftoff, touchdown, a hard touchdown) is found by the plant
//! ([`crate::ground`]) and reported as events of the same type by the world.
//!
//! Events carry the numbers (alpha, stall angle, theta, q) and the monitor's
//! time, the sum of the `dt` it was given.

use thiserror::Error;

use crate::aircraft::Aircraft;
use crate::dynamics::State;
use crate::stall::{stall_alpha, stall_alpha_negative};

/// The most events one observation yields: one stall, one departure, one overspeed event.
pub const MAX_EVENTS_PER_STEP: usize = 3;

/// Thresholds of the monitor; see the module docs for why these numbers.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EventSettings {
    /// Time alpha must stay past a stall angle before a stall is reported, s.
    pub stall_dwell_s: f64,
    /// |theta| beyond which the aircraft has departed, deg.
    pub departure_pitch_deg: f64,
    /// |q| which, sustained, is a departure, deg/s.
    pub departure_pitch_rate_dps: f64,
    /// Time |q| must stay beyond its bound, s.
    pub departure_rate_dwell_s: f64,
}

impl Default for EventSettings {
    fn default() -> Self {
        Self { stall_dwell_s: 0.5, departure_pitch_deg: 80.0, departure_pitch_rate_dps: 60.0, departure_rate_dwell_s: 0.5 }
    }
}

#[derive(Debug, Error, Clone, PartialEq)]
pub enum EventSettingsError {
    #[error("event settings: field `{field}` {reason}")]
    Invalid { field: &'static str, reason: String },
}

impl EventSettings {
    pub fn validate(&self) -> Result<(), EventSettingsError> {
        let check = |field: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(EventSettingsError::Invalid { field, reason: format!("must be in [{lo}, {hi}], got {v}") })
            }
        };
        check("stall_dwell_s", self.stall_dwell_s, 0.0, 60.0)?;
        check("departure_pitch_deg", self.departure_pitch_deg, 30.0, 90.0)?;
        check("departure_pitch_rate_dps", self.departure_pitch_rate_dps, 10.0, 1000.0)?;
        check("departure_rate_dwell_s", self.departure_rate_dwell_s, 0.0, 60.0)
    }
}

/// Which stall: above the positive stall angle or below the negative one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StallSide {
    Positive,
    Negative,
}

/// What exceeded its bound at a departure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepartureCause {
    /// |theta| beyond the bound, rad.
    PitchAttitude { theta_rad: f64, limit_rad: f64 },
    /// |q| beyond the bound for the dwell, rad/s.
    PitchRate { pitch_rate_radps: f64, limit_radps: f64 },
}

/// A flight event, reported once when it starts and once when it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlightEvent {
    /// alpha has been past the stall angle for the dwell. `time_s` is when this
    /// was decided; the excursion began `stall_dwell_s` earlier.
    StallStarted {
        side: StallSide,
        alpha_rad: f64,
        stall_alpha_rad: f64,
        xi: f64,
        time_s: f64,
    },
    /// alpha is back inside the stall angles after `duration_s` past them.
    StallEnded {
        side: StallSide,
        alpha_rad: f64,
        duration_s: f64,
        time_s: f64,
    },
    DepartureStarted {
        cause: DepartureCause,
        time_s: f64,
    },
    DepartureEnded {
        duration_s: f64,
        time_s: f64,
    },
    /// The equivalent airspeed is past the never-exceed speed.
    OverspeedStarted {
        equivalent_airspeed_mps: f64,
        never_exceed_eas_mps: f64,
        time_s: f64,
    },
    OverspeedEnded {
        duration_s: f64,
        time_s: f64,
    },
    /// The wheels left the runway at `airspeed_mps` after a ground roll of
    /// `ground_roll_m` from rest ([`crate::ground`]).
    Liftoff {
        airspeed_mps: f64,
        ground_roll_m: f64,
        xi: f64,
        time_s: f64,
    },
    /// The wheels met the runway, sinking at `sink_rate_mps`, at `runway` (where on
    /// the runway's rectangle, when the world has one: [`crate::runway`]).
    Touchdown {
        sink_rate_mps: f64,
        airspeed_mps: f64,
        pitch_rad: f64,
        runway: Option<crate::runway::RunwayPosition>,
        time_s: f64,
    },
    /// A touchdown sinking faster than the gear's limit descent velocity
    /// ([`crate::ground::GroundSettings::hard_touchdown_sink_mps`]).
    HardTouchdown {
        sink_rate_mps: f64,
        limit_mps: f64,
        time_s: f64,
    },
    /// The propulsion battery is used up: the motor gives no more thrust
    /// ([`crate::propulsion`]).
    BatteryExhausted {
        consumed_mah: f64,
        time_s: f64,
    },
    /// Still on the wheels past the runway's far end on the takeoff roll
    /// ([`crate::runway`]).
    TakeoffPastRunwayEnd {
        runway_length_m: f64,
        airspeed_mps: f64,
        time_s: f64,
    },
    /// On the wheels outside the runway: `along_m` from its takeoff end,
    /// `cross_m` right of its centreline.
    RunwayExcursion {
        along_m: f64,
        cross_m: f64,
        time_s: f64,
    },
    /// The wheels met the ground outside the runway.
    TouchdownOffRunway {
        along_m: f64,
        cross_m: f64,
        time_s: f64,
    },
    /// The wheels met the runway with the heading `heading_error_rad` off its axis.
    TouchdownMisaligned {
        heading_error_rad: f64,
        limit_rad: f64,
        time_s: f64,
    },
}

impl FlightEvent {
    /// When the event was decided, s.
    pub fn time_s(&self) -> f64 {
        match self {
            FlightEvent::StallStarted { time_s, .. }
            | FlightEvent::StallEnded { time_s, .. }
            | FlightEvent::DepartureStarted { time_s, .. }
            | FlightEvent::DepartureEnded { time_s, .. }
            | FlightEvent::OverspeedStarted { time_s, .. }
            | FlightEvent::OverspeedEnded { time_s, .. }
            | FlightEvent::Liftoff { time_s, .. }
            | FlightEvent::Touchdown { time_s, .. }
            | FlightEvent::HardTouchdown { time_s, .. }
            | FlightEvent::BatteryExhausted { time_s, .. }
            | FlightEvent::TakeoffPastRunwayEnd { time_s, .. }
            | FlightEvent::RunwayExcursion { time_s, .. }
            | FlightEvent::TouchdownOffRunway { time_s, .. }
            | FlightEvent::TouchdownMisaligned { time_s, .. } => *time_s,
        }
    }

    /// The event puts the aircraft in danger (an operator must see it at once).
    pub fn is_critical(&self) -> bool {
        matches!(
            self,
            FlightEvent::StallStarted { .. }
                | FlightEvent::DepartureStarted { .. }
                | FlightEvent::OverspeedStarted { .. }
                | FlightEvent::HardTouchdown { .. }
                | FlightEvent::BatteryExhausted { .. }
                | FlightEvent::TakeoffPastRunwayEnd { .. }
                | FlightEvent::RunwayExcursion { .. }
                | FlightEvent::TouchdownOffRunway { .. }
                | FlightEvent::TouchdownMisaligned { .. }
        )
    }
}

/// Watches the truth state for stall and departure; see the module docs.
#[derive(Clone, Debug)]
pub struct FlightEventMonitor {
    aircraft: Aircraft,
    settings: EventSettings,
    time_s: f64,
    /// Time alpha has been past a stall angle (on `beyond_side`), s.
    beyond_s: f64,
    beyond_side: StallSide,
    stalled: bool,
    /// Time |q| has been beyond its bound, s.
    rate_s: f64,
    /// When the current departure began (None: not departed).
    departed_at: Option<f64>,
    never_exceed_eas_mps: f64,
    /// When the current overspeed began (None: below V_NE).
    overspeed_at: Option<f64>,
}

impl FlightEventMonitor {
    /// A monitor for `aircraft` (copied once here, so that observing allocates nothing).
    pub fn new(aircraft: &Aircraft, settings: EventSettings) -> Result<Self, EventSettingsError> {
        settings.validate()?;
        Ok(Self {
            aircraft: aircraft.clone(),
            settings,
            time_s: 0.0,
            beyond_s: 0.0,
            beyond_side: StallSide::Positive,
            stalled: false,
            rate_s: 0.0,
            departed_at: None,
            never_exceed_eas_mps: aircraft.never_exceed_eas_mps(),
            overspeed_at: None,
        })
    }

    pub fn settings(&self) -> &EventSettings {
        &self.settings
    }

    /// True while a reported stall lasts.
    pub fn stalled(&self) -> bool {
        self.stalled
    }

    /// True while a reported departure lasts.
    pub fn departed(&self) -> bool {
        self.departed_at.is_some()
    }

    /// True while the equivalent airspeed is past the never-exceed speed.
    pub fn overspeed(&self) -> bool {
        self.overspeed_at.is_some()
    }

    /// Observes the state after a step of `dt` s at shape xi in air of
    /// `density_kgpm3` (the day's); yields the events that start or end now (at most
    /// one of each kind).
    pub fn observe(&mut self, state: &State, xi: f64, density_kgpm3: f64, dt: f64) -> impl Iterator<Item = FlightEvent> {
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        self.time_s += dt;
        let events: [Option<FlightEvent>; MAX_EVENTS_PER_STEP] =
            [self.observe_stall(state, xi, dt), self.observe_departure(state, dt), self.observe_overspeed(state, density_kgpm3)];
        events.into_iter().flatten()
    }

    fn observe_overspeed(&mut self, state: &State, density_kgpm3: f64) -> Option<FlightEvent> {
        let eas = crate::atmosphere::equivalent_airspeed_in(state.airspeed, density_kgpm3);
        match (self.overspeed_at, eas > self.never_exceed_eas_mps) {
            (None, true) => {
                self.overspeed_at = Some(self.time_s);
                Some(FlightEvent::OverspeedStarted {
                    equivalent_airspeed_mps: eas,
                    never_exceed_eas_mps: self.never_exceed_eas_mps,
                    time_s: self.time_s,
                })
            }
            (Some(since), false) => {
                self.overspeed_at = None;
                Some(FlightEvent::OverspeedEnded { duration_s: self.time_s - since, time_s: self.time_s })
            }
            _ => None,
        }
    }

    fn observe_stall(&mut self, state: &State, xi: f64, dt: f64) -> Option<FlightEvent> {
        let (positive, negative) = (stall_alpha(&self.aircraft, xi), stall_alpha_negative(&self.aircraft, xi));
        let side = if state.alpha > positive {
            Some((StallSide::Positive, positive))
        } else if state.alpha < negative {
            Some((StallSide::Negative, negative))
        } else {
            None
        };
        match side {
            Some((side, limit)) => {
                if side != self.beyond_side {
                    // Through the whole lift curve in one step: a new excursion.
                    self.beyond_s = 0.0;
                    self.beyond_side = side;
                    self.stalled = false;
                }
                self.beyond_s += dt;
                if !self.stalled && self.beyond_s >= self.settings.stall_dwell_s {
                    self.stalled = true;
                    return Some(FlightEvent::StallStarted {
                        side,
                        alpha_rad: state.alpha,
                        stall_alpha_rad: limit,
                        xi,
                        time_s: self.time_s,
                    });
                }
                None
            }
            None => {
                let ended = self.stalled.then_some(FlightEvent::StallEnded {
                    side: self.beyond_side,
                    alpha_rad: state.alpha,
                    duration_s: self.beyond_s,
                    time_s: self.time_s,
                });
                self.beyond_s = 0.0;
                self.stalled = false;
                ended
            }
        }
    }

    fn observe_departure(&mut self, state: &State, dt: f64) -> Option<FlightEvent> {
        let pitch_limit = self.settings.departure_pitch_deg.to_radians();
        let rate_limit = self.settings.departure_pitch_rate_dps.to_radians();
        if state.pitch_rate.abs() > rate_limit {
            self.rate_s += dt;
        } else {
            self.rate_s = 0.0;
        }
        let cause = if state.theta.abs() > pitch_limit {
            Some(DepartureCause::PitchAttitude { theta_rad: state.theta, limit_rad: pitch_limit })
        } else if self.rate_s > 0.0 && self.rate_s >= self.settings.departure_rate_dwell_s {
            Some(DepartureCause::PitchRate { pitch_rate_radps: state.pitch_rate, limit_radps: rate_limit })
        } else {
            None
        };
        let outside = state.theta.abs() > pitch_limit || state.pitch_rate.abs() > rate_limit;
        match (self.departed_at, cause) {
            (None, Some(cause)) => {
                self.departed_at = Some(self.time_s);
                Some(FlightEvent::DepartureStarted { cause, time_s: self.time_s })
            }
            (Some(since), _) if !outside => {
                self.departed_at = None;
                Some(FlightEvent::DepartureEnded { duration_s: self.time_s - since, time_s: self.time_s })
            }
            _ => None,
        }
    }
}

impl std::fmt::Display for FlightEvent {
    /// One line for an operator (a STATUSTEXT carries 50 characters).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let side = |s: &StallSide| if *s == StallSide::Positive { "" } else { "negative " };
        match self {
            FlightEvent::StallStarted { side: s, alpha_rad, stall_alpha_rad, .. } => write!(
                f,
                "{}STALL: AoA {:.1} deg past {:.1}",
                side(s).to_uppercase(),
                alpha_rad.to_degrees(),
                stall_alpha_rad.to_degrees()
            ),
            FlightEvent::StallEnded { side: s, duration_s, .. } => {
                write!(f, "{}stall recovered after {:.1} s", side(s), duration_s)
            }
            FlightEvent::DepartureStarted { cause: DepartureCause::PitchAttitude { theta_rad, .. }, .. } => {
                write!(f, "DEPARTURE: pitch {:.0} deg, control lost", theta_rad.to_degrees())
            }
            FlightEvent::DepartureStarted { cause: DepartureCause::PitchRate { pitch_rate_radps, .. }, .. } => {
                write!(f, "DEPARTURE: pitch rate {:.0} deg/s, control lost", pitch_rate_radps.to_degrees())
            }
            FlightEvent::DepartureEnded { duration_s, .. } => write!(f, "Pitch control regained after {duration_s:.1} s"),
            FlightEvent::OverspeedStarted { equivalent_airspeed_mps, never_exceed_eas_mps, .. } => {
                write!(f, "OVERSPEED: EAS {equivalent_airspeed_mps:.1} m/s past VNE {never_exceed_eas_mps:.1}")
            }
            FlightEvent::OverspeedEnded { duration_s, .. } => write!(f, "Below VNE again after {duration_s:.1} s"),
            FlightEvent::Liftoff { airspeed_mps, ground_roll_m, .. } => {
                write!(f, "Liftoff at {airspeed_mps:.1} m/s after {ground_roll_m:.0} m roll")
            }
            FlightEvent::Touchdown { sink_rate_mps, airspeed_mps, .. } => {
                write!(f, "Touchdown: sink {sink_rate_mps:.2} m/s at {airspeed_mps:.1} m/s")
            }
            FlightEvent::HardTouchdown { sink_rate_mps, limit_mps, .. } => {
                write!(f, "HARD LANDING: sink {sink_rate_mps:.2} m/s, limit {limit_mps:.2}")
            }
            FlightEvent::BatteryExhausted { consumed_mah, .. } => {
                write!(f, "BATTERY EMPTY: {consumed_mah:.0} mAh used, motor stopped")
            }
            FlightEvent::TakeoffPastRunwayEnd { runway_length_m, airspeed_mps, .. } => {
                write!(f, "RUNWAY END: no liftoff in {runway_length_m:.0} m, {airspeed_mps:.1} m/s")
            }
            FlightEvent::RunwayExcursion { along_m, cross_m, .. } => {
                write!(f, "RUNWAY EXCURSION: {along_m:.0} m along, {cross_m:.1} m across")
            }
            FlightEvent::TouchdownOffRunway { along_m, cross_m, .. } => {
                write!(f, "TOUCHDOWN OFF RUNWAY: {along_m:.0} m along, {cross_m:.1} across")
            }
            FlightEvent::TouchdownMisaligned { heading_error_rad, limit_rad, .. } => write!(
                f,
                "TOUCHDOWN MISALIGNED: {:.1} deg off, limit {:.1}",
                heading_error_rad.to_degrees(),
                limit_rad.to_degrees()
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stall::stall_alpha;

    fn level(alpha: f64) -> State {
        State { airspeed: 40.0, alpha, theta: alpha, altitude: 5000.0, ..State::default() }
    }

    fn run(monitor: &mut FlightEventMonitor, states: impl Iterator<Item = State>, dt: f64) -> Vec<FlightEvent> {
        let isa_density = |s: &State| crate::atmosphere::isa(s.altitude).unwrap().density;
        states.flat_map(|s| monitor.observe(&s, 0.0, isa_density(&s), dt).collect::<Vec<_>>()).collect()
    }

    /// Past V_NE (equivalent airspeed) is an overspeed at once, reported once, and
    /// its end once; the same true airspeed high up is no overspeed.
    #[test]
    fn overspeed_is_judged_on_the_equivalent_airspeed() {
        let a = Aircraft::default_aircraft();
        let vne = a.never_exceed_eas_mps();
        let mut m = FlightEventMonitor::new(&a, EventSettings::default()).unwrap();
        let at = |v: f64, h: f64| State { airspeed: v, alpha: 0.02, theta: 0.02, altitude: h, ..State::default() };
        let fast_low = (0..50).map(|_| at(vne + 1.0, 0.0)).chain((0..10).map(|_| at(vne - 1.0, 0.0)));
        let events = run(&mut m, fast_low, 0.01);
        assert_eq!(events.len(), 2, "{events:?}");
        assert!(matches!(events[0], FlightEvent::OverspeedStarted { time_s, .. } if (time_s - 0.01).abs() < 1e-9));
        assert!(matches!(events[1], FlightEvent::OverspeedEnded { duration_s, .. } if (duration_s - 0.5).abs() < 1e-9));
        // At 5000 m, V_NE + 1 m/s true is about 0.78 x V_NE equivalent.
        assert!(run(&mut m, (0..50).map(|_| at(vne + 1.0, 5000.0)), 0.01).is_empty());
    }

    /// 0.3 s past the stall angle is a gust, not a stall; 1 s is a stall, reported
    /// once after the 0.5 s dwell, and its end once.
    #[test]
    fn a_short_excursion_is_no_stall_a_sustained_one_is() {
        let a = Aircraft::default_aircraft();
        let over = stall_alpha(&a, 0.0) + 0.02;
        let mut m = FlightEventMonitor::new(&a, EventSettings::default()).unwrap();
        let dt = 0.01;
        let short = (0..30).map(|_| level(over)).chain((0..100).map(|_| level(0.1)));
        assert!(run(&mut m, short, dt).is_empty());
        let long = (0..100).map(|_| level(over)).chain((0..10).map(|_| level(0.1)));
        let events = run(&mut m, long, dt);
        assert_eq!(events.len(), 2, "{events:?}");
        let FlightEvent::StallStarted { side, alpha_rad, stall_alpha_rad, time_s, .. } = events[0] else { panic!("{events:?}") };
        assert_eq!(side, StallSide::Positive);
        assert_eq!((alpha_rad, stall_alpha_rad), (over, stall_alpha(&a, 0.0)));
        // 1.3 s of gust and recovery, then the 0.5 s dwell (to one step's rounding).
        assert!((time_s - 1.8).abs() < 0.011, "{time_s}");
        assert!(matches!(events[1], FlightEvent::StallEnded { duration_s, .. } if (duration_s - 1.0).abs() < 1e-9));
    }

    #[test]
    fn negative_stall_is_reported() {
        let a = Aircraft::default_aircraft();
        let under = crate::stall::stall_alpha_negative(&a, 0.0) - 0.02;
        let mut m = FlightEventMonitor::new(&a, EventSettings::default()).unwrap();
        let events = run(&mut m, (0..60).map(|_| level(under)), 0.01);
        assert!(matches!(events[..], [FlightEvent::StallStarted { side: StallSide::Negative, .. }]), "{events:?}");
    }

    /// A loop at 30 deg/s: the pitch rate is below its bound, but theta passes 80 deg
    /// and the departure is reported once there, and its end after the loop.
    #[test]
    fn a_loop_is_a_departure() {
        let a = Aircraft::default_aircraft();
        let mut m = FlightEventMonitor::new(&a, EventSettings::default()).unwrap();
        let q = 30f64.to_radians();
        let dt = 0.01;
        let states = (0..1200).map(|i| {
            let theta = crate::lateral::wrap_pi(q * i as f64 * dt);
            State { theta, pitch_rate: q, ..level(0.1) }
        });
        let events = run(&mut m, states, dt);
        let FlightEvent::DepartureStarted { cause: DepartureCause::PitchAttitude { theta_rad, .. }, time_s } = events[0] else {
            panic!("{events:?}")
        };
        assert!(theta_rad > 80f64.to_radians() && (time_s - 80.0 / 30.0).abs() < 0.02, "{time_s}");
        // Back to |theta| < 80 deg only after passing through inverted: 280 deg of the loop.
        assert!(matches!(events[1], FlightEvent::DepartureEnded { time_s, .. } if (time_s - 280.0 / 30.0).abs() < 0.02));
        assert_eq!(events.len(), 2, "{events:?}");
    }

    /// Tumbling: |q| of 90 deg/s reversing every 0.4 s stays near level attitude; the
    /// rate dwell is met only when one sense lasts 0.5 s.
    #[test]
    fn sustained_pitch_rate_is_a_departure_a_burst_is_not() {
        let a = Aircraft::default_aircraft();
        let mut m = FlightEventMonitor::new(&a, EventSettings::default()).unwrap();
        let fast = 90f64.to_radians();
        let burst = (0..30).map(|_| State { pitch_rate: fast, ..level(0.05) }).chain((0..50).map(|_| level(0.05)));
        assert!(run(&mut m, burst, 0.01).is_empty());
        let sustained = (0..60).map(|_| State { pitch_rate: -fast, ..level(0.05) });
        let events = run(&mut m, sustained, 0.01);
        assert!(
            matches!(events[..], [FlightEvent::DepartureStarted { cause: DepartureCause::PitchRate { .. }, .. }]),
            "{events:?}"
        );
        assert!(m.departed());
    }

    #[test]
    fn bad_settings_are_named() {
        let a = Aircraft::default_aircraft();
        let err = FlightEventMonitor::new(&a, EventSettings { stall_dwell_s: -1.0, ..EventSettings::default() }).unwrap_err();
        assert!(err.to_string().contains("stall_dwell_s"), "{err}");
    }
}
