//! Every float field of every mission item the vehicle flies set to NaN, +inf, -inf
//! and out-of-range values in turn (one table). Items reach the vehicle through this
//! one translation whether they come as MISSION_ITEM, MISSION_ITEM_INT, a `.plan` or a
//! `QGC WPL 110` file, so the table covers all four. A field the item reads refuses
//! the item and the refusal names that parameter (the bridge turns it into
//! MISSION_ACK INVALID_PARAMn); NaN where MAVLink gives it a meaning (a waypoint's
//! yaw, the actuator set) is accepted; a field the item does not read changes nothing.

use missions::item::{self, cmd, frame, ItemContext, ItemError, RawItem};
use missions::{Mission, MissionError, MissionLimits};

const CTX: ItemContext =
    ItemContext { home_altitude_m: Some(488.0), morph_servo_channel: 9.0, cruise_airspeed_mps: 40.0, first_seq: 0 };
const LIMITS: MissionLimits =
    MissionLimits { altitude_min_m: 500.0, altitude_max_m: 8000.0, airspeed_min_mps: 25.0, airspeed_max_mps: 60.0 };

const NAN: f64 = f64::NAN;
const LAT: f64 = 47.397742;
const LON: f64 = 8.545594;

#[derive(Debug, Clone, Copy)]
enum Field {
    /// Not read: any value leaves the item as the baseline's.
    Unused,
    /// Read: infinities and `out` refuse the item naming this parameter; NaN refuses it
    /// too unless `nan_ok` (MAVLink's "no change"/"default", accepted).
    Used { nan_ok: bool, out: &'static [f64] },
}
use Field::{Unused, Used};

const fn used(out: &'static [f64]) -> Field {
    Used { nan_ok: false, out }
}

struct ItemCase {
    command: u16,
    frame: u8,
    baseline: [f64; 7],
    fields: [Field; 7],
}

fn table() -> Vec<ItemCase> {
    const LAT_OUT: &[f64] = &[91.0, -91.0, 1e9];
    const LON_OUT: &[f64] = &[181.0, -181.0, 1e9];
    const ALT_OUT: &[f64] = &[100.0, 9000.0, -1e6];
    const RADIUS_OUT: &[f64] = &[20_000.0, -20_000.0];
    let u = Unused;
    let position = |p1: Field, p2: Field, p3: Field| [p1, p2, p3, u, used(LAT_OUT), used(LON_OUT), used(ALT_OUT)];
    vec![
        ItemCase {
            command: cmd::NAV_WAYPOINT,
            frame: frame::GLOBAL,
            baseline: [0.0, 50.0, 0.0, NAN, LAT, LON, 5000.0],
            // Hold time, pass radius and yaw are not flown (documented in item.rs).
            fields: position(u, used(&[-1.0, 20_000.0]), u),
        },
        ItemCase {
            command: cmd::NAV_LOITER_UNLIM,
            frame: frame::GLOBAL,
            baseline: [0.0, 0.0, 80.0, NAN, LAT, LON, 5000.0],
            fields: position(u, u, used(RADIUS_OUT)),
        },
        ItemCase {
            command: cmd::NAV_LOITER_TURNS,
            frame: frame::GLOBAL_RELATIVE_ALT,
            baseline: [2.0, 0.0, 80.0, 0.0, LAT, LON, 4512.0],
            // Above home (488 m): 0 is 488 m AMSL, below the 500 m floor.
            fields: {
                let mut f = position(used(&[-1.0, 1e4]), u, used(RADIUS_OUT));
                f[6] = used(&[0.0, 7600.0, -1e6]);
                f
            },
        },
        ItemCase {
            command: cmd::NAV_LOITER_TIME,
            frame: frame::GLOBAL,
            baseline: [30.0, 0.0, 80.0, 0.0, LAT, LON, 5000.0],
            fields: position(used(&[-1.0, 1e6]), u, used(RADIUS_OUT)),
        },
        ItemCase { command: cmd::NAV_RETURN_TO_LAUNCH, frame: frame::MISSION, baseline: [0.0; 7], fields: [u; 7] },
        ItemCase {
            command: cmd::CONDITION_DELAY,
            frame: frame::MISSION,
            baseline: [10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[-1.0, 1e6]), u, u, u, u, u, u],
        },
        ItemCase {
            command: cmd::DO_JUMP,
            frame: frame::MISSION,
            // Jumps to item 0 (the waypoint before it) twice; -1 repeats for ever.
            baseline: [0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[-1.0, 0.5, 5.0]), used(&[-2.0, 0.5, 1e6]), u, u, u, u, u],
        },
        ItemCase {
            command: cmd::DO_CHANGE_SPEED,
            frame: frame::MISSION,
            baseline: [0.0, 45.0, -1.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[2.0, 0.5, -1.0]), used(&[5.0, 1000.0, -1.0, 0.0]), u, u, u, u, u],
        },
        ItemCase {
            command: cmd::DO_SET_SERVO,
            frame: frame::MISSION,
            baseline: [9.0, 1500.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[3.0, 9.5]), used(&[999.0, 2001.0]), u, u, u, u, u],
        },
        ItemCase {
            command: cmd::DO_CHANGE_ALTITUDE,
            frame: frame::MISSION,
            baseline: [5100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            // p2, the frame: NaN is the default (AMSL).
            fields: [used(ALT_OUT), Used { nan_ok: true, out: &[1.5, 10.0, -1.0, 300.0] }, u, u, u, u, u],
        },
        ItemCase {
            command: cmd::DO_SET_ACTUATOR,
            frame: frame::MISSION,
            baseline: [0.5, NAN, NAN, NAN, 0.0, 0.0, 0.0],
            // p1 NaN would be "no change", an item that does nothing: refused (documented).
            fields: [used(&[1.5, -2.0]), u, u, u, u, u, Used { nan_ok: true, out: &[1.0, -1.0, 0.5] }],
        },
    ]
}

/// The mission a case is checked in: a waypoint first, so that a jump has a target.
fn load(raw: &RawItem) -> Result<Mission, ItemError> {
    let first = item::from_raw(
        &RawItem { command: cmd::NAV_WAYPOINT, frame: frame::GLOBAL, params: [0.0, 0.0, 0.0, NAN, LAT, LON, 5000.0] },
        &CTX,
    )?;
    Ok(Mission { items: vec![first, item::from_raw(raw, &CTX)?] })
}

/// The parameter a refusal names, where it names one.
fn refused_param(command: u16, item: &RawItem) -> Result<Option<u8>, ()> {
    match load(item) {
        Err(ItemError::InvalidParam { param, .. }) => Ok(Some(param)),
        Err(_) => Ok(None),
        Ok(mission) => match mission.validate(&LIMITS) {
            Ok(()) => Err(()),
            Err(MissionError::NotFinite { field, .. } | MissionError::OutOfRange { field, .. }) => {
                Ok(item::param_of(command, field))
            }
            Err(_) => Ok(None),
        },
    }
}

#[test]
fn every_float_field_of_every_item_nan_inf_and_out_of_range() {
    let mut failures = Vec::new();
    let mut checked = 0;
    for case in table() {
        let baseline = RawItem { command: case.command, frame: case.frame, params: case.baseline };
        let expected = load(&baseline).expect("baseline translates");
        expected.validate(&LIMITS).unwrap_or_else(|e| panic!("baseline of {}: {e}", case.command));
        for (k, field) in case.fields.iter().enumerate() {
            let n = k as u8 + 1;
            let values: Vec<(f64, bool)> = match *field {
                Unused => [NAN, f64::INFINITY, f64::NEG_INFINITY, 1e30, -1e30].iter().map(|&v| (v, true)).collect(),
                Used { nan_ok, out } => std::iter::once((NAN, nan_ok))
                    .chain([f64::INFINITY, f64::NEG_INFINITY].into_iter().chain(out.iter().copied()).map(|v| (v, false)))
                    .collect(),
            };
            for (value, accepted) in values {
                checked += 1;
                let mut raw = baseline;
                raw.params[k] = value;
                let what = format!("command {} param{n} = {value}", case.command);
                let outcome = refused_param(case.command, &raw);
                match (accepted, outcome) {
                    (true, Err(())) => {
                        // Accepted: for an unused field the item must be the baseline's.
                        if matches!(field, Unused) && load(&raw).ok() != Some(expected.clone()) {
                            failures.push(format!("{what}: unused field changed the item"));
                        }
                    }
                    (true, Ok(p)) => failures.push(format!("{what}: refused (param {p:?}), expected accepted")),
                    (false, Err(())) => failures.push(format!("{what}: accepted, expected refused")),
                    (false, Ok(Some(p))) if p != n => failures.push(format!("{what}: refusal names param{p}")),
                    (false, Ok(_)) => {}
                }
            }
        }
    }
    assert!(checked > 250, "{checked}");
    assert!(failures.is_empty(), "{} of {checked} cases failed:\n{}", failures.len(), failures.join("\n"));
}
