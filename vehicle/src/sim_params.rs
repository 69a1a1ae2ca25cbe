//! The simulation's own parameters, in ArduPilot SITL's SIM_ style: the
//! paper's periodic disturbance, steady wind, turbulence, the seed, and the
//! injected faults ([`crate::faults`]); and the battery's BATT_CAPACITY, which
//! ArduPilot's battery monitor owns and which here sizes the simulated pack itself
//! (the monitor reads the pack exactly). The vehicle owns them and applies them
//! to the world; the autopilot never sees them. Their names live with the rest
//! of the vehicle's vocabulary in [`autopilot::vehicle::names`], because the
//! bridge writes the fault parameters for MAV_CMD_INJECT_FAILURE.

use autopilot::vehicle::{names, Counterpart, ParamDescriptor, ParamKind, ParamTable};
use sim::disturbance::DisturbanceSpec;
use sim::World;

/// The SIM_ parameters' descriptors.
#[rustfmt::skip]
pub fn descriptors() -> Vec<ParamDescriptor> {
    use Counterpart::{ArduPlane, MorphsimOnly, Sitl, SitlDiffers};
    use ParamKind::{Float, Int};
    let p = |name, kind, default, min, max, unit, description, counterpart| ParamDescriptor { name, kind, default, min, max, unit, description, counterpart };
    vec![
        p(names::SIM_DIST_ENABLE, Int, 0.0, 0.0, 1.0, "", "Inject the periodic disturbance", MorphsimOnly),
        p(names::SIM_DIST_FORCE, Float, 100.0, 0.0, 1000.0, "N", "Peak disturbance force on lift and drag", MorphsimOnly),
        p(names::SIM_DIST_MOMENT, Float, 100.0, 0.0, 1000.0, "N.m", "Peak disturbance pitching moment", MorphsimOnly),
        p(names::SIM_DIST_PERIOD, Float, std::f64::consts::TAU, 0.1, 100.0, "s", "Disturbance period", MorphsimOnly),
        p(names::SIM_WIND_SPD, Float, 0.0, 0.0, 30.0, "m/s", "Steady wind speed", Sitl),
        p(names::SIM_WIND_DIR, Float, 0.0, 0.0, 360.0, "deg", "Direction the steady wind blows from, clockwise from north", Sitl),
        p(names::SIM_WIND_TURB, Float, 0.0, 0.0, 10.0, "m/s", "Turbulence intensity", Sitl),
        p(names::SIM_SEED, Int, 0.0, 0.0, 16_777_216.0, "", "Mixed into the scenario's gust seed (0: the scenario's alone)", MorphsimOnly),
        // MAV_CMD_INJECT_FAILURE writes these when SIM_FAIL_EN = 1.
        p(names::SIM_FAIL_EN, Int, 0.0, 0.0, 1.0, "", "Accept MAV_CMD_INJECT_FAILURE", MorphsimOnly),
        p(names::SIM_FLT_ELEV, Int, 0.0, 0.0, 2.0, "", "Elevator fault: 0 healthy, 1 stuck where it is, 2 travel limited", MorphsimOnly),
        p(names::SIM_FLT_ELEV_FR, Float, 0.25, 0.0, 1.0, "", "Travel fraction of a limited elevator", MorphsimOnly),
        p(names::SIM_FLT_THR_MAX, Float, 1.0, 0.0, 1.0, "", "Largest throttle the engine delivers (0 thrust lost)", MorphsimOnly),
        p(names::SIM_FLT_MORPH, Int, 0.0, 0.0, 1.0, "", "Morph actuator jammed where it is", MorphsimOnly),
        p(names::SIM_FLT_SOLVER, Int, 0.0, 0.0, 1.0, "", "Every QP solve reports failure", MorphsimOnly),
        p(names::SIM_ARSPD_RND, Float, 0.0, 0.0, 20.0, "m/s", "Airspeed sensor noise, 1 sigma (SITL's is on the differential pressure, Pa)", SitlDiffers),
        p(names::SIM_AOA_RND_DEG, Float, 0.0, 0.0, 10.0, "deg", "Angle-of-attack sensor noise, 1 sigma", MorphsimOnly),
        p(names::SIM_ATT_RND_DEG, Float, 0.0, 0.0, 10.0, "deg", "Pitch-attitude noise, 1 sigma", MorphsimOnly),
        p(names::SIM_GYR_RND_DPS, Float, 0.0, 0.0, 50.0, "deg/s", "Pitch-rate (gyro) noise, 1 sigma", MorphsimOnly),
        p(names::SIM_BARO_RND, Float, 0.0, 0.0, 100.0, "m", "Barometric altitude noise, 1 sigma", Sitl),
        p(names::BATT_CAPACITY, Int, sim::propulsion::ElectricPropulsion::default().capacity_mah, 1.0, 10_000_000.0, "mAh",
          "Capacity of the propulsion battery (the aircraft file's at start)", ArduPlane),
    ]
}

/// The SIM_ parameters alone, at their defaults (what a bare-controller flight,
/// which has no autopilot, keeps its injected faults in).
pub fn table() -> ParamTable {
    match ParamTable::new(descriptors()) {
        Ok(t) => t,
        Err(e) => unreachable!("the SIM_ parameter list is checked by a unit test: {e}"),
    }
}

/// The vehicle's whole table: the autopilot's parameters (same indices as in the
/// autopilot's own table) followed by the SIM_ ones and ArduPlane's stored ones
/// ([`crate::stored_params`]), which come last so the lookups of the loop stay short.
pub fn vehicle_table(autopilot: &ParamTable) -> ParamTable {
    let mut d: Vec<ParamDescriptor> = autopilot.iter().map(|(d, _)| d.clone()).collect();
    d.extend(descriptors());
    d.extend(crate::stored_params::descriptors());
    let mut table = match ParamTable::new(d) {
        Ok(t) => t,
        Err(e) => unreachable!("autopilot, SIM_ and stored parameter lists overlap: {e}"),
    };
    for (i, (_, v)) in autopilot.iter().enumerate() {
        let _ = table.set(i, v);
    }
    table
}

/// The vehicle's parameter table as Markdown (`morphsim params --markdown`):
/// the autopilot's parameters, then the SIM_ ones, then ArduPlane's stored ones, each
/// with its type, default, range, unit, description and ArduPilot counterpart (which
/// says whether writing it changes anything). `docs/commands-and-parameters.md` embeds it,
/// and `tests/docs.rs` checks the two agree.
pub fn markdown_table() -> String {
    fn num(x: f64) -> String {
        // A stored REAL32's range is the type's.
        if x.abs() >= 1e12 {
            return format!("{x:e}");
        }
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }
    let mut out = String::from(
        "| name | type | default | min | max | unit | meaning | ArduPilot |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for d in autopilot::vehicle::default_params().into_iter().chain(descriptors()).chain(crate::stored_params::descriptors()) {
        let kind = d.kind.label();
        out.push_str(&format!(
            "| `{}` | {kind} | {} | {} | {} | {} | {} | {} |\n",
            d.name,
            num(d.default),
            num(d.min),
            num(d.max),
            d.unit,
            d.description.replace('|', "\\|"),
            d.counterpart.label()
        ));
    }
    out
}

/// Whether `name` is one of the simulation's own parameters (the SIM_ ones and the
/// battery's capacity; the rest of BATT_ is the autopilot's monitor).
pub fn is_sim_param(name: &str) -> bool {
    name.starts_with("SIM_") || name == names::BATT_CAPACITY
}

/// The battery capacity the parameters ask for, mAh.
pub fn battery_capacity_mah(params: &ParamTable) -> Option<f64> {
    params.get(names::BATT_CAPACITY)
}

/// The disturbances the world flies from `now_s` on: the scenario's, plus the
/// periodic disturbance and the turbulence the parameters ask for.
pub fn disturbances(params: &ParamTable, scenario: &[DisturbanceSpec], world: &World, now_s: f64) -> Vec<DisturbanceSpec> {
    let get = |name: &str| params.get(name).unwrap_or(0.0);
    let mut specs = scenario.to_vec();
    if get(names::SIM_DIST_ENABLE) >= 1.0 {
        let force = get(names::SIM_DIST_FORCE);
        specs.push(DisturbanceSpec::Periodic {
            period_s: get(names::SIM_DIST_PERIOD),
            lift_n: force,
            drag_n: force,
            moment_nm: get(names::SIM_DIST_MOMENT),
            start_s: now_s,
            end_s: f64::INFINITY,
        });
    }
    let sigma_w = get(names::SIM_WIND_TURB);
    if sigma_w > 0.0 {
        specs.push(world.turbulence(sigma_w, now_s));
    }
    specs
}

/// Steady wind the parameters ask for: speed, m/s, and the direction it blows from, rad.
pub fn wind(params: &ParamTable) -> (f64, f64) {
    (params.get(names::SIM_WIND_SPD).unwrap_or(0.0), params.get(names::SIM_WIND_DIR).unwrap_or(0.0).to_radians())
}

/// Seed of the gusts: the scenario's, mixed with `SIM_SEED`.
pub fn seed(params: &ParamTable, scenario_seed: u64) -> u64 {
    scenario_seed ^ (params.get(names::SIM_SEED).unwrap_or(0.0) as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_has_a_descriptor_in_the_vehicle_table() {
        let table = vehicle_table(&ParamTable::with_defaults());
        let source = include_str!("../../interface/src/names.rs");
        let names: Vec<&str> = source.lines().filter_map(|l| l.trim().strip_prefix("pub const ")?.split('"').nth(1)).collect();
        assert!(names.len() > 50, "parsed only {} names", names.len());
        let missing: Vec<&str> = names.iter().copied().filter(|n| table.get(n).is_none()).collect();
        assert!(missing.is_empty(), "names without a descriptor: {missing:?}");
    }

    #[test]
    fn the_lists_are_valid_and_disjoint() {
        let sim = table();
        assert!(sim.iter().all(|(d, _)| is_sim_param(d.name)));
        let ap = ParamTable::with_defaults();
        assert!(ap.iter().all(|(d, _)| !is_sim_param(d.name)), "the autopilot owns no SIM_ parameter");
        let v = vehicle_table(&ap);
        assert_eq!(v.len(), ap.len() + sim.len() + crate::stored_params::descriptors().len());
        for (i, (d, value)) in ap.iter().enumerate() {
            assert_eq!((v.descriptor(i).map(|e| e.name), v.value(i)), (Some(d.name), Some(value)));
        }
    }
}
