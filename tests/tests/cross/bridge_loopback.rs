//! The MAVLink bridge end to end on loopback: the mavlink crate as the client, the
//! real vehicle (`SimVehicle`: plant and autopilot) behind the bridge, ephemeral ports only.

use std::time::Duration;

use autopilot::vehicle::names;
use mavlink::dialects::ardupilotmega::{
    MavCmd, MavMessage, MavModeFlag, MavParamType, FILE_TRANSFER_PROTOCOL_DATA, HEARTBEAT_DATA, PARAM_REQUEST_LIST_DATA,
    PARAM_REQUEST_READ_DATA, PARAM_SET_DATA,
};
use mavlink::MAVLinkV2MessageRaw;
use mavlink_bridge::{server, wire, BridgeConfig};
use tokio::net::UdpSocket;
use tokio::time::{timeout, Instant};

use crate::common;
use common::*;

async fn start(tlog: Option<std::path::PathBuf>) -> Harness {
    Harness::start(10.0, |c| c.tlog = tlog).await
}

#[tokio::test]
async fn heartbeat_identity_and_air_start() {
    let h = start(None).await;
    let hb = h.heartbeat().await;
    assert_eq!(hb.custom_mode, 7, "CRUISE");
    assert_eq!(hb.mavtype as u8, 1, "FIXED_WING");
    assert_eq!(hb.autopilot as u8, 3, "ARDUPILOTMEGA");
    assert!(hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED));
    assert!(hb.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
    // Heartbeats keep coming at >= 1 Hz.
    let t0 = Instant::now();
    h.heartbeat().await;
    h.heartbeat().await;
    assert!(t0.elapsed() < Duration::from_millis(2500));
    h.stop().await;
}

#[tokio::test]
async fn v1_command_gets_one_addressed_ack_and_mode_changes() {
    let mut h = start(None).await;
    h.heartbeat().await;
    // pymavlink talks MAVLink 1 until it hears 2.
    h.send_v1(&command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let acks = h.acks_during(Duration::from_millis(600)).await;
    assert_eq!(acks, vec![(176, ACCEPTED, 255, 190)]);
    let hb = h
        .wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::HEARTBEAT(hb) if hb.custom_mode == 15 => Some(hb),
            _ => None,
        })
        .await;
    assert!(hb.is_some(), "GUIDED in heartbeat");
    h.stop().await;
}

#[tokio::test]
async fn retransmission_is_answered_not_reexecuted_and_unknown_is_unsupported() {
    let mut h = start(None).await;
    h.heartbeat().await;
    let guided = command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    h.send_v2(&guided).await;
    let again = command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1);
    h.send_v2(&again).await;
    let acks = h.acks_during(Duration::from_millis(600)).await;
    assert_eq!(acks, vec![(176, ACCEPTED, 255, 190), (176, ACCEPTED, 255, 190)]);

    // A command id the dialect does not know: hand-built COMMAND_LONG frame.
    let mut payload = [0u8; 33];
    payload[28..30].copy_from_slice(&31999u16.to_le_bytes());
    payload[30] = 1;
    payload[31] = 1;
    let frame = raw_v2_frame(wire::COMMAND_LONG_ID, &payload, 152);
    h.client.send_to(&frame, h.bridge_addr).await.expect("send");
    let acks = h.acks_during(Duration::from_millis(500)).await;
    assert_eq!(acks, vec![(31999, UNSUPPORTED, 255, 190)]);

    // Addressed to another component: not ours, no answer.
    let mut other = command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 7.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    if let MavMessage::COMMAND_LONG(c) = &mut other {
        c.target_component = 100;
    }
    h.send_v2(&other).await;
    assert!(h.acks_during(Duration::from_millis(400)).await.is_empty());
    h.stop().await;
}

/// A MAVLink 2 frame with any message id (CRC extra given by hand).
fn raw_v2_frame(msg_id: u32, payload: &[u8], extra_crc: u8) -> Vec<u8> {
    let mut f = vec![0xFD, payload.len() as u8, 0, 0, 0, 255, 190];
    f.extend_from_slice(&msg_id.to_le_bytes()[..3]);
    f.extend_from_slice(payload);
    let crc = mavlink::calculate_crc(&f[1..], extra_crc);
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

#[tokio::test]
async fn out_of_range_and_nan_are_denied_with_a_reason_and_no_change() {
    let mut h = start(None).await;
    h.heartbeat().await;
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    h.acks_during(Duration::from_millis(300)).await;
    h.send_v2(&command(MavCmd::MAV_CMD_DO_CHANGE_ALTITUDE, [50_000.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let mut text = None;
    let mut acks = Vec::new();
    let _: Option<()> = h
        .wait_for(Duration::from_millis(800), |frame| {
            if frame.message_id == wire::COMMAND_ACK_ID {
                acks.push(frame.payload()[2]);
            } else if let Ok(MavMessage::STATUSTEXT(s)) = frame.parse() {
                // Long reasons come in MAVLink 2 chunks: join them.
                let t: &mut String = text.get_or_insert_with(String::new);
                t.push_str(s.text.to_str().unwrap_or(""));
            }
            None
        })
        .await;
    assert_eq!(acks, vec![DENIED]);
    let text = text.expect("statustext");
    assert!(text.contains("altitude") && text.contains("absolute ceiling"), "{text}");

    // NaN where the value is used: denied. NaN in unused slots of DO_SET_ACTUATOR: fine.
    let nan = f32::NAN;
    h.send_v2(&command(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [0.0, nan, -1.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let acks = h.acks_during(Duration::from_millis(400)).await;
    assert_eq!(acks.iter().map(|a| a.1).collect::<Vec<_>>(), vec![DENIED]);
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_ACTUATOR, [1.0, nan, nan, nan, nan, nan, 0.0], 0)).await;
    let acks = h.acks_during(Duration::from_millis(400)).await;
    assert_eq!(acks.iter().map(|a| a.1).collect::<Vec<_>>(), vec![ACCEPTED]);

    // As ArduPlane: NAV_TAKEOFF as COMMAND_LONG fails (TAKEOFF is a mode there),
    // disarming in the air fails unless forced; AUTO has no mission yet.
    h.send_v2(&command(MavCmd::MAV_CMD_NAV_TAKEOFF, [0.0; 7], 0)).await;
    h.send_v2(&command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0; 7], 0)).await;
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let results: Vec<_> = h.acks_during(Duration::from_millis(600)).await.iter().map(|a| (a.0, a.1)).collect();
    assert_eq!(results, vec![(22, FAILED), (400, FAILED), (176, FAILED)]);
    h.stop().await;
}

#[tokio::test]
async fn parameters_list_set_read_and_refuse() {
    let mut h = start(None).await;
    h.heartbeat().await;
    h.send_v2(&MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 })).await;
    let mut seen = std::collections::BTreeSet::new();
    let mut count = 0;
    let _: Option<()> = h
        .wait_msg(Duration::from_secs(1), |m| {
            if let MavMessage::PARAM_VALUE(p) = m {
                count = p.param_count;
                seen.insert(p.param_index);
            }
            None
        })
        .await;
    assert!(count > 20);
    assert_eq!(seen.len(), usize::from(count));

    let set = |value: f32| {
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: value,
            target_system: 1,
            target_component: 1,
            param_id: names::MORPH_XI.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    };
    let value_of = |m: MavMessage| match m {
        MavMessage::PARAM_VALUE(p) if p.param_id.to_str().ok() == Some(names::MORPH_XI) => Some(p.param_value),
        _ => None,
    };
    h.send_v2(&set(0.25)).await;
    assert_eq!(h.wait_msg(Duration::from_secs(1), value_of).await, Some(0.25));
    // Out of range: answered with the old value.
    h.send_v2(&set(7.0)).await;
    assert_eq!(h.wait_msg(Duration::from_secs(1), value_of).await, Some(0.25));
    h.send_v2(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: names::MORPH_XI.into(),
    }))
    .await;
    assert_eq!(h.wait_msg(Duration::from_secs(1), value_of).await, Some(0.25));
    // The parameter commanded the morph.
    let xi_cmd = h
        .wait_msg(Duration::from_secs(2), |m| match m {
            MavMessage::NAMED_VALUE_FLOAT(n) if n.name.to_str().ok() == Some("XI_CMD") => Some(n.value),
            _ => None,
        })
        .await;
    assert_eq!(xi_cmd, Some(0.25));
    h.stop().await;
}

#[tokio::test]
async fn garbage_is_counted_every_peer_gets_telemetry_ftp_is_refused() {
    let mut h = start(None).await;
    h.heartbeat().await;
    for junk in [&b""[..], b"\xfd", b"\xfe\x09garbage garbage", &[0xFD; 300]] {
        h.client.send_to(junk, h.bridge_addr).await.expect("send");
    }
    // A second client that only talks (not an --out) also gets the streams.
    let other = UdpSocket::bind("127.0.0.1:0").await.expect("bind");
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message(GCS, &MavMessage::HEARTBEAT(HEARTBEAT_DATA { ..HEARTBEAT_DATA::DEFAULT }));
    other.send_to(raw.raw_bytes(), h.bridge_addr).await.expect("send");
    let mut buf = [0u8; 2048];
    let (n, _) =
        timeout(Duration::from_secs(2), other.recv_from(&mut buf)).await.expect("telemetry to the second peer").expect("recv");
    assert!(n > 10);

    let errors = h
        .wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::SYS_STATUS(s) if s.errors_comm >= 4 => Some(s.errors_comm),
            _ => None,
        })
        .await;
    assert!(errors.is_some(), "errors_comm counts the garbage");

    let mut payload = [0u8; 251];
    payload[0] = 5; // seq
    payload[3] = 4; // OpenFileRO
    h.send_v2(&MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: 1,
        target_component: 1,
        payload,
    }))
    .await;
    let nak = h
        .wait_msg(Duration::from_secs(1), |m| match m {
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => Some(f.payload),
            _ => None,
        })
        .await
        .expect("ftp reply");
    assert_eq!((nak[0], nak[3], nak[5], nak[12]), (6, 129, 4, 10), "NAK FileNotFound");
    let stats = h.stop().await;
    assert_eq!(stats.rx_bad_datagrams, 4);
}

#[tokio::test]
async fn request_message_and_interval() {
    let mut h = start(None).await;
    h.heartbeat().await;
    h.send_v2(&command(MavCmd::MAV_CMD_REQUEST_MESSAGE, [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let caps = h
        .wait_msg(Duration::from_secs(1), |m| match m {
            MavMessage::AUTOPILOT_VERSION(v) => Some(v.capabilities.bits()),
            _ => None,
        })
        .await
        .expect("AUTOPILOT_VERSION");
    // MISSION_FLOAT, PARAM_FLOAT, MISSION_INT, COMMAND_INT, SET_POSITION_TARGET_GLOBAL_INT,
    // MAVLINK2, MISSION_FENCE, MISSION_RALLY: ArduPlane's that morphsim supports.
    for bit in [1u64, 2, 4, 8, 256, 8192, 16384, 32768] {
        assert!(caps & bit != 0, "capability {bit}");
    }
    // ATTITUDE off, then back on at 20 Hz.
    h.send_v2(&command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [30.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    h.acks_during(Duration::from_millis(300)).await;
    let attitude = h.wait_msg(Duration::from_millis(700), |m| matches!(m, MavMessage::ATTITUDE(_)).then_some(())).await;
    assert!(attitude.is_none(), "ATTITUDE disabled");
    h.send_v2(&command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [30.0, 50_000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    // Rates are per simulated second (the harness runs at speed-up 10): count them on
    // the messages' own clock.
    let mut boot_ms = Vec::new();
    let _: Option<()> = h
        .wait_msg(Duration::from_secs(1), |m| {
            if let MavMessage::ATTITUDE(a) = m {
                boot_ms.push(a.time_boot_ms);
            }
            None
        })
        .await;
    let (first, last) = (boot_ms.first().copied().unwrap_or(0), boot_ms.last().copied().unwrap_or(0));
    let span_s = f64::from(last.saturating_sub(first)) / 1000.0;
    let hz = (boot_ms.len().saturating_sub(1)) as f64 / span_s.max(1e-3);
    assert!((16.0..=24.0).contains(&hz) && span_s > 2.0, "{hz:.1} Hz over {span_s:.1} simulated s at 20 Hz");
    h.stop().await;
}

#[tokio::test]
async fn tlog_records_both_directions() {
    let path = std::env::temp_dir().join(format!("morphsim-loopback-{}.tlog", std::process::id()));
    let mut h = start(Some(path.clone())).await;
    h.heartbeat().await;
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 15.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    h.acks_during(Duration::from_millis(300)).await;
    h.stop().await;
    let bytes = std::fs::read(&path).expect("tlog");
    let _ = std::fs::remove_file(&path);
    // Walk the records: 8-byte big-endian µs timestamp, then one frame.
    let mut at = 0;
    let mut ids = Vec::new();
    while at + 8 < bytes.len() {
        let stamp = u64::from_be_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
        assert!(stamp > 1_600_000_000_000_000, "unix µs");
        let f = &bytes[at + 8..];
        assert_eq!(f[0], 0xFD);
        let len = 12 + usize::from(f[1]);
        ids.push(u32::from_le_bytes([f[7], f[8], f[9], 0]));
        at += 8 + len;
    }
    assert_eq!(at, bytes.len());
    assert!(ids.contains(&0), "heartbeat sent");
    assert!(ids.contains(&76), "command received");
    assert!(ids.contains(&77), "ack sent");
}

/// CRC-valid frames with pseudo-random payloads for every message the bridge handles
/// (and some it does not), in v1 and v2: the bridge must keep serving.
#[tokio::test]
async fn random_payloads_in_valid_frames_never_stop_the_bridge() {
    use mavlink::Message;
    let mut h = start(None).await;
    h.heartbeat().await;
    let ids: [u32; 16] = [0, 4, 11, 20, 21, 23, 66, 75, 76, 86, 110, 111, 180, 244, 512, 9999];
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    for round in 0..400u32 {
        let id = ids[round as usize % ids.len()];
        let len = (next() % 256) as usize;
        let mut payload: Vec<u8> = (0..len).map(|_| next() as u8).collect();
        if id == 75 || id == 76 {
            // Aim at us half the time, so commands reach the translator.
            if payload.len() > 31 && round % 2 == 0 {
                payload[30] = 1;
                payload[31] = 1;
            }
        }
        let crc_extra = MavMessage::extra_crc(id);
        let frame = if round % 3 == 0 && id < 256 {
            let mut f = vec![0xFE, payload.len() as u8, round as u8, 255, 190, id as u8];
            f.extend_from_slice(&payload);
            let crc = mavlink::calculate_crc(&f[1..], crc_extra);
            f.extend_from_slice(&crc.to_le_bytes());
            f
        } else {
            raw_v2_frame(id, &payload, crc_extra)
        };
        h.client.send_to(&frame, h.bridge_addr).await.expect("send");
        if round % 50 == 0 {
            tokio::task::yield_now().await;
        }
    }
    // Still alive and still answering.
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let acks = h.acks_during(Duration::from_secs(2)).await;
    assert!(acks.contains(&(176, ACCEPTED, 255, 190)), "{acks:?}");
    h.heartbeat().await;
    h.stop().await;
}

// ---- mission protocol ------------------------------------------------------------

// MISSION_ITEM, MISSION_REQUEST and MISSION_SET_CURRENT are deprecated but still sent
// by ArduPilot's ground stations and pymavlink: the bridge serves them.
#[allow(deprecated)]
use mavlink::dialects::ardupilotmega::{
    MavFrame, MavMissionResult, MavMissionType, MISSION_CLEAR_ALL_DATA, MISSION_COUNT_DATA, MISSION_ITEM_DATA,
    MISSION_ITEM_INT_DATA, MISSION_REQUEST_DATA, MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA, MISSION_SET_CURRENT_DATA,
};

const HOME_LAT_E7: i32 = 473_977_420;
const HOME_LON_E7: i32 = 85_455_940;
const HOME_ALT_M: f32 = 488.0;

/// A MISSION_ITEM_INT for the bridge (ArduPilot numbering: item 0 is home).
fn item_int(seq: u16, command: MavCmd, frame: MavFrame, params: [f32; 4], x: i32, y: i32, z: f32) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: params[0],
        param2: params[1],
        param3: params[2],
        param4: params[3],
        x,
        y,
        z,
        seq,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

/// The same item as the float MISSION_ITEM (positions in degrees).
#[allow(deprecated)]
fn item_float(m: &MavMessage) -> MavMessage {
    let MavMessage::MISSION_ITEM_INT(i) = m else { unreachable!("built by item_int") };
    let positional = i.frame != MavFrame::MAV_FRAME_MISSION;
    let scale = |v: i32| if positional { v as f32 / 1e7 } else { v as f32 };
    MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
        param1: i.param1,
        param2: i.param2,
        param3: i.param3,
        param4: i.param4,
        x: scale(i.x),
        y: scale(i.y),
        z: i.z,
        seq: i.seq,
        command: i.command,
        target_system: 1,
        target_component: 1,
        frame: i.frame,
        current: 0,
        autocontinue: 1,
        mission_type: i.mission_type,
    })
}

/// Home, a waypoint 500 m north at 4512 m above home (5000 m AMSL), a speed change, the
/// morph to xi = 1, a waypoint at 5100 m AMSL with yaw NaN, and a jump back to item 1.
#[allow(deprecated)]
fn circuit() -> Vec<MavMessage> {
    let nan = f32::NAN;
    vec![
        item_int(0, MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_GLOBAL, [0.0; 4], HOME_LAT_E7, HOME_LON_E7, HOME_ALT_M),
        item_int(
            1,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            [0.0, 80.0, 0.0, 0.0],
            HOME_LAT_E7 + 44_966,
            HOME_LON_E7,
            4512.0,
        ),
        item_int(2, MavCmd::MAV_CMD_DO_CHANGE_SPEED, MavFrame::MAV_FRAME_MISSION, [0.0, 45.0, -1.0, 0.0], 0, 0, 0.0),
        item_int(3, MavCmd::MAV_CMD_DO_SET_ACTUATOR, MavFrame::MAV_FRAME_MISSION, [1.0, nan, nan, nan], 0, 0, 0.0),
        item_int(
            4,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_GLOBAL_INT,
            [0.0, 80.0, 0.0, nan],
            HOME_LAT_E7,
            HOME_LON_E7 + 66_000,
            5100.0,
        ),
        item_int(5, MavCmd::MAV_CMD_DO_JUMP, MavFrame::MAV_FRAME_MISSION, [1.0, 2.0, 0.0, 0.0], 0, 0, 0.0),
    ]
}

impl Harness {
    /// Uploads `items` as the client of the mission protocol does: MISSION_COUNT, then
    /// each requested item; returns the MISSION_ACK result, the requests seen and
    /// whether they were MISSION_REQUEST_INT.
    #[allow(deprecated)]
    async fn upload(&mut self, items: &[MavMessage]) -> (Option<MavMissionResult>, Vec<(u16, bool)>) {
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: items.len() as u16,
            target_system: 1,
            target_component: 1,
            ..MISSION_COUNT_DATA::DEFAULT
        });
        self.send_v2(&count).await;
        let mut requests = Vec::new();
        loop {
            let got = self
                .wait_msg(Duration::from_secs(3), |m| match m {
                    MavMessage::MISSION_REQUEST(r) => Some(Err((r.seq, false))),
                    MavMessage::MISSION_REQUEST_INT(r) => Some(Err((r.seq, true))),
                    MavMessage::MISSION_ACK(a) => Some(Ok(a.mavtype)),
                    _ => None,
                })
                .await;
            match got {
                Some(Ok(result)) => return (Some(result), requests),
                Some(Err((seq, int))) => {
                    requests.push((seq, int));
                    match items.get(usize::from(seq)) {
                        Some(item) => self.send_v2(item).await,
                        None => return (None, requests),
                    }
                }
                None => return (None, requests),
            }
        }
    }

    /// Downloads the mission with MISSION_REQUEST_INT (`int`) or MISSION_REQUEST.
    #[allow(deprecated)]
    async fn download(&mut self, int: bool) -> Vec<MavMessage> {
        let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            ..MISSION_REQUEST_LIST_DATA::DEFAULT
        });
        self.send_v2(&list).await;
        let count = self
            .wait_msg(Duration::from_secs(3), |m| match m {
                MavMessage::MISSION_COUNT(c) => Some(c.count),
                _ => None,
            })
            .await
            .expect("MISSION_COUNT");
        let mut items = Vec::new();
        for seq in 0..count {
            let mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
            let req = if int {
                MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                    seq,
                    target_system: 1,
                    target_component: 1,
                    mission_type,
                })
            } else {
                MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA { seq, target_system: 1, target_component: 1, mission_type })
            };
            self.send_v2(&req).await;
            let item = self
                .wait_msg(Duration::from_secs(3), |m| match &m {
                    MavMessage::MISSION_ITEM_INT(i) if int && i.seq == seq => Some(m),
                    MavMessage::MISSION_ITEM(i) if !int && i.seq == seq => Some(m),
                    _ => None,
                })
                .await
                .expect("item");
            items.push(item);
        }
        items
    }

    async fn mission_current(&self, pred: impl Fn(u16, u16) -> bool) -> Option<(u16, u16)> {
        self.wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::MISSION_CURRENT(c) if pred(c.seq, c.total) => Some((c.seq, c.total)),
            _ => None,
        })
        .await
    }
}

#[tokio::test]
#[allow(deprecated)]
async fn mission_upload_and_download_round_trip_with_home_as_item_0() {
    let mut h = start(None).await;
    h.heartbeat().await;
    let items = circuit();
    let (result, requests) = h.upload(&items).await;
    assert_eq!(result, Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    // Under the ArduPilot identity every item, home included, is asked for with
    // MISSION_REQUEST, in order, once.
    assert_eq!(requests, (0..6).map(|s| (s, false)).collect::<Vec<_>>());
    assert_eq!(h.mission_current(|_, total| total == 5).await, Some((1, 5)), "first item current, 5 items");

    let down = h.download(true).await;
    assert_eq!(down.len(), 6);
    let MavMessage::MISSION_ITEM_INT(home) = &down[0] else { panic!("{:?}", down[0]) };
    assert_eq!((home.x, home.y, home.z), (HOME_LAT_E7, HOME_LON_E7, HOME_ALT_M));
    let MavMessage::MISSION_ITEM_INT(wp) = &down[1] else { panic!() };
    // As uploaded: relative stays relative, GLOBAL_RELATIVE_ALT_INT as its twin (as ArduPlane).
    assert_eq!(
        (wp.command, wp.frame, wp.x, wp.z, wp.param2),
        (MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT, HOME_LAT_E7 + 44_966, 4512.0, 80.0)
    );
    let MavMessage::MISSION_ITEM_INT(wp4) = &down[4] else { panic!() };
    assert_eq!((wp4.frame, wp4.z), (MavFrame::MAV_FRAME_GLOBAL, 5100.0), "GLOBAL_INT comes back as GLOBAL");
    assert_eq!(wp.current, 1);
    let MavMessage::MISSION_ITEM_INT(speed) = &down[2] else { panic!() };
    assert_eq!((speed.command, speed.param2), (MavCmd::MAV_CMD_DO_CHANGE_SPEED, 45.0));
    let MavMessage::MISSION_ITEM_INT(morph) = &down[3] else { panic!() };
    assert_eq!((morph.command, morph.param1), (MavCmd::MAV_CMD_DO_SET_ACTUATOR, 1.0));
    let MavMessage::MISSION_ITEM_INT(jump) = &down[5] else { panic!() };
    assert_eq!((jump.command, jump.param1, jump.param2), (MavCmd::MAV_CMD_DO_JUMP, 1.0, 2.0));

    // The float path: uploaded as MISSION_ITEM, downloaded with MISSION_REQUEST.
    let floats: Vec<MavMessage> = items.iter().map(item_float).collect();
    assert_eq!(h.upload(&floats).await.0, Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    let down = h.download(false).await;
    let MavMessage::MISSION_ITEM(wp) = &down[4] else { panic!("{:?}", down[4]) };
    assert!((wp.y - 8.552194).abs() < 1e-5 && wp.z == 5100.0, "{wp:?}");
    h.stop().await;
}

#[tokio::test]
#[allow(deprecated)]
async fn bad_missions_are_rejected_with_their_code_and_the_old_mission_stays() {
    let mut h = start(None).await;
    h.heartbeat().await;
    let good = circuit();
    assert_eq!(h.upload(&good).await.0, Some(MavMissionResult::MAV_MISSION_ACCEPTED));

    let mut high = good.clone();
    high[4] = item_int(4, MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_GLOBAL, [0.0; 4], HOME_LAT_E7, HOME_LON_E7, 35_000.0);
    // NAV_VTOL_LAND: this aircraft has no VTOL.
    let mut vtol = good.clone();
    vtol[4] = item_int(4, MavCmd::MAV_CMD_NAV_VTOL_LAND, MavFrame::MAV_FRAME_GLOBAL, [0.0; 4], HOME_LAT_E7, HOME_LON_E7, 0.0);
    let mut nan_lat: Vec<MavMessage> = good.iter().map(item_float).collect();
    if let MavMessage::MISSION_ITEM(i) = &mut nan_lat[1] {
        i.x = f32::NAN;
    }
    let mut local = good.clone();
    local[1] = item_int(1, MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_LOCAL_NED, [0.0; 4], 0, 0, -10.0);
    let mut gap = good.clone();
    if let MavMessage::MISSION_ITEM_INT(i) = &mut gap[2] {
        i.seq = 3; // sent when item 2 is asked for: item 2 is skipped
    }
    let cases = [
        (high, MavMissionResult::MAV_MISSION_INVALID_PARAM7, "altitude 35000"),
        (vtol, MavMissionResult::MAV_MISSION_UNSUPPORTED, "item 4: command 85"),
        (nan_lat, MavMissionResult::MAV_MISSION_INVALID_PARAM5_X, "item 1: latitude"),
        (local, MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME, "item 1"),
        (gap, MavMissionResult::MAV_MISSION_INVALID_SEQUENCE, "item 3 sent, item 2 expected"),
    ];
    for (items, code, reason) in cases {
        let (result, _) = h.upload(&items).await;
        assert_eq!(result, Some(code), "{reason}");
        // The previous mission is still there, unchanged.
        let down = h.download(true).await;
        assert_eq!(down.len(), 6, "{reason}");
        let MavMessage::MISSION_ITEM_INT(wp) = &down[4] else { panic!() };
        assert_eq!(wp.z, 5100.0, "{reason}");
    }
    // The STATUSTEXT names the item (sent before the ACK, in 50-byte chunks).
    let mut high = good.clone();
    high[1] = item_int(1, MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_GLOBAL, [0.0; 4], HOME_LAT_E7, HOME_LON_E7, 30_000.0);
    h.send_v2(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 6,
        target_system: 1,
        target_component: 1,
        ..MISSION_COUNT_DATA::DEFAULT
    }))
    .await;
    let mut text = String::new();
    for seq in 0..6u16 {
        h.wait_msg(Duration::from_secs(3), |m| matches!(m, MavMessage::MISSION_REQUEST(r) if r.seq == seq).then_some(()))
            .await
            .expect("request");
        h.send_v2(&high[usize::from(seq)]).await;
    }
    let _: Option<()> = h
        .wait_msg(Duration::from_secs(2), |m| {
            match &m {
                MavMessage::STATUSTEXT(s) => text.push_str(s.text.to_str().unwrap_or("")),
                MavMessage::MISSION_ACK(_) => return Some(()),
                _ => {}
            }
            None
        })
        .await;
    assert!(text.contains("item 1") && text.contains("30000"), "{text}");

    // An unknown command number still gets its answer (the dialect cannot parse it).
    let mut payload = [0u8; 38];
    payload[28..30].copy_from_slice(&1u16.to_le_bytes()); // seq
    payload[30..32].copy_from_slice(&65000u16.to_le_bytes()); // command
    payload[32] = 1;
    payload[33] = 1;
    h.send_v2(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 2,
        target_system: 1,
        target_component: 1,
        ..MISSION_COUNT_DATA::DEFAULT
    }))
    .await;
    h.wait_msg(Duration::from_secs(3), |m| matches!(m, MavMessage::MISSION_REQUEST(r) if r.seq == 0).then_some(()))
        .await
        .expect("request 0");
    h.send_v2(&good[0]).await;
    h.wait_msg(Duration::from_secs(3), |m| matches!(m, MavMessage::MISSION_REQUEST(r) if r.seq == 1).then_some(()))
        .await
        .expect("request 1");
    let frame =
        raw_v2_frame(wire::MISSION_ITEM_INT_ID, &payload, <MavMessage as mavlink::Message>::extra_crc(wire::MISSION_ITEM_INT_ID));
    h.client.send_to(&frame, h.bridge_addr).await.expect("send");
    let ack = h
        .wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
        .await;
    assert_eq!(ack, Some(MavMissionResult::MAV_MISSION_UNSUPPORTED));
    assert_eq!(h.download(true).await.len(), 6);
    h.stop().await;
}

#[tokio::test]
#[allow(deprecated)]
async fn mission_clear_set_current_progress_and_other_types() {
    let mut h = start(None).await;
    h.heartbeat().await;
    assert_eq!(h.upload(&circuit()).await.0, Some(MavMissionResult::MAV_MISSION_ACCEPTED));

    h.send_v2(&MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA { seq: 4, target_system: 1, target_component: 1 })).await;
    assert_eq!(h.mission_current(|seq, _| seq == 4).await, Some((4, 5)));
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    assert_eq!(h.acks_during(Duration::from_millis(500)).await, vec![(224, ACCEPTED, 255, 190)]);
    assert_eq!(h.mission_current(|seq, _| seq == 2).await, Some((2, 5)));
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT, [9.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    assert_eq!(h.acks_during(Duration::from_millis(500)).await, vec![(224, DENIED, 255, 190)]);

    // AUTO flies the mission: progress.
    h.send_v2(&command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let reached = h
        .wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::MISSION_ITEM_REACHED(r) => Some(r.seq),
            _ => None,
        })
        .await;
    assert_eq!(reached, Some(2), "item 2 (link numbering) completed first");
    // Items 2 and 3 are DO items, done in one step: the current item moves past them.
    assert!(h.mission_current(|seq, _| seq > 2).await.is_some(), "MISSION_CURRENT follows");

    // No fence yet: an empty list of that type (no home item).
    h.send_v2(&MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
    }))
    .await;
    let count = h
        .wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::MISSION_COUNT(c) => Some((c.count, c.mission_type)),
            _ => None,
        })
        .await;
    assert_eq!(count, Some((0, MavMissionType::MAV_MISSION_TYPE_FENCE)));

    h.send_v2(&MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }))
    .await;
    let ack = h
        .wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
        .await;
    assert_eq!(ack, Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert_eq!(h.download(true).await.len(), 1, "home only");
    assert_eq!(h.mission_current(|_, total| total == u16::MAX).await, Some((0, u16::MAX)));
    h.stop().await;
}

#[test]
fn a_fleet_binds_no_port_twice_and_never_one_another_instance_sends_to() {
    let fleet: Vec<BridgeConfig> = (0..=server::LAST_INSTANCE).map(|i| BridgeConfig::for_instance(i).unwrap()).collect();
    let mut sysids: Vec<u8> = fleet.iter().map(|c| c.system_id).collect();
    sysids.dedup();
    assert_eq!(sysids, (1..=254).collect::<Vec<u8>>());
    let bound: Vec<u16> = fleet.iter().flat_map(|c| [c.listen.port(), c.tcp.map_or(0, |t| t.port())]).collect();
    let mut distinct = bound.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), bound.len(), "a port bound twice");
    for c in &fleet {
        for out in &c.outs {
            assert!(!bound.contains(&out.port()), "{} sends to a port an instance binds", c.system_id);
        }
    }
    // One ground-station port for all; an API port each for the first ten.
    assert!(fleet.iter().all(|c| c.outs[0].port() == server::DEFAULT_GCS_PORT));
    let api: Vec<u16> = fleet.iter().filter_map(|c| c.outs.get(1).map(std::net::SocketAddr::port)).collect();
    assert_eq!(api, (server::DEFAULT_API_PORT..server::DEFAULT_GCS_PORT).collect::<Vec<u16>>());
    let refused = BridgeConfig::for_instance(server::LAST_INSTANCE + 1).unwrap_err().to_string();
    assert_eq!(
        refused,
        "--instance 254 would be system id 255; ids above 254 are not free (255 is the ground station's): the last instance is 253"
    );
}

#[tokio::test]
async fn an_ignored_setpoint_is_told_once_and_local_position_ned_is_streamed() {
    use mavlink::dialects::ardupilotmega::{PositionTargetTypemask, SET_POSITION_TARGET_LOCAL_NED_DATA};
    let mut h = start(None).await;
    let hb = h.heartbeat().await;
    assert_eq!(hb.custom_mode, 7);
    // MAVSDK's offboard sends a stream of them.
    let setpoint = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        target_system: 1,
        target_component: 1,
        x: 100.0,
        type_mask: PositionTargetTypemask::empty(),
        ..SET_POSITION_TARGET_LOCAL_NED_DATA::DEFAULT
    });
    for _ in 0..20 {
        h.send_v2(&setpoint).await;
    }
    let mut told = 0;
    let mut local = None;
    let _: Option<()> = h
        .wait_msg(Duration::from_secs(2), |m| {
            match m {
                MavMessage::STATUSTEXT(t)
                    if t.text.to_str().unwrap_or("").starts_with("SET_POSITION_TARGET_LOCAL_NED ignored") =>
                {
                    told += 1
                }
                MavMessage::LOCAL_POSITION_NED(p) => local = Some(p),
                _ => {}
            }
            None
        })
        .await;
    assert_eq!(told, 1, "one text per peer and message type");
    let p = local.expect("LOCAL_POSITION_NED streamed");
    // The air start: 5000 m AMSL over a home at 488 m, flying at 40 m/s.
    assert!((p.z + 4512.0).abs() < 20.0 && (p.vx.hypot(p.vy) - 40.0).abs() < 2.0, "{p:?}");
    assert_eq!(h.heartbeat().await.custom_mode, 7, "the mode is unchanged");
    h.stop().await;
}
