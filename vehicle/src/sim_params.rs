//! The simulation's parameters in the vehicle's list: `sim` owns the SIM_ ones
//! ([`sim::sitl`]: names, specifications, values, and the world applies them),
//! described here as the vehicle's parameter table shows them; and the battery's
//! BATT_CAPACITY, which ArduPilot's battery monitor owns and which here sizes the
//! simulated pack itself (the monitor reads the pack exactly). The autopilot never
//! sees them.

use autopilot::vehicle::{names, Counterpart, ParamDescriptor, ParamKind, ParamTable};
use sim::sitl::{SitlCounterpart, SPECS};

/// The SIM_ parameters' descriptors.
pub fn descriptors() -> Vec<ParamDescriptor> {
    let mut d: Vec<ParamDescriptor> = SPECS
        .iter()
        .map(|s| ParamDescriptor {
            name: s.name,
            kind: if s.integer { ParamKind::Int } else { ParamKind::Float },
            default: s.default,
            min: s.min,
            max: s.max,
            unit: s.unit,
            description: s.description,
            counterpart: match s.counterpart {
                SitlCounterpart::Sitl => Counterpart::Sitl,
                SitlCounterpart::SitlDiffers => Counterpart::SitlDiffers,
                SitlCounterpart::MorphsimOnly => Counterpart::MorphsimOnly,
            },
        })
        .collect();
    d.push(ParamDescriptor {
        name: names::BATT_CAPACITY,
        kind: ParamKind::Int,
        default: sim::propulsion::ElectricPropulsion::default().capacity_mah,
        min: 1.0,
        max: 10_000_000.0,
        unit: "mAh",
        description: "Capacity of the propulsion battery (the aircraft file's at start)",
        counterpart: Counterpart::ArduPlane,
    });
    d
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_has_a_descriptor_in_the_vehicle_table() {
        let table = vehicle_table(&ParamTable::with_defaults());
        let source = [include_str!("../../interface/src/names.rs"), include_str!("../../sim/src/sitl/names.rs")].concat();
        let names: Vec<&str> = source.lines().filter_map(|l| l.trim().strip_prefix("pub const ")?.split('"').nth(1)).collect();
        assert!(names.len() > 50, "parsed only {} names", names.len());
        let missing: Vec<&str> = names.iter().copied().filter(|n| table.get(n).is_none()).collect();
        assert!(missing.is_empty(), "names without a descriptor: {missing:?}");
    }

    #[test]
    fn the_lists_are_valid_and_disjoint() {
        let sim = descriptors();
        assert!(sim.iter().all(|d| is_sim_param(d.name)));
        let ap = ParamTable::with_defaults();
        assert!(ap.iter().all(|(d, _)| !is_sim_param(d.name)), "the autopilot owns no SIM_ parameter");
        let v = vehicle_table(&ap);
        assert_eq!(v.len(), ap.len() + sim.len() + crate::stored_params::descriptors().len());
        for (i, (d, value)) in ap.iter().enumerate() {
            assert_eq!((v.descriptor(i).map(|e| e.name), v.value(i)), (Some(d.name), Some(value)));
        }
    }
}
