//! Electric propulsion: the thrust the motor and propeller give, the power it
//! costs, and the battery that pays it.
//!
//! The propeller is an actuator disc (Rankine-Froude momentum theory, e.g. McCormick,
//! "Aerodynamics, Aeronautics and Flight Mechanics", 2nd ed. (1995), on propellers;
//! Anderson, "Aircraft Performance and Design" (1999), sec. 3.3, power available):
//! ```text
//! P_shaft = T V / eta_p                       propulsive efficiency eta_p = T V / P_shaft
//! eta_p   = eta_profile * eta_froude
//! eta_froude = 2 / (1 + sqrt(1 + T / (qbar A)))     qbar = rho V^2 / 2, A = pi D^2 / 4
//! ```
//! which is the same as `P_shaft = T (V + w) / eta_profile` with the induced velocity
//! at the disc `w = -V/2 + sqrt(V^2/4 + T / (2 rho A))`: finite at V = 0 (static
//! thrust on the runway costs power too), and eta_p -> eta_profile at high speed.
//! The motor and its controller turn electrical into shaft power at eta_motor:
//! `P_elec = P_shaft / eta_motor`.
//!
//! Thrust available. An electric motor's shaft power limit P_max does not lapse
//! with altitude (no air intake, unlike a piston engine); the propeller absorbs it
//! at every airspeed, as a constant-speed propeller does. Full throttle is the
//! thrust whose shaft power is P_max, the root of `T (V + w(T)) / eta_profile = P_max`
//! ([`ElectricPropulsion::thrust_at_shaft_power_n`]); throttle is the fraction of
//! it ([`crate::dynamics::thrust`]). It falls with airspeed (towards
//! `eta_profile P_max / V`) and with density (static thrust
//! `(2 rho A)^(1/3) (eta_profile P_max)^(2/3)`), so the level-flight envelope closes
//! where the power required reaches P_max: the absolute ceiling. P_max is the
//! aircraft's calibration ([`crate::aircraft::Aircraft::motor_shaft_power_max_w`]):
//! full throttle gives `max_thrust_n` at the paper's trim point (40 m/s, 5000 m), so
//! the paper's trim throttles are unchanged.
//!
//! The battery is a series string of cells with an open-circuit voltage linear in
//! the charge left (from full to empty cell voltage) and an internal resistance R.
//! The current drawn for P_elec at the terminals solves `P = (U_oc - I R) I`:
//! `I = (U_oc - sqrt(U_oc^2 - 4 R P)) / (2 R)`; charge used integrates I,
//! energy used integrates the terminal power U I (what a power monitor measures,
//! as ArduPilot's battery monitor does), both with the trapezoidal rule over the step.
//! Remaining is `1 - used / capacity` (ArduPilot's `capacity_remaining_pct`).
//!
//! At 0 % the pack is used up: the world stops the motor for the rest of the run
//! ([`crate::world::World::battery_exhausted`]), as an ESC's low-voltage cut-off does.

use serde::{Deserialize, Serialize};

use crate::aircraft::Aircraft;
use crate::dynamics::{density, thrust, Controls, State};

/// Newton iterations bounding [`ElectricPropulsion::thrust_at_shaft_power_n`]
/// (quadratic convergence needs some six from its start).
const NEWTON_ITERATIONS_MAX: usize = 40;

/// Joules in a watt-hour.
pub const J_PER_WH: f64 = 3600.0;

/// The propulsion and battery of an aircraft (its file's `[propulsion]` table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElectricPropulsion {
    /// Propeller diameter D, m (the actuator disc's).
    pub propeller_diameter_m: f64,
    /// Propeller profile efficiency: what blade drag and swirl leave of the ideal
    /// (momentum-theory) efficiency, fraction.
    pub profile_efficiency: f64,
    /// Motor and motor-controller efficiency, electrical to shaft power, fraction.
    pub motor_efficiency: f64,
    /// Cells in series.
    pub cells_series: u32,
    /// Open-circuit voltage of a full cell, V.
    pub cell_full_v: f64,
    /// Open-circuit voltage of an empty cell, V.
    pub cell_empty_v: f64,
    /// Internal resistance of the whole pack, ohm.
    pub pack_resistance_ohm: f64,
    /// Capacity, mAh (ArduPilot's BATT_CAPACITY sets it at run time).
    pub capacity_mah: f64,
}

impl Default for ElectricPropulsion {
    /// Assumptions of the size of a two-seat electric trainer (the Pipistrel Velis
    /// Electro, about 600 kg, carries 24.8 kWh): a 1.6 m propeller whose profile
    /// losses leave 0.85 of the ideal efficiency (peak propeller efficiencies are
    /// 0.8-0.88), a motor and controller of 0.93, and a 96-cell lithium-ion string
    /// of 60 Ah (21.6 kWh, 360 V nominal) with 4.2 V full, 3.3 V empty cells and
    /// 0.1 ohm of pack resistance (about 1 milliohm per cell).
    fn default() -> Self {
        Self {
            propeller_diameter_m: 1.6,
            profile_efficiency: 0.85,
            motor_efficiency: 0.93,
            cells_series: 96,
            cell_full_v: 4.2,
            cell_empty_v: 3.3,
            pack_resistance_ohm: 0.1,
            capacity_mah: 60_000.0,
        }
    }
}

impl ElectricPropulsion {
    /// Checks every field; returns the offending field and why.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((field, format!("must be a finite number > 0, got {v}")))
            }
        };
        let fraction = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 1.0 {
                Ok(())
            } else {
                Err((field, format!("must be in (0, 1], got {v}")))
            }
        };
        positive("propulsion.propeller_diameter_m", self.propeller_diameter_m)?;
        fraction("propulsion.profile_efficiency", self.profile_efficiency)?;
        fraction("propulsion.motor_efficiency", self.motor_efficiency)?;
        positive("propulsion.cells_series", f64::from(self.cells_series))?;
        positive("propulsion.cell_empty_v", self.cell_empty_v)?;
        if !(self.cell_full_v.is_finite() && self.cell_full_v > self.cell_empty_v) {
            return Err((
                "propulsion.cell_full_v",
                format!("must exceed cell_empty_v ({}), got {}", self.cell_empty_v, self.cell_full_v),
            ));
        }
        if !(self.pack_resistance_ohm.is_finite() && self.pack_resistance_ohm >= 0.0) {
            return Err(("propulsion.pack_resistance_ohm", format!("must be finite and >= 0, got {}", self.pack_resistance_ohm)));
        }
        positive("propulsion.capacity_mah", self.capacity_mah)
    }

    fn disc_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.propeller_diameter_m * self.propeller_diameter_m / 4.0
    }

    /// Induced velocity at the disc for thrust `thrust_n` at airspeed `v_mps` in air
    /// of density `rho`, m/s.
    pub fn induced_velocity_mps(&self, thrust_n: f64, v_mps: f64, rho: f64) -> f64 {
        let t = thrust_n.max(0.0);
        let v = v_mps.max(0.0);
        -0.5 * v + (0.25 * v * v + t / (2.0 * rho * self.disc_area_m2())).sqrt()
    }

    /// Shaft power for thrust `thrust_n` at airspeed `v_mps` in air of density `rho`, W.
    pub fn shaft_power_w(&self, thrust_n: f64, v_mps: f64, rho: f64) -> f64 {
        let t = thrust_n.max(0.0);
        t * (v_mps.max(0.0) + self.induced_velocity_mps(t, v_mps, rho)) / self.profile_efficiency
    }

    /// Thrust whose shaft power is `shaft_power_w` at airspeed `v_mps` in air of
    /// density `rho`, N: the inverse of [`Self::shaft_power_w`]. With the induced
    /// velocity's root s = sqrt(V^2/4 + T k), k = 1 / (2 rho A), the balance
    /// `T (V/2 + s) = eta_profile P` is the cubic `(s - V/2) (s + V/2)^2 = k eta_profile P`,
    /// convex for s >= V/2; Newton's method from a point right of the root converges
    /// monotonically to it.
    pub fn thrust_at_shaft_power_n(&self, shaft_power_w: f64, v_mps: f64, rho: f64) -> f64 {
        let e = shaft_power_w.max(0.0) * self.profile_efficiency;
        if !(e > 0.0 && rho > 0.0) {
            return 0.0;
        }
        let half_v = 0.5 * v_mps.max(0.0);
        let k = 1.0 / (2.0 * rho * self.disc_area_m2());
        let target = k * e;
        // Both V/2 + target^(1/3) and (V > 0) V/2 + target / V^2 have
        // f(s0) >= target, so are right of the root; the nearer one is taken
        // (the second whenever target < V^3, as in cruise) and saves the cube
        // root and Newton steps in every thrust of every step.
        let mut s =
            half_v + if target < 8.0 * half_v * half_v * half_v { target / (4.0 * half_v * half_v) } else { target.cbrt() };
        for _ in 0..NEWTON_ITERATIONS_MAX {
            let f = (s - half_v) * (s + half_v) * (s + half_v) - target;
            let step = f / ((s + half_v) * (3.0 * s - half_v));
            s -= step;
            // Quadratic convergence: the error left after a step is of the order of its square.
            if step.abs() <= 1e-8 * s {
                break;
            }
        }
        ((s * s - half_v * half_v) / k).max(0.0)
    }

    /// Electrical power into the motor controller, W.
    pub fn electrical_power_w(&self, thrust_n: f64, v_mps: f64, rho: f64) -> f64 {
        self.shaft_power_w(thrust_n, v_mps, rho) / self.motor_efficiency
    }

    /// Propulsive efficiency T V / P_shaft (0 standing still).
    pub fn propulsive_efficiency(&self, thrust_n: f64, v_mps: f64, rho: f64) -> f64 {
        let p = self.shaft_power_w(thrust_n, v_mps, rho);
        if p > 0.0 {
            thrust_n * v_mps.max(0.0) / p
        } else {
            self.profile_efficiency
        }
    }

    /// Open-circuit voltage of the pack with `remaining` (fraction, clamped to 0..1) of its charge, V.
    pub fn open_circuit_v(&self, remaining: f64) -> f64 {
        let cell = self.cell_empty_v + (self.cell_full_v - self.cell_empty_v) * remaining.clamp(0.0, 1.0);
        f64::from(self.cells_series) * cell
    }

    /// Nominal energy of the pack (capacity at its mean open-circuit voltage), Wh.
    pub fn nominal_energy_wh(&self) -> f64 {
        self.capacity_mah / 1000.0 * self.open_circuit_v(0.5)
    }

    /// Current, A, and terminal voltage, V, delivering `power_w` from a pack at
    /// open-circuit voltage `u_oc`. Beyond the pack's maximum power (U_oc^2 / 4R)
    /// it delivers that maximum.
    pub fn current_and_voltage(&self, power_w: f64, u_oc: f64) -> (f64, f64) {
        let p = power_w.max(0.0);
        let r = self.pack_resistance_ohm;
        let current = if r > 0.0 {
            let disc = (u_oc * u_oc - 4.0 * r * p).max(0.0);
            (u_oc - disc.sqrt()) / (2.0 * r)
        } else {
            p / u_oc
        };
        (current, u_oc - current * r)
    }
}

/// What the pack reports: the battery monitor's readings.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BatteryReading {
    /// Terminal voltage, V.
    pub voltage_v: f64,
    /// Current drawn, A.
    pub current_a: f64,
    /// Electrical power drawn at the terminals, W.
    pub power_w: f64,
    /// Charge used since the start, mAh.
    pub consumed_mah: f64,
    /// Energy used since the start, Wh.
    pub consumed_wh: f64,
    /// Charge left, fraction of the capacity (0 when used up).
    pub remaining: f64,
    /// The capacity the remaining is counted against, mAh.
    pub capacity_mah: f64,
}

impl BatteryReading {
    /// Time to empty at the present current, s (None drawing nothing).
    pub fn time_to_empty_s(&self) -> Option<f64> {
        (self.current_a > 0.0).then(|| (self.capacity_mah - self.consumed_mah).max(0.0) * 3.6 / self.current_a)
    }
}

/// The pack's state of charge, integrated step by step (no allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Battery {
    reading: BatteryReading,
}

impl Battery {
    /// A full pack of the aircraft's capacity, nothing drawn.
    pub fn full(p: &ElectricPropulsion) -> Self {
        let u = p.open_circuit_v(1.0);
        Self { reading: BatteryReading { voltage_v: u, remaining: 1.0, capacity_mah: p.capacity_mah, ..Default::default() } }
    }

    /// Changes the capacity (BATT_CAPACITY), keeping the charge used; ignored unless finite and > 0.
    pub fn set_capacity_mah(&mut self, p: &ElectricPropulsion, capacity_mah: f64) {
        if capacity_mah.is_finite() && capacity_mah > 0.0 {
            self.reading.capacity_mah = capacity_mah;
            let r = self.reading;
            let remaining = self.remaining_after(r.consumed_mah);
            let (current_a, voltage_v) = p.current_and_voltage(r.power_w, p.open_circuit_v(remaining));
            self.reading = BatteryReading { remaining, current_a, voltage_v, ..r };
        }
    }

    pub fn capacity_mah(&self) -> f64 {
        self.reading.capacity_mah
    }

    fn remaining_after(&self, consumed_mah: f64) -> f64 {
        (1.0 - consumed_mah / self.reading.capacity_mah).clamp(0.0, 1.0)
    }

    /// Draws electrical power `power_w` (the power at the step's end; the one at its
    /// start is the last reading's) over `dt` s.
    pub fn draw(&mut self, p: &ElectricPropulsion, power_w: f64, dt: f64) {
        let before = self.reading;
        let u_oc = p.open_circuit_v(before.remaining);
        let (current_a, voltage_v) = p.current_and_voltage(power_w, u_oc);
        let power_w = current_a * voltage_v;
        let consumed_mah = before.consumed_mah + 0.5 * (before.current_a + current_a) * dt / 3.6;
        let consumed_wh = before.consumed_wh + 0.5 * (before.power_w + power_w) * dt / J_PER_WH;
        let remaining = self.remaining_after(consumed_mah);
        self.reading = BatteryReading { voltage_v, current_a, power_w, consumed_mah, consumed_wh, remaining, ..before };
    }

    pub fn reading(&self) -> BatteryReading {
        self.reading
    }
}

/// Electrical power the propulsion draws in `state` with `controls` applied, W:
/// the thrust at the applied throttle, at the airspeed and density of the state.
pub fn electrical_power_w(aircraft: &Aircraft, state: &State, controls: &Controls) -> f64 {
    let t = thrust(aircraft, controls.throttle, state.airspeed, state.altitude);
    aircraft.propulsion.electrical_power_w(t, state.airspeed, density(aircraft, state.altitude))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::trim;

    /// At the paper's trim (xi = 0, 40 m/s, 5000 m) the power balance by hand:
    /// T = 1040 N x dt_e; momentum theory's induced velocity and the efficiencies
    /// give P_elec; the thrust power T V is what the drag costs (level and steady).
    #[test]
    fn power_at_the_paper_trim_matches_a_hand_calculation() {
        let a = Aircraft::default_aircraft();
        let t = trim(&a, 40.0, 5000.0, 0.0, 0.0).unwrap();
        let thrust_n = a.max_thrust_n * t.controls.throttle;
        // Independent numbers: ISA density at 5000 m (paper-facts: 0.7361 kg/m^3),
        // a 1.6 m disc (2.0106 m^2).
        let (rho, area, v) = (0.7361, std::f64::consts::PI * 0.64, 40.0);
        let w = -v / 2.0 + (v * v / 4.0 + thrust_n / (2.0 * rho * area)).sqrt();
        let hand_w = thrust_n * (v + w) / 0.85 / 0.93;
        let model_w = electrical_power_w(&a, &t.state, &t.controls);
        assert!((model_w - hand_w).abs() < 1e-3 * hand_w, "{model_w} W vs {hand_w} W by hand");
        // Froude efficiency 2 / (1 + sqrt(1 + T / (qbar A))) agrees with V / (V + w).
        let froude = 2.0 / (1.0 + (1.0 + thrust_n / (0.5 * rho * v * v * area)).sqrt());
        let eta = a.propulsion.propulsive_efficiency(thrust_n, v, rho);
        assert!((eta - 0.85 * froude).abs() < 1e-3, "{eta} vs {}", 0.85 * froude);
        // The trim's thrust power pays the drag: T cos(alpha) = D at level trim.
        let ca = t.state.alpha.cos();
        let no_gust = crate::dynamics::DisturbanceVector::zeros();
        let f = crate::dynamics::forces(&a, 0.0, &t.state.to_vector(), &t.controls.to_vector(), &no_gust);
        assert!((thrust_n * ca - f.drag).abs() < 1e-6 * f.drag, "{} vs {}", thrust_n * ca, f.drag);
        // A plausible cruise: 20 to 40 kW for a 450 kg aircraft at 40 m/s and L/D 7.7.
        assert!((20e3..40e3).contains(&model_w), "{model_w} W");
        // The long span flies the same point for about half the power.
        let t1 = trim(&a, 40.0, 5000.0, 1.0, 0.0).unwrap();
        let p1 = electrical_power_w(&a, &t1.state, &t1.controls);
        assert!(p1 < 0.6 * model_w, "xi 1: {p1} W, xi 0: {model_w} W");
    }

    /// Full throttle is the motor's power through the disc: the paper's thrust at
    /// its point, the shaft power limit at every airspeed and altitude, static thrust
    /// by momentum theory's closed form, and less thrust faster and higher.
    #[test]
    fn full_throttle_thrust_lapses_with_airspeed_and_density_at_the_power_limit() {
        let a = Aircraft::default_aircraft();
        let p = &a.propulsion;
        let p_max = a.motor_shaft_power_max_w();
        let at_paper = a.available_thrust_n(40.0, 5000.0);
        assert!((at_paper - a.max_thrust_n).abs() < 1e-6, "{at_paper} N at the paper's point");
        // Static: T = (2 rho A)^(1/3) (eta_profile P)^(2/3), by hand at ISA sea level.
        let hand = (2.0 * 1.2250 * std::f64::consts::PI * 0.64).cbrt() * (0.85 * p_max).powf(2.0 / 3.0);
        let static_sl = a.available_thrust_n(0.0, 0.0);
        assert!((static_sl - hand).abs() < 2e-3 * hand, "{static_sl} vs {hand}");
        let mut last = f64::INFINITY;
        for h in [-500.0, 0.0, 1500.0, 2500.0, 5000.0, 8000.0] {
            let mut slower = f64::INFINITY;
            for v in [0.0, 10.0, 20.0, 40.0, 60.0, 80.0] {
                let t = a.available_thrust_n(v, h);
                let rho = crate::dynamics::density(&a, h);
                let shaft = p.shaft_power_w(t, v, rho);
                assert!((shaft - p_max).abs() < 1e-9 * p_max, "{shaft} W at {v} m/s, {h} m");
                assert!(t < slower, "{t} N at {v} m/s, {h} m");
                slower = t;
            }
            let static_t = a.available_thrust_n(0.0, h);
            assert!(static_t < last, "static {static_t} N at {h} m");
            last = static_t;
            // Fast, thrust tends to eta_profile P / V.
            let fast = a.available_thrust_n(150.0, h);
            assert!(fast < 0.85 * p_max / 150.0 && fast > 0.8 * 0.85 * p_max / 150.0, "{fast} N");
        }
    }

    #[test]
    fn static_thrust_costs_power_and_idle_none() {
        let p = ElectricPropulsion::default();
        let static_w = p.electrical_power_w(1040.0, 0.0, 1.225);
        // Momentum theory by hand: P = T^1.5 / sqrt(2 rho A) / eta_profile / eta_motor.
        let hand = 1040f64.powf(1.5) / (2.0 * 1.225 * std::f64::consts::PI * 0.64).sqrt() / 0.85 / 0.93;
        assert!((static_w - hand).abs() < 1e-6 * hand, "{static_w} vs {hand}");
        assert_eq!(p.electrical_power_w(0.0, 40.0, 1.225), 0.0);
        assert_eq!(p.propulsive_efficiency(1040.0, 0.0, 1.225), 0.0);
    }

    /// Constant power for an hour: the energy is P x 1 h (less the small I^2 R
    /// asymmetry: the terminal power is what is drawn); the charge follows the
    /// current; the voltage sags as the charge goes.
    #[test]
    fn a_steady_draw_integrates_energy_and_charge() {
        let p = ElectricPropulsion::default();
        let mut b = Battery::full(&p);
        let full = b.reading();
        assert_eq!((full.remaining, full.voltage_v), (1.0, 96.0 * 4.2));
        let watts = 20_000.0;
        for _ in 0..36_000 {
            b.draw(&p, watts, 0.1);
        }
        let r = b.reading();
        assert!((r.consumed_wh - 20_000.0).abs() < 20.0, "{} Wh", r.consumed_wh);
        assert!((r.power_w - watts).abs() < 1e-6 * watts);
        assert!((r.voltage_v * r.current_a - watts).abs() < 1e-6 * watts);
        assert!((r.remaining - (1.0 - r.consumed_mah / 60_000.0)).abs() < 1e-12);
        assert!(r.voltage_v < full.voltage_v && r.remaining < 1.0 && r.remaining > 0.0, "{r:?}");
        // 20 kWh from a 21.6 kWh pack leaves about 7 % (the sag costs a little charge).
        assert!((0.02..0.12).contains(&r.remaining), "{r:?}");
        let mut big = b;
        big.set_capacity_mah(&p, 120_000.0);
        assert!((big.reading().remaining - (1.0 - r.consumed_mah / 120_000.0)).abs() < 1e-12);
        big.set_capacity_mah(&p, f64::NAN);
        assert_eq!(big.capacity_mah(), 120_000.0);
    }

    #[test]
    fn bad_files_are_refused_by_field() {
        let bad = ElectricPropulsion { cell_full_v: 3.0, ..Default::default() };
        assert_eq!(bad.validate().unwrap_err().0, "propulsion.cell_full_v");
        let bad = ElectricPropulsion { motor_efficiency: 1.2, ..Default::default() };
        assert_eq!(bad.validate().unwrap_err().0, "propulsion.motor_efficiency");
        assert!(ElectricPropulsion::default().validate().is_ok());
    }
}
