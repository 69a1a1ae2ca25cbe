//! Bad input end to end, against the real vehicle (`SimVehicle`: plant, autopilot and
//! parameters) behind the MAVLink bridge on loopback:
//!
//! - every float field of every handled command and message set to NaN, +inf, -inf
//!   and out-of-range values in turn (one table): a used field is DENIED with a
//!   STATUSTEXT and the vehicle's state unchanged, except where MAVLink gives NaN a
//!   meaning ("no change", "default"), which then holds; a field the command does not
//!   use changes nothing about its answer;
//! - every parameter written with NaN, infinities and values outside its range: the
//!   PARAM_VALUE answer holds the old value, with a STATUSTEXT;
//! - garbage, truncated, bad-CRC and oversized datagrams are counted (SYS_STATUS
//!   errors_comm) and dropped, and the vehicle keeps flying and answering.
//!
//! - every refusal of a fence or rally upload (one table): the MISSION_ACK code and a
//!   STATUSTEXT naming the item, the stored fence unchanged.
//!
//! Mission items' float fields are checked in `bad_mission_items.rs` (the same
//! translation serves MISSION_ITEM, MISSION_ITEM_INT and the mission files).

#![allow(deprecated)]

use std::time::Duration;

use autopilot::vehicle::{FlightMode, TrackedSetpoints};
use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MavParamError, MavParamType, PositionTargetTypemask,
    COMMAND_INT_DATA, MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_LIST_DATA, PARAM_SET_DATA,
    SET_HOME_POSITION_DATA, SET_POSITION_TARGET_GLOBAL_INT_DATA,
};
use mavlink::MAVLinkV2MessageRaw;
use mavlink_bridge::wire;
use tokio::time::{timeout, Instant};

use crate::common;
use common::*;

/// The real vehicle at speed-up 4 behind a bridge.
async fn start() -> Harness {
    Harness::start(4.0, |_| {}).await
}

/// What a refused command must leave as it was.
#[derive(Debug, Clone, PartialEq)]
struct State {
    mode: FlightMode,
    armed: bool,
    targets: TrackedSetpoints,
    mission_seq: u16,
    mission_count: u16,
    params: Vec<f64>,
}

impl Harness {
    /// Sends `msg` and waits for the ACK of `command`: (result, STATUSTEXTs seen first).
    async fn command(&mut self, msg: &MavMessage, command: u16) -> (Option<u8>, Vec<String>) {
        self.drain().await;
        self.send_v2(msg).await;
        let mut texts = Vec::new();
        let result = self
            .wait_for(Duration::from_secs(3), |frame| {
                if frame.message_id == wire::COMMAND_ACK_ID {
                    let p = frame.payload();
                    let ack_command = u16::from_le_bytes([p[0], p.get(1).copied().unwrap_or(0)]);
                    if ack_command == command {
                        return Some(p.get(2).copied().unwrap_or(0));
                    }
                }
                if let Ok(MavMessage::STATUSTEXT(t)) = frame.parse() {
                    texts.push(t.text.to_str().unwrap_or("").to_owned());
                }
                None
            })
            .await;
        (result, texts)
    }

    /// Waits until the vehicle has published two more steps, so the snapshot includes
    /// everything a command just did.
    async fn settle(&mut self) {
        let tick = self.telemetry.borrow().tick;
        let _ = timeout(Duration::from_secs(2), async {
            while self.telemetry.borrow().tick < tick + 2 {
                if self.telemetry.changed().await.is_err() {
                    break;
                }
            }
        })
        .await;
    }

    async fn state(&mut self) -> State {
        self.settle().await;
        let t = *self.telemetry.borrow();
        let params = self.params.borrow().iter().map(|(_, v)| v).collect();
        State {
            mode: t.mode,
            armed: t.armed,
            targets: t.setpoints,
            mission_seq: t.mission_seq,
            mission_count: t.mission_count,
            params,
        }
    }

    /// GUIDED at 5000 m, 40 m/s, xi 0: the state every case starts from. In GUIDED the
    /// targets change only on command.
    async fn reset(&mut self) {
        let steps: [(MavCmd, [f32; 7]); 4] = [
            (MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            (MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE, [5000.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            (MavCmd::MAV_CMD_DO_CHANGE_SPEED, [0.0, 40.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
            (MavCmd::MAV_CMD_DO_SET_ACTUATOR, [-1.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN, f32::NAN, 0.0]),
        ];
        for (cmd, p) in steps {
            let (result, texts) = self.command(&long(cmd, p), cmd as u16).await;
            assert_eq!(result, Some(ACCEPTED), "reset step {cmd:?} {p:?}: {texts:?}");
        }
    }
}

fn long(cmd: MavCmd, p: [f32; 7]) -> MavMessage {
    command(cmd, p, 0)
}

/// COMMAND_INT with `p[4]`, `p[5]` as x and y (degE7; non-finite become 0) and `p[6]` as z.
fn int(cmd: MavCmd, p: [f32; 7]) -> MavMessage {
    let degree_e7 = |v: f32| if v.is_finite() { v as i32 } else { 0 };
    MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        x: degree_e7(p[4]),
        y: degree_e7(p[5]),
        z: p[6],
        command: cmd,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL,
        current: 0,
        autocontinue: 0,
    })
}

/// What a field's bad values must lead to.
#[derive(Debug, Clone, Copy)]
enum Field {
    /// Not read by the command: any value leaves the answer as it is with a clean
    /// field (and the command does what it does).
    Unused,
    /// Read by the command: infinities and `out` are DENIED with a STATUSTEXT and
    /// change nothing; NaN as `nan` says. `keep` are values MAVLink defines as "no
    /// change": ACCEPTED, nothing changes.
    Used { nan: Nan, out: &'static [f32], keep: &'static [f32] },
}

#[derive(Debug, Clone, Copy)]
enum Nan {
    /// No meaning: DENIED like any bad value.
    Denied,
    /// "No change": ACCEPTED, nothing changes.
    NoChange,
    /// "Use the default": the same answer as the baseline.
    Default,
}

use Field::{Unused, Used};

const fn used(out: &'static [f32]) -> Field {
    Used { nan: Nan::Denied, out, keep: &[] }
}

/// One command: a valid baseline and what each of its seven fields means.
struct CommandCase {
    command: MavCmd,
    baseline: [f32; 7],
    fields: [Field; 7],
}

const NAN: f32 = f32::NAN;

/// Every command the bridge handles (translate.rs), with MAVLink's parameter meanings.
fn command_table() -> Vec<CommandCase> {
    use MavCmd::*;
    const ALT_OUT: &[f32] = &[1e6, -1e6, 100.0, 9000.0];
    const SPEED_TYPE_OUT: &[f32] = &[2.0, 3.0, -1.0, 0.5];
    const SPEED_OUT: &[f32] = &[1000.0, 5.0, 0.0, -3.0, 61.0];
    let u = Unused;
    vec![
        CommandCase {
            command: MAV_CMD_DO_SET_MODE,
            baseline: [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[0.0, 256.0, -1.0]), used(&[2.5, -1.0, 1e9, 1.0]), u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_COMPONENT_ARM_DISARM,
            baseline: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            // param2 is "force" only when it is the magic 21196; anything else is no force.
            fields: [used(&[0.5, 2.0, -1.0]), u, u, u, u, u, u],
        },
        CommandCase { command: MAV_CMD_NAV_TAKEOFF, baseline: [0.0; 7], fields: [u; 7] },
        CommandCase { command: MAV_CMD_NAV_LAND, baseline: [0.0; 7], fields: [u; 7] },
        CommandCase { command: MAV_CMD_NAV_RETURN_TO_LAUNCH, baseline: [0.0; 7], fields: [u; 7] },
        // Loiter where the vehicle is: radius and position are not read (documented).
        CommandCase { command: MAV_CMD_NAV_LOITER_UNLIM, baseline: [0.0; 7], fields: [u; 7] },
        CommandCase { command: MAV_CMD_MISSION_START, baseline: [0.0; 7], fields: [u; 7] },
        CommandCase {
            command: MAV_CMD_DO_CHANGE_ALTITUDE,
            baseline: [5100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(ALT_OUT), Used { nan: Nan::Default, out: &[10.0, 1.5, -1.0, 300.0], keep: &[] }, u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_GUIDED_CHANGE_ALTITUDE,
            baseline: [0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 5100.0],
            fields: [u, u, u, u, u, u, used(ALT_OUT)],
        },
        CommandCase {
            command: MAV_CMD_DO_REPOSITION,
            baseline: [-1.0, 1.0, 0.0, NAN, 0.0, 0.0, 5100.0],
            // x = y = 0: no position, only the altitude (documented); NaN altitude is "keep".
            fields: [u, u, u, u, u, u, Used { nan: Nan::NoChange, out: ALT_OUT, keep: &[] }],
        },
        CommandCase {
            command: MAV_CMD_DO_CHANGE_SPEED,
            baseline: [0.0, 45.0, -1.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(SPEED_TYPE_OUT), Used { nan: Nan::Denied, out: SPEED_OUT, keep: &[-1.0] }, u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_GUIDED_CHANGE_SPEED,
            baseline: [0.0, 45.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(SPEED_TYPE_OUT), Used { nan: Nan::Denied, out: SPEED_OUT, keep: &[-1.0] }, u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_DO_SET_ACTUATOR,
            baseline: [0.5, NAN, NAN, NAN, NAN, NAN, 0.0],
            fields: [
                Used { nan: Nan::NoChange, out: &[1.5, -2.0, 1e9], keep: &[] },
                u,
                u,
                u,
                u,
                u,
                // The actuator set: NaN is set 0, as in a mission item.
                Used { nan: Nan::Default, out: &[1.0, 2.0, -1.0, 0.5], keep: &[] },
            ],
        },
        CommandCase {
            command: MAV_CMD_DO_SET_SERVO,
            baseline: [9.0, 1600.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[3.0, 9.5, -1.0]), used(&[999.0, 2001.0, -5.0, 1e9]), u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_SET_MESSAGE_INTERVAL,
            baseline: [30.0, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[-1.0, 1e9, 0.5]), used(&[-5.0, -0.5]), u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_GET_MESSAGE_INTERVAL,
            baseline: [30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[-1.0, 1e9, 0.5]), u, u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_REQUEST_MESSAGE,
            baseline: [30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [used(&[-1.0, 1e9, 0.5]), u, u, u, u, u, u],
        },
        CommandCase {
            command: MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
            baseline: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [u; 7],
        },
        CommandCase { command: MAV_CMD_GET_HOME_POSITION, baseline: [0.0; 7], fields: [u; 7] },
        // Home is fixed at the start (UNSUPPORTED); a point off the globe is DENIED first.
        CommandCase {
            command: MAV_CMD_DO_SET_HOME,
            baseline: [0.0, 0.0, 0.0, 0.0, 47.4, 8.5, 488.0],
            fields: [u, u, u, u, used(&[95.0, -90.5, 1e9]), used(&[500.0, -180.5]), u],
        },
        CommandCase {
            command: MAV_CMD_DO_SET_MISSION_CURRENT,
            baseline: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            fields: [Used { nan: Nan::Denied, out: &[1e9, 0.5, -2.0], keep: &[-1.0] }, u, u, u, u, u, u],
        },
    ]
}

/// The values a field is set to in turn: the non-finite three, then the case's own.
fn bad_values(field: Field) -> Vec<(f32, Expect)> {
    let mut v = Vec::new();
    match field {
        Unused => {
            for x in [NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30] {
                v.push((x, Expect::AsBaseline));
            }
        }
        Used { nan, out, keep } => {
            v.push((
                NAN,
                match nan {
                    Nan::Denied => Expect::Denied,
                    Nan::NoChange => Expect::NoChange,
                    Nan::Default => Expect::AsBaseline,
                },
            ));
            for x in [f32::INFINITY, f32::NEG_INFINITY].iter().chain(out) {
                v.push((*x, Expect::Denied));
            }
            for x in keep {
                v.push((*x, Expect::NoChange));
            }
        }
    }
    v
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    Denied,
    NoChange,
    AsBaseline,
}

/// Commands only taken as COMMAND_INT (UNSUPPORTED as COMMAND_LONG, as on ArduPlane).
const INT_ONLY: [MavCmd; 1] = [MavCmd::MAV_CMD_DO_REPOSITION];

/// Which fields a COMMAND_INT carries as floats: param1..4 and z (x, y are integers).
const INT_FLOAT_FIELDS: [usize; 5] = [0, 1, 2, 3, 6];

#[tokio::test]
async fn every_float_field_of_every_command_nan_inf_and_out_of_range() {
    let mut h = start().await;
    let mut checked = 0;
    let mut failures = Vec::new();
    for case in command_table() {
        for as_int in [false, true] {
            let build = |p: [f32; 7]| if as_int { int(case.command, p) } else { long(case.command, p) };
            let id = case.command as u16;
            h.reset().await;
            let (baseline, _) = h.command(&build(case.baseline), id).await;
            if !as_int && INT_ONLY.contains(&case.command) {
                // As ArduPlane: the position needs COMMAND_INT.
                if baseline != Some(UNSUPPORTED) {
                    failures.push(format!("{:?} LONG: expected UNSUPPORTED, got {baseline:?}", case.command));
                }
                continue;
            }
            let mut dirty = true;
            let Some(baseline) = baseline else {
                failures.push(format!("{:?} (int {as_int}): no ACK for the baseline", case.command));
                continue;
            };
            for (k, field) in case.fields.iter().enumerate() {
                if as_int && !INT_FLOAT_FIELDS.contains(&k) {
                    continue;
                }
                for (value, expect) in bad_values(*field) {
                    // A refused command leaves the state as it was: reset only after one
                    // that may have done something.
                    if dirty {
                        h.reset().await;
                    }
                    dirty = expect == Expect::AsBaseline;
                    let before = h.state().await;
                    let mut p = case.baseline;
                    p[k] = value;
                    let (result, texts) = h.command(&build(p), id).await;
                    let after = h.state().await;
                    let what = format!("{:?} {} param{} = {value}", case.command, if as_int { "INT" } else { "LONG" }, k + 1);
                    checked += 1;
                    match expect {
                        Expect::Denied => {
                            if result != Some(DENIED) {
                                failures.push(format!("{what}: expected DENIED, got {result:?}"));
                            } else if texts.is_empty() {
                                failures.push(format!("{what}: DENIED without a STATUSTEXT"));
                            }
                            if after != before {
                                failures.push(format!("{what}: state changed {before:?} -> {after:?}"));
                                dirty = true;
                            }
                        }
                        Expect::NoChange => {
                            if result != Some(ACCEPTED) {
                                failures.push(format!("{what}: expected ACCEPTED (no change), got {result:?} {texts:?}"));
                            }
                            if after != before {
                                failures.push(format!("{what}: 'no change' changed {before:?} -> {after:?}"));
                                dirty = true;
                            }
                        }
                        Expect::AsBaseline => {
                            if result != Some(baseline) {
                                failures.push(format!("{what}: expected the baseline's {baseline}, got {result:?} {texts:?}"));
                            }
                        }
                    }
                }
            }
        }
    }
    // The vehicle still flies and answers after all of it.
    h.reset().await;
    let t = *h.telemetry.borrow();
    assert!(t.airspeed_mps.is_finite() && t.altitude_amsl_m.is_finite(), "vehicle state {t:?}");
    h.stop().await;
    assert!(checked > 300, "only {checked} cases ran");
    assert!(failures.is_empty(), "{} of {checked} cases failed:\n{}", failures.len(), failures.join("\n"));
}

#[tokio::test]
async fn set_position_target_altitude_nan_inf_out_of_range_refused_other_fields_ignored() {
    let mut h = start().await;
    let base = SET_POSITION_TARGET_GLOBAL_INT_DATA {
        time_boot_ms: 0,
        lat_int: 0,
        lon_int: 0,
        alt: 5100.0,
        vx: 0.0,
        vy: 0.0,
        vz: 0.0,
        afx: 0.0,
        afy: 0.0,
        afz: 0.0,
        yaw: 0.0,
        yaw_rate: 0.0,
        // The altitude alone: the position fields are ignored.
        type_mask: PositionTargetTypemask::POSITION_TARGET_TYPEMASK_X_IGNORE
            | PositionTargetTypemask::POSITION_TARGET_TYPEMASK_Y_IGNORE,
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_INT,
    };
    type Setter = fn(&mut SET_POSITION_TARGET_GLOBAL_INT_DATA, f32);
    let others: [(&str, Setter); 8] = [
        ("vx", |m, v| m.vx = v),
        ("vy", |m, v| m.vy = v),
        ("vz", |m, v| m.vz = v),
        ("afx", |m, v| m.afx = v),
        ("afy", |m, v| m.afy = v),
        ("afz", |m, v| m.afz = v),
        ("yaw", |m, v| m.yaw = v),
        ("yaw_rate", |m, v| m.yaw_rate = v),
    ];
    let mut failures = Vec::new();
    // The altitude: refused with a STATUSTEXT (the message has no ACK), nothing changes.
    for value in [NAN, f32::INFINITY, f32::NEG_INFINITY, 1e6, -1e6, 100.0, 9000.0] {
        h.reset().await;
        let before = h.state().await;
        h.drain().await;
        h.send_v2(&MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            alt: value,
            ..base.clone()
        }))
        .await;
        let text = h
            .wait_for(Duration::from_secs(2), |f| match f.parse() {
                Ok(MavMessage::STATUSTEXT(t)) => Some(t.text.to_str().unwrap_or("").to_owned()),
                _ => None,
            })
            .await;
        let after = h.state().await;
        if text.is_none() {
            failures.push(format!("alt = {value}: no STATUSTEXT"));
        }
        if after != before {
            failures.push(format!("alt = {value}: state changed {before:?} -> {after:?}"));
        }
    }
    // The fields a longitudinal altitude target does not read: the altitude is taken.
    for (name, set) in others {
        for value in [NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30] {
            h.reset().await;
            let mut m = base.clone();
            set(&mut m, value);
            h.send_v2(&MavMessage::SET_POSITION_TARGET_GLOBAL_INT(m)).await;
            let target = {
                let mut target = 0.0;
                for _ in 0..50 {
                    target = h.state().await.targets.altitude_amsl_m;
                    if target == 5100.0 {
                        break;
                    }
                }
                target
            };
            if target != 5100.0 {
                failures.push(format!("{name} = {value}: altitude target {target}, expected 5100"));
            }
        }
    }
    h.stop().await;
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[tokio::test]
async fn every_parameter_refuses_nan_inf_and_out_of_range_and_keeps_its_value() {
    let mut h = start().await;
    let table = h.params.borrow().clone();
    let mut failures = Vec::new();
    let mut checked = 0;
    for (index, (descriptor, value)) in table.iter().enumerate() {
        let mut bad = vec![NAN, f32::INFINITY, f32::NEG_INFINITY];
        // Just outside the range, where f32 can say it and a refusal is due.
        for outside in [descriptor.max + descriptor.max.abs().max(1.0), descriptor.min - descriptor.min.abs().max(1.0)] {
            if outside.is_finite() && outside.abs() < 1e30 && descriptor.check(f64::from(outside as f32)).is_err() {
                bad.push(outside as f32);
            }
        }
        for v in bad {
            checked += 1;
            h.drain().await;
            let mut id = [0u8; 16];
            id[..descriptor.name.len()].copy_from_slice(descriptor.name.as_bytes());
            h.send_v2(&MavMessage::PARAM_SET(PARAM_SET_DATA {
                param_value: v,
                target_system: 1,
                target_component: 1,
                param_id: id.into(),
                param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
            }))
            .await;
            let mut texts = Vec::new();
            let answer = h
                .wait_for(Duration::from_secs(3), |f| match f.parse() {
                    Ok(MavMessage::PARAM_VALUE(p)) if usize::from(p.param_index) == index => Some(p.param_value),
                    Ok(MavMessage::STATUSTEXT(t)) => {
                        texts.push(t.text.to_str().unwrap_or("").to_owned());
                        None
                    }
                    _ => None,
                })
                .await;
            let held = h.params.borrow().value(index);
            let what = format!("{} = {v}", descriptor.name);
            if answer != Some(value as f32) {
                failures.push(format!("{what}: PARAM_VALUE {answer:?}, expected the old {value}"));
            }
            if texts.is_empty() {
                failures.push(format!("{what}: no STATUSTEXT"));
            }
            if held != Some(value) {
                failures.push(format!("{what}: value now {held:?}"));
            }
        }
    }
    h.stop().await;
    assert!(checked >= 3 * table.len(), "only {checked} cases");
    assert!(failures.is_empty(), "{} of {checked} cases failed:\n{}", failures.len(), failures.join("\n"));
}

#[tokio::test]
async fn old_and_unknown_parameter_names_are_named_in_a_statustext() {
    let mut h = start().await;
    // (name, what the first STATUSTEXT chunk says), and PARAM_ERROR DOES_NOT_EXIST: morphsim's
    // old names say the new one.
    let mut cases: Vec<(String, String)> = autopilot::vehicle::names::RENAMED
        .iter()
        .map(|(old, _)| (old.to_string(), format!("PARAM_SET: {old} is now ")))
        .collect();
    cases.push(("NO_SUCH_PARAM".into(), "PARAM_SET: no parameter NO_SUCH_PARAM".into()));
    let mut failures = Vec::new();
    for (name, expected) in &cases {
        h.drain().await;
        let mut id = [0u8; 16];
        id[..name.len()].copy_from_slice(name.as_bytes());
        h.send_v2(&MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 1.0,
            target_system: 1,
            target_component: 1,
            param_id: id.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }))
        .await;
        let mut text = None;
        let error = h
            .wait_for(Duration::from_secs(3), |f| match f.parse() {
                Ok(MavMessage::STATUSTEXT(t)) => {
                    text.get_or_insert(t.text.to_str().unwrap_or("").to_owned());
                    None
                }
                Ok(MavMessage::PARAM_ERROR(e)) => Some(e.error),
                _ => None,
            })
            .await;
        if !text.as_deref().is_some_and(|t| t.starts_with(expected.as_str())) {
            failures.push(format!("{name}: STATUSTEXT {text:?}, expected {expected:?}"));
        }
        if error != Some(MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST) {
            failures.push(format!("{name}: PARAM_ERROR {error:?}, expected DOES_NOT_EXIST"));
        }
    }
    h.stop().await;
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// SYS_STATUS errors_comm as the vehicle reports it.
async fn errors_comm(h: &Harness) -> u16 {
    h.wait_for(Duration::from_secs(3), |f| match f.parse() {
        Ok(MavMessage::SYS_STATUS(s)) => Some(s.errors_comm),
        _ => None,
    })
    .await
    .expect("SYS_STATUS")
}

#[tokio::test]
async fn garbage_truncated_bad_crc_and_oversized_datagrams_are_counted_and_dropped() {
    let mut h = start().await;
    h.reset().await;
    let before = h.state().await;
    let errors_before = errors_comm(&h).await;

    // A valid command that would change the mode (to RTL), to damage in every way.
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message(GCS, &long(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7]));
    let good = raw.raw_bytes().to_vec();
    let mut bad: Vec<Vec<u8>> = vec![
        b"hello, this is not MAVLink".to_vec(),
        vec![0xFD],
        vec![0xFE, 0x09],
        good[..good.len() - 1].to_vec(), // truncated by one byte
        good[..good.len() / 2].to_vec(), // truncated by half
    ];
    let mut flipped = good.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 0x01; // bad CRC
    bad.push(flipped);
    let mut payload_flip = good.clone();
    payload_flip[12] ^= 0x80; // a payload bit: CRC no longer matches
    bad.push(payload_flip);
    bad.push(vec![0u8; 4000]); // oversized zeros
                               // Oversized, even when it starts with a valid frame: more than any MAVLink datagram.
    let mut oversized = good.clone();
    oversized.resize(9000, 0x55);
    bad.push(oversized);
    for d in &bad {
        h.send_bytes(d).await;
    }
    // Counted: errors_comm grows by one per datagram.
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut errors_after = errors_before;
    while Instant::now() < deadline {
        errors_after = errors_comm(&h).await;
        if errors_after >= errors_before + bad.len() as u16 {
            break;
        }
    }
    assert_eq!(errors_after, errors_before + bad.len() as u16, "errors_comm before {errors_before}, after {errors_after}");
    // Dropped: none of them changed the vehicle (the RTL never executed).
    let after = h.state().await;
    assert_eq!(after, before);
    // The vehicle keeps flying and answering.
    let (result, _) = h.command(&long(MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE, [5050.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 186).await;
    assert_eq!(result, Some(ACCEPTED));
    let stats = h.stop().await;
    assert!(stats.rx_bad_datagrams >= bad.len() as u64, "{stats:?}");
}

/// Uploads `items` (command, p1, lat degE7, lon degE7, frame) as mission type `t`:
/// the MISSION_ACK result and the STATUSTEXTs before it.
async fn upload_typed(
    h: &mut Harness,
    t: MavMissionType,
    items: &[(MavCmd, f32, i32, i32, MavFrame)],
) -> (Option<MavMissionResult>, String) {
    let count =
        MISSION_COUNT_DATA { count: items.len() as u16, target_system: 1, target_component: 1, mission_type: t, opaque_id: 0 };
    h.send_v2(&MavMessage::MISSION_COUNT(count)).await;
    let mut texts = String::new();
    loop {
        let got = h
            .wait_msg(Duration::from_secs(3), |m| match m {
                MavMessage::MISSION_REQUEST(r) => Some(Err(r.seq)),
                MavMessage::MISSION_REQUEST_INT(r) => Some(Err(r.seq)),
                MavMessage::MISSION_ACK(a) => Some(Ok(a.mavtype)),
                MavMessage::STATUSTEXT(s) => {
                    // Chunks of one long text follow each other: joined, they read whole.
                    texts.push_str(s.text.to_str().unwrap_or(""));
                    None
                }
                _ => None,
            })
            .await;
        match got {
            Some(Ok(result)) => return (Some(result), texts),
            Some(Err(seq)) => {
                let Some(&(command, param1, x, y, frame)) = items.get(usize::from(seq)) else { return (None, texts) };
                let item = MISSION_ITEM_INT_DATA {
                    param1,
                    x,
                    y,
                    seq,
                    command,
                    target_system: 1,
                    target_component: 1,
                    frame,
                    autocontinue: 1,
                    mission_type: t,
                    ..MISSION_ITEM_INT_DATA::DEFAULT
                };
                h.send_v2(&MavMessage::MISSION_ITEM_INT(item)).await;
            }
            None => return (None, texts),
        }
    }
}

#[tokio::test]
async fn fence_and_rally_refusals_name_the_item() {
    use MavCmd::{MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION as CIRCLE, MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION as VERTEX};
    use MavCmd::{MAV_CMD_NAV_FENCE_RETURN_POINT as RETURN_POINT, MAV_CMD_NAV_RALLY_POINT as RALLY_POINT};
    use MavFrame::{MAV_FRAME_GLOBAL_INT as G, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT as REL, MAV_FRAME_MISSION as NOT_GLOBAL};
    use MavMissionResult as R;
    use MavMissionType::{MAV_MISSION_TYPE_FENCE as FENCE, MAV_MISSION_TYPE_RALLY as RALLY};
    let (lat, lon) = (473_977_420, 85_455_940);
    // Corner k of a square about 1 km across, counter-clockwise from home.
    let corners = [(0, 0), (0, 1), (1, 1), (1, 0)];
    let v = |n: f32, k: usize| (VERTEX, n, lat + 100_000 * corners[k].0, lon + 150_000 * corners[k].1, G);
    let square = [v(4.0, 0), v(4.0, 1), v(4.0, 2), v(4.0, 3)];
    let mut h = start().await;
    h.heartbeat().await;
    assert_eq!(upload_typed(&mut h, FENCE, &square).await.0, Some(R::MAV_MISSION_ACCEPTED));
    type Case = (MavMissionType, Vec<(MavCmd, f32, i32, i32, MavFrame)>, MavMissionResult, &'static str);
    let cases: Vec<Case> = vec![
        (FENCE, vec![v(2.0, 0), v(2.0, 1)], R::MAV_MISSION_INVALID_PARAM1, "item 0: polygon vertex count 2"),
        (FENCE, vec![v(4.0, 0), v(4.0, 1), v(5.0, 2), v(4.0, 3)], R::MAV_MISSION_INVALID_PARAM1, "item 2: vertex count 5"),
        (
            FENCE,
            vec![v(4.0, 0), v(4.0, 1), v(4.0, 2)],
            R::MAV_MISSION_INVALID,
            "item 3: the polygon that started at item 0 has 3 of its 4",
        ),
        (
            FENCE,
            vec![v(f32::NAN, 0), v(3.0, 1), v(3.0, 2)],
            R::MAV_MISSION_INVALID_PARAM1,
            "item 0: param1 is not a finite number",
        ),
        (FENCE, vec![(CIRCLE, 0.0, lat, lon, G)], R::MAV_MISSION_INVALID_PARAM1, "item 0: circle radius 0"),
        (FENCE, vec![(CIRCLE, 100.0, 0, 0, G)], R::MAV_MISSION_INVALID_PARAM6_Y, "item 0: latitude 0"),
        (FENCE, vec![(CIRCLE, 100.0, lat, lon, NOT_GLOBAL)], R::MAV_MISSION_UNSUPPORTED_FRAME, "item 0: frame 2"),
        (
            FENCE,
            vec![(RETURN_POINT, 0.0, lat, lon, G), (RETURN_POINT, 0.0, lat, lon, G)],
            R::MAV_MISSION_INVALID,
            "item 1: a second return point",
        ),
        (
            FENCE,
            vec![(MavCmd::MAV_CMD_NAV_WAYPOINT, 0.0, lat, lon, G)],
            R::MAV_MISSION_UNSUPPORTED,
            "item 0: command 16 is not a fence item",
        ),
        (RALLY, vec![(RALLY_POINT, 0.0, lat, lon, G)], R::MAV_MISSION_UNSUPPORTED_FRAME, "item 0: frame 5"),
        (RALLY, vec![(RALLY_POINT, 0.0, 950_000_000, lon, REL)], R::MAV_MISSION_INVALID_PARAM5_X, "item 0: latitude 95"),
        (RALLY, vec![(VERTEX, 3.0, lat, lon, REL)], R::MAV_MISSION_UNSUPPORTED, "item 0: command 5001 is not a rally item"),
    ];
    for (t, items, code, text) in cases {
        let (result, texts) = upload_typed(&mut h, t, &items).await;
        assert_eq!(result, Some(code), "{items:?}: {texts}");
        assert!(texts.contains(text), "{text:?} not in {texts:?}");
    }
    // The refused uploads left the fence as it was.
    let list = MISSION_REQUEST_LIST_DATA { target_system: 1, target_component: 1, mission_type: FENCE };
    h.send_v2(&MavMessage::MISSION_REQUEST_LIST(list)).await;
    let count =
        h.wait_msg(Duration::from_secs(3), |m| if let MavMessage::MISSION_COUNT(c) = m { Some(c.count) } else { None }).await;
    assert_eq!(count, Some(4));
    h.stop().await;
}

/// A home off the globe, as COMMAND_INT DO_SET_HOME and as SET_HOME_POSITION: DENIED
/// (the message has no ACK) with a STATUSTEXT naming the coordinate; home stays.
#[tokio::test]
async fn a_home_off_the_globe_is_denied_with_its_reason() {
    let mut h = start().await;
    let home = h.telemetry.borrow().home;
    let msg = MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        x: 950_000_000,
        y: 85_000_000,
        z: 488.0,
        command: MavCmd::MAV_CMD_DO_SET_HOME,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL,
        ..COMMAND_INT_DATA::DEFAULT
    });
    let (result, texts) = h.command(&msg, MavCmd::MAV_CMD_DO_SET_HOME as u16).await;
    assert_eq!(result, Some(DENIED), "{texts:?}");
    assert!(texts.iter().any(|t| t.contains("latitude 95")), "{texts:?}");
    h.drain().await;
    h.send_v2(&MavMessage::SET_HOME_POSITION(SET_HOME_POSITION_DATA {
        latitude: 474_000_000,
        longitude: 2_000_000_000,
        target_system: 1,
        ..SET_HOME_POSITION_DATA::DEFAULT
    }))
    .await;
    let text = h
        .wait_msg(Duration::from_secs(2), |m| match m {
            MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("").to_owned()),
            _ => None,
        })
        .await;
    assert!(text.as_deref().is_some_and(|t| t.contains("SET_HOME_POSITION: longitude 200")), "{text:?}");
    h.settle().await;
    assert_eq!(h.telemetry.borrow().home, home);
    h.stop().await;
}

/// RC input the vehicle cannot take: override pulses outside 800-2200 us are not
/// taken (one STATUSTEXT for them all) and change nothing; MANUAL_CONTROL's extreme
/// axes clamp to the RC range. A manual mode without RC input is accepted, as ArduPlane's.
#[tokio::test]
async fn out_of_range_overrides_are_refused_and_a_manual_mode_needs_no_rc() {
    use mavlink::dialects::ardupilotmega::{MANUAL_CONTROL_DATA, RC_CHANNELS_OVERRIDE_DATA};
    let mut h = start().await;
    h.reset().await;
    let before = h.state().await;
    let bad = |chan1_raw, chan2_raw, chan3_raw| {
        MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
            target_system: 1,
            target_component: 1,
            chan1_raw,
            chan2_raw,
            chan3_raw,
            chan4_raw: u16::MAX,
            ..RC_CHANNELS_OVERRIDE_DATA::DEFAULT
        })
    };
    h.drain().await;
    for (a, b, c) in [(3000, 799, 2201), (1, 65534, 2300), (799, u16::MAX, 0)] {
        h.send_v2(&bad(a, b, c)).await;
    }
    let mut said = 0;
    let _ = h
        .wait_msg(Duration::from_secs(2), |m| {
            if let MavMessage::STATUSTEXT(t) = m {
                said += usize::from(t.text.to_str().unwrap_or("").starts_with("RC override ignored"));
            }
            None::<()>
        })
        .await;
    assert_eq!(said, 1, "said once");
    assert!(!h.telemetry.borrow().sticks_live, "nothing taken");
    assert_eq!(h.state().await, before);
    let extreme = MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        x: i16::MIN,
        y: i16::MIN + 1,
        z: i16::MIN,
        r: i16::MAX - 1,
        ..MANUAL_CONTROL_DATA::DEFAULT
    });
    h.send_v2(&extreme).await;
    h.settle().await;
    h.settle().await;
    // Pulses clamped to RCn_MIN..RCn_MAX: full left roll, full back pitch, idle, full right yaw.
    let sticks = h.telemetry.borrow().sticks;
    assert_eq!((sticks.roll, sticks.pitch, sticks.throttle, sticks.yaw), (-1.0, 1.0, 0.0, 1.0), "clamped to the stick range");
    assert_eq!(h.state().await, before, "RC input alone changes no mode or target");
    let (result, texts) = h.command(&long(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0]), 176).await;
    assert_eq!(result, Some(ACCEPTED), "FBWA without RC input: {texts:?}");
}
