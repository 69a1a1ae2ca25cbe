//! Flying without the thrust asked for (after ArduPlane's TECS, which glides
//! when it cannot get thrust, and its `STALL_PREVENTION`): noticing that the
//! engine does not deliver, the glide reference that replaces the held
//! altitude, and the angle-of-attack limiter every controller's elevator
//! passes through.
//!
//! **Detection.** The autopilot reads the throttle the engine applies (ESC
//! telemetry: the actuator's position) and compares it with what its own
//! commands should have produced: the commands through the actuator's
//! first-order lag (`throttle_time_constant_s` of the aircraft), so a healthy
//! engine tracks the expectation exactly. The engine is declared failed when the
//! applied throttle stays more than [`ENGINE_GAP`] below the expectation for
//! [`ENGINE_DWELL_S`]; what it still delivers is the thrust available. It is
//! declared restored when the gap stays below [`ENGINE_GAP`] for the same
//! dwell, counted only while the expectation is above [`ENGINE_GAP`] (a
//! command near idle shows nothing either way). While failed the autopilot
//! commands full throttle (as TECS does when underspeed; gliding, TECS demands
//! none), so a restart shows at once. A loss while the controller asks for less
//! than [`ENGINE_GAP`] throttle goes unnoticed until it asks for more.
//!
//! **Glide.** With the engine failed the reference is the steady flight on the
//! available thrust ([`sim::glide::trim_at_throttle`]; zero thrust: a glide) at
//! the glide airspeed: the best-glide airspeed ([`sim::stall::best_glide_airspeed`])
//! at the measured xi and altitude, never below `STALL_MARGIN` times the 1 g
//! stall speed. Its flight-path angle sets the reference's sink, so the
//! reference altitude moves with the glide, kept within
//! [`GLIDE_ALTITUDE_BAND_M`] of the aircraft: height is given up to keep the
//! airspeed, as TECS does when gliding (speed weight 2: height ignored). The
//! altitude target is kept for when the engine is back.
//!
//! **Angle-of-attack limiter.** Out of thrust (the engine failed, or the
//! autopilot's underspeed) the angle of attack is all that is left to pay for
//! the height a controller wants, and nothing in the controllers stops it at the
//! stall. Then, whatever the controller asks, the elevator is kept on the
//! nose-down side of the elevator that makes the pitching moment
//! `C_m* = k_a (alpha_lim - alpha) - k_d alpha'`, alpha_lim =
//! [`sim::stall::stall_alpha`] at the measured xi minus [`ALPHA_MARGIN_RAD`]. alpha' = q - gamma' comes from
//! the lift equation, gamma' = (qbar S C_L - m g cos(gamma)) / (m V) (thrust
//! neglected: at most T sin(alpha), 2 % of the weight here): losing airspeed
//! bends the path down and raises alpha with the nose still. With the moment
//! equation I q' = qbar S c C_m and alpha'' ~ q', the gains k_a = w^2 I / (qbar S c)
//! and k_d = 2 w I / (qbar S c) make alpha approach alpha_lim as a critically
//! damped second-order system of [`ALPHA_LIMIT_BANDWIDTH_RAD_S`]. Below the limit
//! and steady the bound allows more nose-up than trim, so it acts only near the stall.
//! Below the protected airspeed (`STALL_MARGIN` x the 1 g stall speed at the
//! measured altitude and xi) alpha_lim drops by [`ALPHA_PER_UNDERSPEED`] per m/s
//! of the shortfall, the airspeed taken [`AIRSPEED_LEAD_S`] ahead at its rate
//! V' from the drag equation (thrust from the applied throttle); the nose goes
//! down and height buys the airspeed back (the
//! steady glide at alpha_lim itself is faster than that: the short wing's at
//! 5000 m flies at 1.03 x stall).

use sim::dynamics::{density, idx, LonVector};
use sim::{Aircraft, Trim, TrimError};

/// Throttle shortfall against the expected actuator position that counts as a failure, fraction.
pub const ENGINE_GAP: f64 = 0.1;
/// How long the shortfall (or, when failed, its absence) must last, s.
pub const ENGINE_DWELL_S: f64 = 0.3;
/// How far the reference altitude may be from the aircraft while gliding, m.
pub const GLIDE_ALTITUDE_BAND_M: f64 = 20.0;
/// Angle-of-attack margin below the stall angle that the limiter holds, rad (0.1 deg:
/// it acts only out of thrust, where the aircraft may use nearly all its lift).
pub const ALPHA_MARGIN_RAD: f64 = 0.1 * std::f64::consts::PI / 180.0;
/// How much the limiter's angle drops per m/s below the protected airspeed, rad / (m/s).
pub const ALPHA_PER_UNDERSPEED: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// Bandwidth of the limiter's approach to the limit, rad/s.
pub const ALPHA_LIMIT_BANDWIDTH_RAD_S: f64 = 2.0;
/// How far ahead the limiter looks at the airspeed, s: it protects the airspeed
/// that V + V' t will have, so a bleeding airspeed lowers the nose before the
/// margin is crossed, not after (the phugoid of a controller that still wants
/// its height would otherwise dip below the stall speed).
pub const AIRSPEED_LEAD_S: f64 = 4.0;

/// A change of the engine's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EngineEvent {
    /// The engine delivers `applied` while `expected` was asked for (fractions).
    Failed { expected: f64, applied: f64 },
    /// The engine follows its commands again.
    Restored { applied: f64 },
}

/// Watches the applied throttle against the commands (see the module docs).
#[derive(Clone, Debug)]
pub struct EngineMonitor {
    time_constant_s: f64,
    expected: f64,
    /// How long the current condition (shortfall when healthy, none when failed) has lasted, s.
    dwell_s: f64,
    failed: bool,
    available: f64,
}

impl EngineMonitor {
    /// A healthy engine at throttle `throttle`.
    pub fn new(aircraft: &Aircraft, throttle: f64) -> Self {
        Self {
            time_constant_s: aircraft.actuators.throttle_time_constant_s,
            expected: throttle,
            dwell_s: 0.0,
            failed: false,
            available: 1.0,
        }
    }

    pub fn failed(&self) -> bool {
        self.failed
    }

    /// The throttle the engine can deliver, fraction (1 when healthy).
    pub fn available(&self) -> f64 {
        self.available
    }

    /// One step of `dt` s: `commanded` is the throttle command the actuator held
    /// over the step just flown, `applied` its position now.
    pub fn step(&mut self, commanded: f64, applied: f64, dt: f64) -> Option<EngineEvent> {
        if !(commanded.is_finite() && applied.is_finite() && dt > 0.0) {
            return None;
        }
        let blend = 1.0 - (-dt / self.time_constant_s).exp();
        self.expected += (commanded.clamp(0.0, 1.0) - self.expected) * blend;
        let short = self.expected - applied > ENGINE_GAP;
        let evidence = self.expected > ENGINE_GAP;
        if short != self.failed && evidence {
            self.dwell_s += dt;
        } else {
            self.dwell_s = 0.0;
        }
        if self.failed {
            self.available = applied.clamp(0.0, 1.0);
        }
        if self.dwell_s < ENGINE_DWELL_S {
            return None;
        }
        self.dwell_s = 0.0;
        self.failed = !self.failed;
        if self.failed {
            self.available = applied.clamp(0.0, 1.0);
            Some(EngineEvent::Failed { expected: self.expected, applied })
        } else {
            self.available = 1.0;
            Some(EngineEvent::Restored { applied })
        }
    }
}

/// The airspeed to glide at, m/s: best glide, at least `stall_margin` x the 1 g stall speed.
pub fn glide_airspeed(aircraft: &Aircraft, altitude: f64, xi: f64, stall_margin: f64) -> f64 {
    let xi = xi.clamp(0.0, 1.0);
    sim::stall::best_glide_airspeed(aircraft, altitude, xi).max(stall_margin * sim::stall::stall_speed_1g(aircraft, altitude, xi))
}

/// Steady flight on `throttle` (the thrust there is) at the airspeed, altitude,
/// xi and bank: in the turn when it trims there, else wings level.
pub fn reference_on_thrust(
    aircraft: &Aircraft,
    airspeed: f64,
    altitude: f64,
    xi: f64,
    bank: f64,
    throttle: f64,
) -> Result<Trim, TrimError> {
    let xi = xi.clamp(0.0, 1.0);
    let throttle = throttle.clamp(0.0, 1.0);
    sim::glide::trim_at_throttle(aircraft, airspeed, altitude, xi, bank, throttle)
        .or_else(|_| sim::glide::trim_at_throttle(aircraft, airspeed, altitude, xi, 0.0, throttle))
}

/// The angle of attack the limiter holds at xi, rad.
pub fn alpha_limit(aircraft: &Aircraft, xi: f64) -> f64 {
    sim::stall::stall_alpha(aircraft, xi) - ALPHA_MARGIN_RAD
}

/// The elevator (rad) after the angle-of-attack limiter at the measured
/// longitudinal state and applied throttle (fraction), protecting `stall_margin`
/// x the 1 g stall speed (see the module docs), inside the elevator's travel.
pub fn limit_elevator(
    aircraft: &Aircraft,
    xi: f64,
    state: &LonVector,
    throttle_applied: f64,
    elevator: f64,
    stall_margin: f64,
) -> f64 {
    let xi = xi.clamp(0.0, 1.0);
    let (v, alpha, q, h) = (state[idx::AIRSPEED], state[idx::ALPHA], state[idx::PITCH_RATE], state[idx::ALTITUDE]);
    let gamma = state[idx::THETA] - alpha;
    if !(v.is_finite()
        && alpha.is_finite()
        && gamma.is_finite()
        && q.is_finite()
        && h.is_finite()
        && elevator.is_finite()
        && throttle_applied.is_finite()
        && v > 1.0)
    {
        return elevator;
    }
    let c = aircraft.aero_at(xi);
    let qbar_s = 0.5 * density(aircraft, h) * v * v * aircraft.wing_area(xi);
    let scale = aircraft.pitch_inertia_kg_m2 / (qbar_s * aircraft.mean_chord_m);
    let coeffs = sim::dynamics::coefficients(aircraft, xi, v, alpha, q, elevator);
    let lift = qbar_s * coeffs.lift;
    let weight = aircraft.mass_kg * sim::atmosphere::G0;
    let alpha_rate = q - (lift - weight * gamma.cos()) / (aircraft.mass_kg * v);
    let w = ALPHA_LIMIT_BANDWIDTH_RAD_S;
    let thrust = sim::dynamics::thrust(aircraft, throttle_applied.clamp(0.0, 1.0), v, h);
    let airspeed_rate = (thrust * alpha.cos() - qbar_s * coeffs.drag) / aircraft.mass_kg - sim::atmosphere::G0 * gamma.sin();
    let v_ahead = v + AIRSPEED_LEAD_S * airspeed_rate.min(0.0);
    let shortfall = (stall_margin * sim::stall::stall_speed_1g(aircraft, h, xi) - v_ahead).max(0.0);
    let limit = alpha_limit(aircraft, xi) - ALPHA_PER_UNDERSPEED * shortfall;
    let cm_wanted = w * w * scale * (limit - alpha) - 2.0 * w * scale * alpha_rate;
    let q_hat = aircraft.mean_chord_m * q / (2.0 * v);
    let bound = (cm_wanted - c.cm0 - c.cm_alpha * alpha - c.cm_pitch_rate * q_hat) / c.cm_elevator;
    // Nose-up elevator is the sign that raises C_m.
    let limited = if c.cm_elevator < 0.0 { elevator.max(bound) } else { elevator.min(bound) };
    limited.clamp(aircraft.elevator_min(), aircraft.elevator_max())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::{ActuatorCommand, ActuatorFaults, Disturbance, Plant};

    /// A healthy engine follows any command within the gap; a dead one is
    /// declared after the dwell and restored after the dwell once it delivers.
    #[test]
    fn detects_a_dead_engine_after_the_dwell_and_its_restart() {
        let a = Aircraft::default_aircraft();
        let t = sim::trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let mut plant = Plant::at_trim(a.clone(), &t);
        let mut mon = EngineMonitor::new(&a, t.controls.throttle);
        let dt = 0.01;
        let mut events = Vec::new();
        let mut cmd =
            ActuatorCommand { elevator: t.controls.elevator, throttle: t.controls.throttle, xi: 0.0, aileron: 0.0, rudder: 0.0 };
        for k in 0..2000 {
            let time = k as f64 * dt;
            // Throttle steps 0.55 -> 1 -> 0 -> 0.55 while healthy: never a failure.
            cmd.throttle = match k {
                0..=199 => t.controls.throttle,
                200..=299 => 1.0,
                300..=399 => 0.0,
                _ => {
                    if mon.failed() {
                        1.0
                    } else {
                        t.controls.throttle
                    }
                }
            };
            if k == 500 {
                plant.set_faults(ActuatorFaults { throttle_max: 0.0, ..Default::default() });
            }
            if k == 1500 {
                plant.set_faults(ActuatorFaults::default());
            }
            plant.step(&cmd, &Disturbance::default(), dt).unwrap();
            if let Some(e) = mon.step(cmd.throttle, plant.controls().throttle, dt) {
                events.push((time, e));
            }
        }
        assert_eq!(events.len(), 2, "{events:?}");
        let (t_fail, fail) = events[0];
        // The gap opens within 0.2 s of the loss (0.55 spooling down), then the 1 s dwell.
        assert!(t_fail > 5.0 + ENGINE_DWELL_S && t_fail < 5.0 + ENGINE_DWELL_S + 0.2, "{t_fail}");
        // Declared while still spooling down: 0.55 e^(-0.34 / 0.2) = 0.1 left.
        assert!(matches!(fail, EngineEvent::Failed { applied, .. } if applied < 0.15), "{fail:?}");
        // Restored once 0 -> 1 spools within 0.1 of the expectation (0.46 s), then the dwell.
        assert!(matches!(events[1].1, EngineEvent::Restored { .. }), "{events:?}");
        assert!(events[1].0 > 15.0 + ENGINE_DWELL_S && events[1].0 < 15.0 + ENGINE_DWELL_S + 0.6, "{events:?}");
        assert!(!mon.failed() && mon.available() == 1.0);
    }

    /// The glide reference exists wherever the aircraft flies: zero throttle, a
    /// descent, alpha below the limiter's angle, airspeed above the stall margin.
    #[test]
    fn glide_reference_exists_on_zero_thrust() {
        let a = Aircraft::default_aircraft();
        for xi in [0.0, 0.5, 1.0] {
            for h in [1000.0, 5000.0, 8000.0] {
                let v = glide_airspeed(&a, h, xi, 1.02);
                assert!(v >= 1.02 * sim::stall::stall_speed_1g(&a, h, xi));
                for bank in [0.0, 0.3] {
                    let r = reference_on_thrust(&a, v, h, xi, bank, 0.0).unwrap();
                    assert_eq!(r.controls.throttle, 0.0);
                    assert!(r.flight_path_angle < -0.03, "xi {xi} h {h}: {}", r.flight_path_angle);
                    assert!(r.state.alpha < alpha_limit(&a, xi), "xi {xi} h {h}");
                }
            }
        }
    }

    /// Near trim the limiter leaves the elevator alone; with alpha at the limit
    /// and pitching up it pushes the nose down.
    #[test]
    fn limiter_acts_only_near_the_stall() {
        let a = Aircraft::default_aircraft();
        let t = sim::trim(&a, 45.0, 5000.0, 0.0, 0.0).unwrap();
        let x = t.state.lon();
        assert_eq!(limit_elevator(&a, 0.0, &x, t.controls.throttle, t.controls.elevator, 1.02), t.controls.elevator);
        let mut near = x;
        near[idx::ALPHA] = alpha_limit(&a, 0.0);
        // Pitching up faster than the path curves: alpha is rising.
        near[idx::PITCH_RATE] = 0.3;
        let full_up = a.elevator_min();
        let limited = limit_elevator(&a, 0.0, &near, t.controls.throttle, full_up, 1.02);
        // Nose-up is negative elevator here (C_m,de < 0): the limiter's bound is
        // nose-down of the elevator that balances the moment at the limit.
        let c = a.aero_at(0.0);
        let balance = -(c.cm0 + c.cm_alpha * alpha_limit(&a, 0.0)) / c.cm_elevator;
        assert!(limited > balance && limited > full_up, "{limited} vs balance {balance}");
    }
}
