//! Fuzzing the path from a received datagram to a domain command, as a property test
//! (it runs in `cargo test`, bounded, on the stable toolchain; `PROPTEST_CASES=100000`
//! runs it longer). The path is the bridge's own pieces in the server's order:
//! [`wire::frames`] (CRC check, framing), the hand decoders for COMMAND_LONG/INT and
//! MISSION_ITEM(_INT), the dialect's parser for the rest, [`translate`] to a
//! [`VehicleCommand`], and the real vehicle ([`SimVehicle`]) that validates and carries
//! it out, stepping between datagrams.
//!
//! Last, the same kinds of datagrams go to the real server's entry point over loopback
//! (the mission service, parameter lists and peer table included).
//!
//! Properties: nothing panics or hangs; a frame that fails its checksum yields no frame
//! (so it cannot reach the vehicle); whatever arrives, the vehicle's state stays finite,
//! xi and its command stay in [0, 1] and every parameter stays inside its range.

#![allow(deprecated)]

use std::cell::RefCell;

use autopilot::vehicle::{Vehicle, VehicleCommand};
use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavMissionType, MavModeFlag, MavParamType, COMMAND_INT_DATA, MISSION_ITEM_INT_DATA,
    PARAM_SET_DATA, SET_MODE_DATA, SET_POSITION_TARGET_GLOBAL_INT_DATA,
};
use mavlink::{MAVLinkV1MessageRaw, MAVLinkV2MessageRaw, MavHeader, Message};
use mavlink_bridge::translate::{self, Action};
use mavlink_bridge::wire::{self, Frame};
use missions::item::ItemContext;
use missions::Mission;
use morphsim::vehicle::{SimVehicle, VehicleSetup};
use proptest::prelude::*;

use crate::common;
use sim::Aircraft;

const GCS: MavHeader = MavHeader { system_id: 255, component_id: 190, sequence: 7 };

/// The domain command a frame asks for, as the server would derive it.
fn command_of(frame: &Frame, vehicle: &SimVehicle) -> Option<VehicleCommand> {
    let t = vehicle.telemetry();
    let params = vehicle.params();
    let action = match frame.message_id {
        wire::COMMAND_LONG_ID => translate::translate(
            &wire::decode_command_long(frame.payload()),
            &t,
            params,
            mavlink_bridge::Identity::ArdupilotPlane,
        ),
        wire::COMMAND_INT_ID => {
            translate::translate(&wire::decode_command_int(frame.payload()), &t, params, mavlink_bridge::Identity::ArdupilotPlane)
        }
        wire::MISSION_ITEM_ID | wire::MISSION_ITEM_INT_ID => {
            let it = wire::decode_mission_item(frame.payload(), frame.message_id == wire::MISSION_ITEM_INT_ID);
            let ctx = ItemContext {
                home_altitude_m: Some(t.home.altitude_amsl_m),
                morph_servo_channel: 9.0,
                cruise_airspeed_mps: 40.0,
                first_seq: 0,
            };
            // A one-item upload: what the vehicle is asked to load.
            let item = missions::item::from_raw(&mavlink_bridge::mission::raw_item(&it), &ctx).ok()?;
            return Some(VehicleCommand::SetMission(Mission { items: vec![item] }));
        }
        _ => match frame.parse().ok()? {
            MavMessage::SET_MODE(m) => translate::mode_action(m.custom_mode),
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(m) => translate::position_target(&m, &t),
            MavMessage::PARAM_SET(m) => {
                let index = params.index_of(m.param_id.to_str().ok()?)?;
                Action::Vehicle(VehicleCommand::SetParam { index, value: f64::from(m.param_value) })
            }
            _ => return None,
        },
    };
    match action {
        Action::Vehicle(c) => Some(c),
        _ => None,
    }
}

fn check_invariants(vehicle: &SimVehicle) -> Result<(), TestCaseError> {
    let t = vehicle.telemetry();
    for (name, v) in [
        ("airspeed", t.airspeed_mps),
        ("alpha", t.alpha_rad),
        ("theta", t.theta_rad),
        ("q", t.pitch_rate_radps),
        ("altitude", t.altitude_amsl_m),
        ("target altitude", t.setpoints.altitude_amsl_m),
        ("target airspeed", t.setpoints.airspeed_mps),
        ("elevator", t.elevator_rad),
        ("throttle", t.throttle),
    ] {
        prop_assert!(v.is_finite(), "{name} = {v}");
    }
    prop_assert!((0.0..=1.0).contains(&t.xi) && (0.0..=1.0).contains(&t.xi_cmd), "xi {} cmd {}", t.xi, t.xi_cmd);
    for (d, v) in vehicle.params().iter() {
        prop_assert!(d.check(v).is_ok(), "{} = {v}", d.name);
    }
    Ok(())
}

thread_local! {
    // One vehicle for all cases of a test: building one trims and sets up the MPC.
    static VEHICLE: RefCell<SimVehicle> =
        RefCell::new(SimVehicle::new(VehicleSetup::paper(Aircraft::default_aircraft())).expect("vehicle"));
}

/// Feeds one datagram down the path; steps the vehicle once.
fn feed(datagram: &[u8]) -> Result<usize, TestCaseError> {
    VEHICLE.with(|v| {
        let mut vehicle = v.borrow_mut();
        let mut frames = Vec::new();
        wire::frames(datagram, &mut frames);
        for frame in &frames {
            if let Some(command) = command_of(frame, &vehicle) {
                let _ = vehicle.command(command);
            }
        }
        vehicle.step();
        check_invariants(&vehicle)?;
        Ok(frames.len())
    })
}

/// Valid frames of everything the bridge handles, in MAVLink 2 and 1.
fn corpus() -> Vec<Vec<u8>> {
    let long = |cmd, p| common::command(cmd, p, 0);
    let mut id = [0u8; 16];
    id[..15].copy_from_slice(b"AIRSPEED_CRUISE");
    let messages = vec![
        long(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        long(MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE, [5100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        long(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [0.0, 45.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
        long(MavCmd::MAV_CMD_DO_SET_ACTUATOR, [0.5, f32::NAN, f32::NAN, f32::NAN, f32::NAN, f32::NAN, 0.0]),
        long(MavCmd::MAV_CMD_DO_SET_SERVO, [9.0, 1700.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        long(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7]),
        MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            param1: -1.0,
            param2: 1.0,
            param3: 0.0,
            param4: f32::NAN,
            x: 473_977_420,
            y: 85_455_940,
            z: 5200.0,
            command: MavCmd::MAV_CMD_DO_REPOSITION,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            current: 0,
            autocontinue: 0,
        }),
        MavMessage::SET_MODE(SET_MODE_DATA {
            custom_mode: 12,
            target_system: 1,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        }),
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 42.0,
            target_system: 1,
            target_component: 1,
            param_id: id.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            alt: 5300.0,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_INT,
            ..Default::default()
        }),
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: 0.0,
            param2: 50.0,
            param3: 0.0,
            param4: f32::NAN,
            x: 473_977_420,
            y: 85_455_940,
            z: 5000.0,
            seq: 0,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL_INT,
            current: 0,
            autocontinue: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }),
    ];
    let mut out = Vec::new();
    for m in &messages {
        let mut v2 = MAVLinkV2MessageRaw::new();
        v2.serialize_message(GCS, m);
        out.push(v2.raw_bytes().to_vec());
        if m.message_id() < 256 {
            let mut v1 = MAVLinkV1MessageRaw::new();
            v1.serialize_message(GCS, m);
            out.push(v1.raw_bytes().to_vec());
        }
    }
    out
}

/// One frame of the corpus for every test: they must decode, or the mutations below
/// would prove nothing.
#[test]
fn corpus_frames_decode_and_reach_the_vehicle() {
    let corpus = corpus();
    assert!(corpus.len() >= 20);
    let mut commands = 0;
    for bytes in &corpus {
        let mut frames = Vec::new();
        wire::frames(bytes, &mut frames);
        assert_eq!(frames.len(), 1, "{bytes:02x?}");
        VEHICLE.with(|v| {
            if command_of(&frames[0], &v.borrow()).is_some() {
                commands += 1;
            }
        });
    }
    assert_eq!(commands, corpus.len(), "every corpus frame asks the vehicle for something");
}

/// Every single-bit error in every corpus frame, exhaustively: CRC-16/MCRF4XX detects
/// all of them, so none may yield a frame, and none reaches the vehicle.
#[test]
fn every_single_bit_flip_fails_the_checksum_and_yields_no_frame() {
    let mut frames = Vec::new();
    let mut flips = 0;
    for bytes in corpus() {
        for i in 0..bytes.len() {
            for bit in 0..8 {
                let mut b = bytes.clone();
                b[i] ^= 1 << bit;
                wire::frames(&b, &mut frames);
                flips += 1;
                assert!(frames.is_empty(), "flip of byte {i} bit {bit} of {bytes:02x?} decoded as {frames:?}");
            }
        }
    }
    println!("{flips} single-bit flips, none decoded");
    assert!(flips > 5000, "{flips}");
}

/// A mutation of a valid frame: what a noisy link, a truncating router or a hostile
/// sender makes of it.
#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, bit: u8 },
    Set { at: usize, byte: u8 },
    Truncate { len: usize },
    Extend { bytes: Vec<u8> },
    Insert { at: usize, bytes: Vec<u8> },
    Splice { other: usize, at: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip { at, bit }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Set { at, byte }),
        any::<usize>().prop_map(|len| Mutation::Truncate { len }),
        proptest::collection::vec(any::<u8>(), 1..64).prop_map(|bytes| Mutation::Extend { bytes }),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..16)).prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (any::<usize>(), any::<usize>()).prop_map(|(other, at)| Mutation::Splice { other, at }),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation, corpus: &[Vec<u8>]) {
    let n = bytes.len().max(1);
    match m {
        Mutation::Flip { .. } | Mutation::Set { .. } if bytes.is_empty() => {}
        Mutation::Flip { at, bit } => bytes[at % n] ^= 1 << bit,
        Mutation::Set { at, byte } => bytes[at % n] = *byte,
        Mutation::Truncate { len } => bytes.truncate(len % n),
        Mutation::Extend { bytes: tail } => bytes.extend_from_slice(tail),
        Mutation::Insert { at, bytes: mid } => {
            let at = at % n;
            bytes.splice(at..at, mid.iter().copied());
        }
        Mutation::Splice { other, at } => {
            let o = &corpus[other % corpus.len()];
            let at = at % n;
            bytes.truncate(at);
            bytes.extend_from_slice(&o[at % o.len()..]);
        }
    }
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(5000)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    /// Random bytes, including ones that start like a MAVLink frame.
    #[test]
    fn arbitrary_datagrams(prefix in prop_oneof![Just(vec![]), Just(vec![0xFDu8]), Just(vec![0xFEu8])],
                           body in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut d = prefix;
        d.extend_from_slice(&body);
        feed(&d)?;
    }

    /// Valid frames, mutated several times, alone or several to a datagram.
    #[test]
    fn mutated_frames(picks in proptest::collection::vec((any::<usize>(), proptest::collection::vec(mutation(), 0..4)), 1..4)) {
        let corpus = corpus();
        let mut datagram = Vec::new();
        for (pick, mutations) in &picks {
            let mut frame = corpus[pick % corpus.len()].clone();
            for m in mutations {
                apply(&mut frame, m, &corpus);
            }
            datagram.extend_from_slice(&frame);
        }
        feed(&datagram)?;
    }

    /// Frames with a valid checksum and any payload, for every message the bridge
    /// reads: the decoders and the translator see every bit pattern.
    #[test]
    fn valid_frames_with_arbitrary_payloads(id in prop::sample::select(vec![11u32, 23, 39, 73, 75, 76, 86]),
                                            mut payload in proptest::collection::vec(any::<u8>(), 0..64),
                                            aim in any::<bool>()) {
        // Half the time addressed to us (target system and component 1), so that the
        // frame gets past the addressing checks to the translator.
        if aim {
            let targets: &[usize] = match id { 75 => &[30, 31], 76 => &[30, 31], 39 | 73 => &[32, 33], 23 => &[4, 5], 86 => &[50, 51], _ => &[4] };
            for &t in targets {
                if t < payload.len() { payload[t] = 1; }
            }
        }
        let mut f = vec![0xFD, payload.len() as u8, 0, 0, 0, 255, 190];
        f.extend_from_slice(&id.to_le_bytes()[..3]);
        f.extend_from_slice(&payload);
        let crc = mavlink::calculate_crc(&f[1..], MavMessage::extra_crc(id));
        f.extend_from_slice(&crc.to_le_bytes());
        feed(&f)?;
    }
}

/// The real server's entry point: datagrams sent over loopback to the bridge in front
/// of the real vehicle, so that the peer table, the command bookkeeping, the
/// parameter and mission services (upload, download, clear, set current, ACK) and the
/// stream scheduler all see them. Mutated corpus frames and CRC-valid frames with
/// random payloads of every message the server reads, addressed to the vehicle half
/// the time. Afterwards the bridge still answers a command, streams still flow, the
/// vehicle's state is sane, and the bridge stops cleanly (a panic would fail its join).
#[tokio::test]
async fn the_real_server_survives_fuzzed_datagrams_mission_service_included() {
    // Every message id the server's receive path handles, the mission protocol's included.
    const IDS: &[u32] = &[0, 4, 11, 20, 21, 23, 39, 40, 41, 43, 44, 45, 47, 51, 66, 73, 75, 76, 86, 110, 111];
    let mut h = common::Harness::start(4.0, |_| {}).await;
    let corpus = corpus();
    // A seeded xorshift: the run replays.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n.max(1) as u64) as usize
    };
    let datagrams = std::env::var("FUZZ_DATAGRAMS").ok().and_then(|v| v.parse().ok()).unwrap_or(3000usize);
    for k in 0..datagrams {
        let datagram = if k % 2 == 0 {
            let mut frame = corpus[next(corpus.len())].clone();
            for _ in 0..next(4) {
                let at = next(frame.len());
                match next(3) {
                    0 if !frame.is_empty() => frame[at] ^= 1 << next(8),
                    1 => frame.truncate(at),
                    _ => frame.push(next(256) as u8),
                }
            }
            frame
        } else {
            let id = IDS[next(IDS.len())];
            let len = next(64);
            let mut payload: Vec<u8> = (0..len).map(|_| next(256) as u8).collect();
            if next(2) == 0 {
                // Target system and component 1 wherever a message keeps them.
                for t in [0usize, 1, 2, 3, 4, 5, 30, 31, 32, 33, 50, 51] {
                    if t < payload.len() && next(2) == 0 {
                        payload[t] = 1;
                    }
                }
            }
            let mut f = vec![0xFD, payload.len() as u8, 0, 0, 0, 255, 190];
            f.extend_from_slice(&id.to_le_bytes()[..3]);
            f.extend_from_slice(&payload);
            let crc = mavlink::calculate_crc(&f[1..], MavMessage::extra_crc(id));
            f.extend_from_slice(&crc.to_le_bytes());
            f
        };
        h.send_bytes(&datagram).await;
        if k % 50 == 0 {
            // Let the bridge and the vehicle breathe, and empty the client's buffer.
            h.drain().await;
        }
    }
    h.drain().await;
    // Still answering: a fresh command is ACKed and the heartbeat flows.
    let ask = common::command(MavCmd::MAV_CMD_REQUEST_MESSAGE, [0.0; 7], 0);
    h.send_v2(&ask).await;
    let acked = h.acks_during(std::time::Duration::from_secs(2)).await;
    assert!(acked.iter().any(|a| a.0 == MavCmd::MAV_CMD_REQUEST_MESSAGE as u16), "no ACK after the fuzz: {acked:?}");
    let _ = h.heartbeat().await;
    let t = *h.telemetry.borrow();
    assert!(t.airspeed_mps.is_finite() && t.altitude_amsl_m.is_finite() && (0.0..=1.0).contains(&t.xi));
    let stats = h.stop().await;
    assert!(stats.rx_datagrams >= datagrams as u64, "{stats:?}");
}
