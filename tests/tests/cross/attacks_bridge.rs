//! Round 3 of the attacks on the bridge, each against the real vehicle on loopback
//! with the harness client (an `--out` ground station, system id 255) as bystander:
//!
//! - sticks (RC_CHANNELS_OVERRIDE, MANUAL_CONTROL) from another system id than
//!   `SYSID_MYGCS` fly nothing;
//! - the vehicle's own frames bounced back, signed or not, make no peer;
//! - a flood of refused PARAM_SETs reaches no bystander, whose streams keep their rate;
//! - eight TCP connections that send half a frame lock no real client out;
//! - SET_MODE to target system 0 (broadcast) changes the mode;
//! - the largest mission accepted downloads at a 0.25 s retry without a retry.

// Ground stations still send the legacy SET_MODE and frame numbers: so does the test.
#![allow(deprecated)]

use std::net::UdpSocket as StdSocket;
use std::time::Duration;

use autopilot::vehicle::FlightMode;
use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MavModeFlag, MavParamType, MANUAL_CONTROL_DATA,
    MISSION_COUNT_DATA, MISSION_ITEM_INT_DATA, MISSION_REQUEST_INT_DATA, MISSION_REQUEST_LIST_DATA, PARAM_SET_DATA,
    RC_CHANNELS_OVERRIDE_DATA, SET_MODE_DATA,
};
use mavlink::{MAVLinkV2MessageRaw, MavHeader};
use mavlink_bridge::wire;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::time::{timeout, Instant};

use crate::common;
use common::*;

/// A measured figure for docs/hardening.md (`scripts/attacks.py` collects them).
fn figure(row: u8, text: &str) {
    eprintln!("attack-figure {row}: {text}");
}

fn frame(sysid: u8, compid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message(MavHeader { system_id: u32::from(sysid), component_id: compid, sequence: seq }, msg);
    raw.raw_bytes().to_vec()
}

fn rc_roll(pulse: u16) -> MavMessage {
    MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
        target_system: 1,
        target_component: 1,
        chan1_raw: pulse,
        chan2_raw: 1500,
        chan3_raw: 1500,
        chan4_raw: 1500,
        ..RC_CHANNELS_OVERRIDE_DATA::DEFAULT
    })
}

/// Frames `socket` receives within `within`.
async fn frames_on(socket: &tokio::net::UdpSocket, within: Duration) -> Vec<wire::Frame> {
    let mut buf = [0u8; 2048];
    let (mut all, mut frames) = (Vec::new(), Vec::new());
    let until = Instant::now() + within;
    while let Ok(Ok((n, _))) = tokio::time::timeout_at(until, socket.recv_from(&mut buf)).await {
        wire::frames(&buf[..n], &mut frames);
        all.append(&mut frames);
    }
    all
}

#[tokio::test]
async fn sticks_from_another_system_id_fly_nothing() {
    let mut h = Harness::start(2.0, |_| {}).await;
    let intruder = StdSocket::bind("127.0.0.1:0").unwrap();
    let manual = MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA { target: 1, x: 0, y: 1000, z: 700, ..Default::default() });
    for seq in 0..20u8 {
        intruder.send_to(&frame(77, 190, seq, &rc_roll(1900)), h.bridge_addr).unwrap();
        intruder.send_to(&frame(77, 190, seq, &manual), h.bridge_addr).unwrap();
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_ne!(h.telemetry.borrow().sticks.roll, 1.0, "sysid 77's RC override was taken");
    // In FBWA (accepted without RC, as ArduPlane) sysid 77's full-right stick banks nothing.
    let fbwa = command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    h.send_v2(&fbwa).await;
    let acks = h.acks_during(Duration::from_millis(300)).await;
    assert!(acks.iter().any(|a| a.0 == MavCmd::MAV_CMD_DO_SET_MODE as u16 && a.1 == 0), "{acks:?}");
    for seq in 20..45u8 {
        intruder.send_to(&frame(77, 190, seq, &rc_roll(1900)), h.bridge_addr).unwrap();
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let roll_deg = h.telemetry.borrow().roll_rad.to_degrees();
    assert!(roll_deg.abs() < 3.0, "sysid 77's stick banked the aircraft {roll_deg:.1} deg");
    // The ground station's own (255, SYSID_MYGCS's default) are flown.
    h.send_v2(&rc_roll(1900)).await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert_eq!(h.telemetry.borrow().sticks.roll, 1.0, "the ground station's RC override was not taken");
    figure(2, "sysid 77's RC_CHANNELS_OVERRIDE and MANUAL_CONTROL not taken (FBWA holds the wings level); sysid 255's taken");
    h.stop().await;
}

/// Bounces `datagrams` (frames the vehicle sent) back from 20 sockets; returns what
/// the bouncers are then sent.
async fn bounce(h: &Harness, datagrams: &[Vec<u8>]) -> usize {
    let mut bouncers = Vec::new();
    for _ in 0..20 {
        bouncers.push(tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap());
    }
    for b in &bouncers {
        for d in datagrams {
            b.send_to(d, h.bridge_addr).await.unwrap();
        }
    }
    let mut received = 0;
    for b in &bouncers {
        received += frames_on(b, Duration::from_millis(60)).await.len();
    }
    received
}

/// Datagrams the harness client receives from the vehicle within `within`.
async fn vehicle_datagrams(h: &Harness, within: Duration) -> Vec<Vec<u8>> {
    let mut buf = [0u8; 2048];
    let mut out = Vec::new();
    let until = Instant::now() + within;
    while let Ok(Ok((n, _))) = tokio::time::timeout_at(until, h.client.recv_from(&mut buf)).await {
        out.push(buf[..n].to_vec());
    }
    out
}

#[tokio::test]
async fn echoes_of_the_vehicles_own_frames_make_no_peer() {
    let h = Harness::start(2.0, |_| {}).await;
    let own = vehicle_datagrams(&h, Duration::from_millis(300)).await;
    assert!(own.len() > 5, "the vehicle streams: {}", own.len());
    assert_eq!(bounce(&h, &own).await, 0, "bouncers of unsigned echoes were served streams");
    h.stop().await;

    // Signed: the echo carries a valid signature of the vehicle's own key.
    let key = mavlink_bridge::signing::SigningKey::from_secret([7; 32]);
    let h = Harness::start(2.0, |c| c.signing = Some(key)).await;
    let own = vehicle_datagrams(&h, Duration::from_millis(300)).await;
    assert!(own.len() > 5, "the vehicle streams signed: {}", own.len());
    assert_eq!(bounce(&h, &own).await, 0, "bouncers of signed echoes were served streams");
    figure(4, "20 bouncers of the vehicle's frames, unsigned and signed: 0 frames sent to them");
    h.stop().await;
}

#[tokio::test]
async fn a_flood_of_refused_param_sets_reaches_no_bystander() {
    // Real time: the stream counts per wall second are the rates.
    let h = Harness::start(1.0, |_| {}).await;
    h.drain().await;
    let window = Duration::from_secs(1);
    let flooder = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    // AIRSPEED_CRUISE 1000 m/s: refused every time, the value stays.
    let refused = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 1000.0,
        target_system: 1,
        target_component: 1,
        param_id: "AIRSPEED_CRUISE".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    });
    let writes = 300u16;
    // The bystander's rate is a wall-clock count, judged beside the other tests on two
    // cores: there a frame can be read late (the flood and both readers share this test's
    // thread, the server shares the cores), so the count runs over the flood and a second
    // after it, against twice the second before: a frame delayed by the load still counts,
    // one the flood cost does not. A neighbour's burst can still take a window's share, so
    // up to three attempts; a flood that starved the bystander would fail all three. No
    // PARAM_VALUE may reach the bystander in any attempt.
    let mut rates = Vec::new();
    let mut answered_min = usize::MAX;
    for attempt in 0u8..3 {
        let before = frames_on(&h.client, window).await.len();
        let flood = async {
            for k in 0..writes {
                let seq = (k as u8).wrapping_add(attempt.wrapping_mul(100));
                flooder.send_to(&frame(77, 190, seq, &refused), h.bridge_addr).await.unwrap();
                if k % 10 == 9 {
                    tokio::time::sleep(Duration::from_millis(30)).await;
                }
            }
        };
        // The flooder reads its answers meanwhile, as a client does (unread, its socket
        // buffer would drop them).
        let (_, during, answers) =
            tokio::join!(flood, frames_on(&h.client, 2 * window), frames_on(&flooder, Duration::from_secs(3)));
        let param_values = during.iter().filter(|f| matches!(f.parse(), Ok(MavMessage::PARAM_VALUE(_)))).count();
        assert_eq!(param_values, 0, "another peer's refused writes were broadcast to the bystander");
        // The flooder was answered, one PARAM_VALUE per write.
        let answered = answers.iter().filter(|f| matches!(f.parse(), Ok(MavMessage::PARAM_VALUE(_)))).count();
        assert!(answered >= usize::from(writes) * 9 / 10, "{answered} of {writes} writes answered");
        answered_min = answered_min.min(answered);
        rates.push((during.len(), 2 * before));
        if during.len() as f64 > 0.9 * (2 * before) as f64 {
            break;
        }
    }
    let best = rates.iter().map(|&(d, b)| d as f64 / b as f64).fold(0.0, f64::max);
    assert!(
        best > 0.9,
        "bystander frames over the flood and a second after it, against the two seconds before, each attempt: {rates:?}"
    );
    figure(
        5,
        &format!(
            "{writes} refused writes: 0 PARAM_VALUE to the bystander, its telemetry {:.0} % of before ({} attempt(s)); at least {answered_min} answers to the writer",
            best * 100.0,
            rates.len()
        ),
    );
    h.stop().await;
}

#[tokio::test]
async fn half_frames_on_every_tcp_slot_lock_no_client_out() {
    let h = Harness::start(2.0, |c| c.tcp = Some("127.0.0.1:0".parse().unwrap())).await;
    let addr = h.tcp_addr.expect("TCP on");
    let hb = frame(200, 190, 0, &gcs_heartbeat());
    let mut silent = Vec::new();
    for _ in 0..8 {
        let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
        s.write_all(&hb[..hb.len() / 2]).await.unwrap();
        silent.push(s);
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    tokio::time::sleep(Duration::from_millis(200)).await;
    let mut client = tokio::net::TcpStream::connect(addr).await.unwrap();
    client.write_all(&frame(255, 190, 0, &gcs_heartbeat())).await.unwrap();
    let started = Instant::now();
    let mut buf = vec![0u8; 4096];
    let mut got = Vec::new();
    let mut frames = Vec::new();
    let mut heard = false;
    while started.elapsed() < Duration::from_secs(3) && !heard {
        match timeout(Duration::from_millis(500), client.read(&mut buf)).await {
            Ok(Ok(0)) => break,
            Ok(Ok(n)) => got.extend_from_slice(&buf[..n]),
            Ok(Err(_)) => break,
            Err(_) => {}
        }
        mavlink_bridge::server::split_stream(&mut got, &mut frames, |bytes, valid| {
            heard |= valid && bytes.get(7) == Some(&0);
        });
    }
    assert!(heard, "a real TCP client got no heartbeat with eight half-frame connections open");
    figure(
        10,
        &format!(
            "a real client heard a heartbeat {:.2} s after connecting (the idlest half-frame connection closed)",
            started.elapsed().as_secs_f64()
        ),
    );
    drop(silent);
    let stats = h.stop().await;
    assert!(stats.peers_evicted >= 1, "{stats:?}");
}

#[tokio::test]
async fn set_mode_to_the_broadcast_system_changes_the_mode() {
    let mut h = Harness::start(2.0, |_| {}).await;
    let loiter = MavMessage::SET_MODE(SET_MODE_DATA {
        custom_mode: 12,
        target_system: 0,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    });
    h.send_v2(&loiter).await;
    let acks = h.acks_during(Duration::from_millis(800)).await;
    assert!(acks.iter().any(|a| a.0 == 11 && a.1 == ACCEPTED), "SET_MODE to system 0 not ACCEPTED: {acks:?}");
    assert_eq!(h.telemetry.borrow().mode, FlightMode::Loiter);
    figure(11, "ACCEPTED, mode LOITER");
    h.stop().await;
}

/// Home and 1000 waypoints: the largest mission accepted.
fn largest_mission() -> Vec<MavMessage> {
    (0..=missions::mission::MAX_ITEMS as u16)
        .map(|seq| {
            let (frame, z) = if seq == 0 {
                (MavFrame::MAV_FRAME_GLOBAL, 488.0)
            } else {
                (MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 4512.0)
            };
            MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
                param2: 80.0,
                x: 473_977_420 + i32::from(seq) * 100,
                y: 85_455_940,
                z,
                seq,
                command: MavCmd::MAV_CMD_NAV_WAYPOINT,
                target_system: 1,
                target_component: 1,
                frame,
                autocontinue: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                ..MISSION_ITEM_INT_DATA::DEFAULT
            })
        })
        .collect()
}

#[tokio::test]
async fn the_largest_mission_downloads_at_a_quarter_second_retry_without_a_retry() {
    let mut h = Harness::start(2.0, |_| {}).await;
    let items = largest_mission();
    let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: items.len() as u16,
        target_system: 1,
        target_component: 1,
        ..MISSION_COUNT_DATA::DEFAULT
    });
    h.send_v2(&count).await;
    let mut last = None;
    let result = loop {
        let got = h
            .wait_msg(Duration::from_secs(20), |m| match m {
                MavMessage::MISSION_REQUEST_INT(r) => Some(Err(r.seq)),
                MavMessage::MISSION_REQUEST(r) => Some(Err(r.seq)),
                MavMessage::MISSION_ACK(a) => Some(Ok(a.mavtype)),
                _ => None,
            })
            .await;
        match got {
            Some(Ok(result)) => break result,
            Some(Err(seq)) => {
                last = Some(seq);
                h.send_v2(&items[usize::from(seq)]).await
            }
            None => panic!("upload stalled after item {last:?}"),
        }
    };
    assert_eq!(result, MavMissionResult::MAV_MISSION_ACCEPTED);
    let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
        ..MISSION_REQUEST_LIST_DATA::DEFAULT
    });
    h.send_v2(&list).await;
    let n = h
        .wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::MISSION_COUNT(c) => Some(c.count),
            _ => None,
        })
        .await
        .expect("MISSION_COUNT");
    assert_eq!(usize::from(n), items.len());
    let started = Instant::now();
    let mut retries = 0;
    for seq in 0..n {
        let request = MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        });
        loop {
            h.send_v2(&request).await;
            let got = h
                .wait_msg(Duration::from_millis(250), |m| match m {
                    MavMessage::MISSION_ITEM_INT(i) if i.seq == seq => Some(()),
                    _ => None,
                })
                .await;
            if got.is_some() {
                break;
            }
            retries += 1;
            assert!(retries < 50, "download stalled at item {seq}");
        }
    }
    let took = started.elapsed();
    assert_eq!(retries, 0, "{retries} retries at 0.25 s over a download of {n} items ({took:?})");
    let stats = h.stop().await;
    assert_eq!(stats.replies_dropped, 0, "{stats:?}");
    figure(
        12,
        &format!("{n} items in {:.2} s, {retries} retries, {} replies dropped", took.as_secs_f64(), stats.replies_dropped),
    );
}
