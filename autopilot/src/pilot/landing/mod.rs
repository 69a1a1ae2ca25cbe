//! Landing, as ArduPlane does it: AUTO's NAV_LAND (the glide path from the
//! previous waypoint to the item's point), AUTOLAND (through a base leg to a final
//! approach fix on the runway heading behind home, then the glide path to home:
//! [`autoland`]), and DO_LAND_START
//! (on to the mission's landing sequence). The landing law ([`crate::pilot::landing::law`])
//! flies the approach, the flare and the rollout; the lateral guidance keeps the
//! approach's line until the flare, which is flown wings level, the nose yawed
//! out of the crab onto the runway's heading ([`decrab`]). After touchdown
//! the brakes are on, and `LAND_DISARMDELAY` s later the motor is disarmed.

pub(in crate::pilot) mod autoland;
pub mod decrab;
pub mod law;

use super::*;

use crate::pilot::landing::decrab::{self as crab, Decrab};
use crate::pilot::landing::law::{LandingPhase, LandingPlan};
use crate::vehicle::LandedState;

/// A landing under way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LandingRun {
    pub plan: LandingPlan,
    pub phase: LandingPhase,
    /// Start of the approach's line, and the touchdown point aimed at.
    pub from: Ne,
    pub aim: Ne,
    /// When the wheels met the runway, s.
    pub touchdown_s: Option<f64>,
    /// The flare's de-crab onto the runway's heading.
    pub decrab: Decrab,
}

impl LandingRun {
    /// Unit vector of the approach (north, east): from `from` to the aim point, or
    /// along `heading` where the two are the same point.
    fn direction(&self, heading: f64) -> (f64, f64) {
        let (dn, de) = (self.aim.north - self.from.north, self.aim.east - self.from.east);
        let d = dn.hypot(de);
        if d < 1.0 {
            (heading.cos(), heading.sin())
        } else {
            (dn / d, de / d)
        }
    }

    /// The runway's heading: the approach's direction, rad clockwise from north.
    fn runway_heading(&self, heading: f64) -> f64 {
        let (un, ue) = self.direction(heading);
        ue.atan2(un)
    }

    /// Distance still to fly along the approach to the aim point, m (negative past it).
    fn distance_to_go(&self, state: &State) -> f64 {
        let (un, ue) = self.direction(state.heading);
        (self.aim.north - state.north) * un + (self.aim.east - state.east) * ue
    }
}

impl Autopilot {
    /// The landing's phase, while one is under way (None otherwise).
    pub fn landing_phase(&self) -> Option<LandingPhase> {
        self.landing.map(|l| l.phase)
    }

    /// The touchdown point the landing under way aims at (north, east of home, m)
    /// and its elevation, m AMSL.
    pub fn landing_aim(&self) -> Option<(Ne, f64)> {
        self.landing.map(|l| (l.aim, l.plan.touchdown_altitude_m))
    }

    /// The brakes are on: disarmed, waiting in GUIDED on the runway, or rolling out after a landing.
    pub fn braking(&self) -> bool {
        // Brakes act on the ground alone: GUIDED's hold only where it waits on the runway.
        !self.armed || self.waiting_on_ground(true) || self.landing.is_some_and(|l| l.phase == LandingPhase::Rollout)
    }

    /// Where the flight is between the runway and the air, the wheels on it or not.
    pub fn landed_state(&self, on_ground: bool) -> LandedState {
        if self.takeoff.is_some() {
            LandedState::Takeoff
        } else if on_ground {
            LandedState::OnGround
        } else if self.landing.is_some() {
            LandedState::Landing
        } else {
            LandedState::InAir
        }
    }

    /// Starts a landing on the glide path from the aircraft, on the line from `from`
    /// to `aim`, to the touchdown point `aim` at `altitude_m` AMSL.
    pub(super) fn start_landing(&mut self, from: Ne, aim: Ne, altitude_m: f64, obs: &Observation) -> CommandOutcome {
        if obs.on_ground {
            return CommandOutcome::denied("Landing refused: on the ground");
        }
        if !altitude_m.is_finite() {
            return CommandOutcome::denied("Landing refused: touchdown elevation is not a number");
        }
        let mut run = LandingRun {
            plan: self.landing_plan(altitude_m),
            phase: LandingPhase::Approach,
            from,
            aim,
            touchdown_s: None,
            decrab: Decrab::default(),
        };
        let height = obs.state.altitude - altitude_m;
        let to_go = run.distance_to_go(&obs.state).max(1.0);
        // Down from where the aircraft is: the glide path starts under it, as
        // ArduPlane's starts at the previous waypoint it has just reached.
        run.plan.slope_rad = height.max(0.0).atan2(to_go);
        // The shortest wing in play sets the stall speed.
        let xi = obs.xi.min(self.xi_command);
        let v_app = LandingPlan::approach_airspeed(&self.aircraft, xi, altitude_m);
        run.plan.approach_airspeed_mps = v_app;
        run.plan.approach_throttle =
            LandingPlan::approach_throttle(&self.aircraft, xi, altitude_m + 0.5 * height.max(0.0), v_app, run.plan.slope_rad);
        self.takeoff = None;
        self.landing = Some(run);
        self.notify(Severity::Info, format!("Landing approach start at {:.1}m", obs.state.altitude - self.home.altitude_amsl_m));
        self.notify(Severity::Info, format!("Landing glide slope {:.1} degrees", run.plan.slope_rad.to_degrees()));
        self.warn_crosswind(&run, obs);
        CommandOutcome::Accepted
    }

    /// A crosswind above the aircraft's limit at this approach's airspeed, warned of
    /// before the approach ([`crab`]): the flare cannot take the crab out.
    fn warn_crosswind(&mut self, run: &LandingRun, obs: &Observation) {
        // Coordinated on the approach: the nose is the air-mass track.
        let wind = crab::wind_estimate_ne(obs.ground_velocity_ne_mps, obs.state.airspeed, obs.state.heading);
        let cross = crab::crosswind_mps(wind, run.runway_heading(obs.state.heading)).abs();
        let slip_max = self.aircraft.actuators.slip_max_deg.to_radians();
        let limit = crab::crosswind_limit_mps(run.plan.approach_airspeed_mps, slip_max);
        if cross > limit {
            self.notify(
                Severity::Warning,
                format!("Crosswind {cross:.1} m/s above the aircraft's limit {limit:.1} m/s: touchdown will be crabbed"),
            );
        }
    }

    /// The landing law's settings from the parameters, to a touchdown at `altitude_m`
    /// AMSL (the approach's slope, airspeed and throttle are set by the caller).
    fn landing_plan(&self, altitude_m: f64) -> LandingPlan {
        LandingPlan {
            touchdown_altitude_m: altitude_m,
            slope_rad: 0.0,
            approach_airspeed_mps: 0.0,
            approach_throttle: 0.0,
            flare_altitude_m: self.params.read(names::LAND_FLARE_ALT),
            flare_time_s: self.params.read(names::LAND_FLARE_SEC),
            flare_sink_mps: self.params.read(names::TECS_LAND_SINK),
            flare_pitch_min_rad: self.params.read(names::LAND_PITCH_DEG).to_radians(),
            rest_pitch_rad: 0.0,
        }
    }

    /// The rollout on the runway at `here` (elevation `altitude_m`): throttle idle,
    /// brakes on, and the disarm delay counting from the next step.
    pub(super) fn begin_rollout(&mut self, here: Ne, altitude_m: f64) {
        let plan = self.landing_plan(altitude_m);
        let decrab = Decrab::default();
        self.landing = Some(LandingRun { plan, phase: LandingPhase::Rollout, from: here, aim: here, touchdown_s: None, decrab });
    }

    /// DO_LAND_START: AUTO from the mission's first DO_LAND_START item.
    pub(super) fn go_to_landing_sequence(&mut self, obs: &Observation) -> CommandOutcome {
        let Some(seq) = self.nav.mission.landing_sequence() else {
            return CommandOutcome::failed("No landing sequence: the mission has no DO_LAND_START");
        };
        if obs.on_ground {
            return CommandOutcome::denied("Landing sequence refused: on the ground");
        }
        // The item exists, and AUTO has a mission: neither is refused.
        let _ = self.nav.mission.set_current_item(seq);
        if self.mode != FlightMode::Auto {
            return self.set_mode(FlightMode::Auto, obs);
        }
        self.nav.mission.start(&nav_state(obs));
        CommandOutcome::Accepted
    }

    /// A landing given up in the air (another mode): the controller takes the
    /// aircraft from where it is and holds that.
    pub(super) fn abandon_landing(&mut self, obs: &Observation) {
        if self.landing.take().is_some() && !obs.on_ground {
            let climb_rate = obs.state.climb_rate_mps();
            self.setpoints.restart_at(obs.state.altitude, obs.state.airspeed, climb_rate);
        }
    }

    /// The step's command while a landing is under way (None otherwise).
    pub(super) fn landing_step(&mut self, obs: &Observation, dt: f64) -> Option<PilotOutput> {
        let mut run = self.landing?;
        let before = run.phase;
        run.phase = run.plan.advance(&obs.state, obs.on_ground, run.phase);
        let to_go = run.distance_to_go(&obs.state);
        if before == LandingPhase::Approach && run.phase == LandingPhase::Flare {
            let (vn, ve) = obs.state.velocity_ne();
            self.notify(
                Severity::Info,
                format!(
                    "Flare {:.1}m sink={:.2} speed={:.1} dist={:.1}",
                    run.plan.height_m(&obs.state),
                    LandingPlan::sink_rate(&obs.state),
                    vn.hypot(ve),
                    to_go.abs()
                ),
            );
        }
        match run.phase {
            LandingPhase::Rollout if run.touchdown_s.is_none() => run.touchdown_s = Some(obs.time_s),
            LandingPhase::Rollout => {}
            // The disarm delay counts from the last touchdown.
            _ => run.touchdown_s = None,
        }
        let delay = self.params.read(names::LAND_DISARMDELAY);
        if let Some(t) = run.touchdown_s {
            if self.armed && delay > 0.0 && obs.time_s - t >= delay {
                self.armed = false;
                self.notify(Severity::Info, "Auto disarmed".into());
                let p = Ne::new(obs.state.north, obs.state.east);
                self.notify(Severity::Info, format!("Distance from LAND point={:.2}m", p.distance(run.aim)));
            }
        }
        // Crabbed down the approach, the nose yawed onto the runway in the flare,
        // wings level from the flare on.
        self.lateral = match run.phase {
            LandingPhase::Approach => attitude::LateralDemand::bank(self.lateral.bank_rad()),
            LandingPhase::Flare => {
                let slip_max = self.aircraft.actuators.slip_max_deg.to_radians();
                let runway = run.runway_heading(obs.state.heading);
                let rudder = run.decrab.step(obs.state.heading, runway, slip_max, obs.imu.gyro_radps[2], dt);
                attitude::LateralDemand::Bank { bank_rad: 0.0, rudder: Some(rudder) }
            }
            _ => attitude::LateralDemand::bank(0.0),
        };
        self.landing = Some(run);
        let out = run.plan.command(&self.aircraft, obs.xi, &obs.symmetric_state(), to_go, run.phase);
        self.held = ActuatorCommand { elevator: out.elevator, throttle: out.throttle, xi: self.xi_command, ..self.held };
        self.tick += 1;
        Some(PilotOutput { command: self.held, ran_controller: false, status: self.status })
    }
}
