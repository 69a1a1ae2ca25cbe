//! Peers that behave as an attacker would, against the real vehicle behind the bridge
//! on loopback, while the harness client (an `--out` ground station) keeps flying:
//!
//! - a flood of datagrams packed with PARAM_REQUEST_LISTs: the bystander keeps at
//!   least 80 % of its stream rate and every command it sends is ACKed;
//! - a full peer table of squatters, each sending a heartbeat every 20 s: a late
//!   ground station (heartbeat at about 1 Hz) gets telemetry within 2 s;
//! - a client's refused commands and mission requests: their reasons go to that
//!   client, not to every operator's console;
//! - a client that turns every stream off or up to 100 Hz: the others' rates stay.

// Ground stations still send the legacy REQUEST_DATA_STREAM: so does the test.
#![allow(deprecated)]

use std::net::{SocketAddr, UdpSocket as StdSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::{
    MavCmd, MavMessage, MISSION_COUNT_DATA, MISSION_SET_CURRENT_DATA, PARAM_REQUEST_LIST_DATA, REQUEST_DATA_STREAM_DATA,
};
use mavlink::{MAVLinkV2MessageRaw, MavHeader};
use mavlink_bridge::wire;
use tokio::time::Instant;

use crate::common;
use common::*;

fn frame(sysid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message(MavHeader { system_id: u32::from(sysid), component_id: 190, sequence: seq }, msg);
    raw.raw_bytes().to_vec()
}

/// Frames (all but COMMAND_ACKs) and ACKs the harness client receives during `within`.
async fn count_streams(h: &Harness, within: Duration) -> (usize, usize) {
    let (mut frames, mut acks) = (0, 0);
    let _: Option<()> = h
        .wait_for(within, |f| {
            if f.message_id == wire::COMMAND_ACK_ID {
                acks += 1;
            } else {
                frames += 1;
            }
            None
        })
        .await;
    (frames, acks)
}

#[tokio::test]
async fn a_param_request_list_flood_starves_no_bystander_and_loses_no_command() {
    let mut h = Harness::start(4.0, |_| {}).await;
    let window = Duration::from_secs(2);
    h.drain().await;
    let (baseline, _) = count_streams(&h, window).await;
    assert!(baseline > 40, "baseline stream rate {baseline} in {window:?}");

    // As many PARAM_REQUEST_LISTs as one 2 KiB datagram holds, 50 datagrams a second
    // (what a debug build reads comfortably; each asked 7000 replies before).
    let request = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 });
    let one = frame(77, 0, &request);
    let packed: Vec<u8> =
        one.iter().copied().cycle().take(one.len() * (mavlink_bridge::server::MAX_DATAGRAM / one.len())).collect();
    let stop = Arc::new(AtomicBool::new(false));
    let flood = {
        let (stop, to) = (stop.clone(), h.bridge_addr);
        std::thread::spawn(move || {
            let attacker = StdSocket::bind("127.0.0.1:0").unwrap();
            attacker.set_nonblocking(true).unwrap();
            let mut sent = 0u64;
            while !stop.load(Ordering::Relaxed) {
                let _ = attacker.send_to(&packed, to);
                sent += 1;
                std::thread::sleep(Duration::from_millis(20));
                // Read nothing back: the replies pile up in the attacker's buffer.
            }
            sent
        })
    };
    tokio::time::sleep(Duration::from_millis(300)).await;
    // During the flood: the bystander's streams, and a command every 200 ms.
    let commands = 8;
    let started = Instant::now();
    let (mut frames, mut acks) = (0, 0);
    for _ in 0..commands {
        let ask = command(MavCmd::MAV_CMD_REQUEST_MESSAGE, [0.0; 7], 0);
        h.send_v2(&ask).await;
        let (f, a) = count_streams(&h, window / commands as u32).await;
        frames += f;
        acks += a;
    }
    let (f, a) = count_streams(&h, Duration::from_millis(500)).await;
    let during = started.elapsed();
    stop.store(true, Ordering::Relaxed);
    let sent = flood.join().unwrap();
    let rate = |n: usize, d: Duration| n as f64 / d.as_secs_f64();
    let (base_hz, flood_hz) = (rate(baseline, window), rate(frames, window));
    assert!(sent > 50, "the flood ran: {sent} datagrams");
    assert!(flood_hz >= 0.8 * base_hz, "bystander streams {flood_hz:.1}/s during the flood, {base_hz:.1}/s before");
    assert_eq!(acks + a, commands, "every command ACKed ({:?} of flood)", during);
    let _ = f;
    let stats = h.stop().await;
    assert!(stats.rx_frames > 100 * sent, "the bridge read the flood: {stats:?}");
}

#[tokio::test]
async fn a_late_ground_station_gets_telemetry_from_a_table_full_of_squatters() {
    let h = Harness::start(4.0, |_| {}).await;
    let hb = gcs_heartbeat();
    // The harness client is the one --out target: 31 squatters fill the 32 slots.
    let squatters: Vec<StdSocket> = (0..31).map(|_| StdSocket::bind("127.0.0.1:0").unwrap()).collect();
    let to: SocketAddr = h.bridge_addr;
    for (i, s) in squatters.iter().enumerate() {
        s.send_to(&frame(100 + i as u8, 0, &hb), to).unwrap();
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let late = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let started = Instant::now();
    let mut buf = [0u8; 2048];
    let mut frames = Vec::new();
    let mut heard = None;
    let mut seq = 0u8;
    'outer: while started.elapsed() < Duration::from_secs(2) {
        late.send_to(&frame(250, seq, &hb), to).await.unwrap();
        seq = seq.wrapping_add(1);
        // The squatters keep going, each a heartbeat every 20 s: one of them every 0.65 s.
        let i = usize::from(seq) % squatters.len();
        squatters[i].send_to(&frame(100 + i as u8, seq, &hb), to).unwrap();
        let until = tokio::time::Instant::now() + Duration::from_millis(650);
        while let Ok(Ok((n, _))) = tokio::time::timeout_at(until, late.recv_from(&mut buf)).await {
            wire::frames(&buf[..n], &mut frames);
            if frames.iter().any(|f| matches!(f.parse(), Ok(MavMessage::HEARTBEAT(_)))) {
                heard = Some(started.elapsed());
                break 'outer;
            }
        }
    }
    assert!(heard.is_some_and(|t| t < Duration::from_secs(2)), "late ground station heard nothing: {heard:?}");
    let stats = h.stop().await;
    assert!(stats.peers_evicted >= 1, "{stats:?}");
}

#[tokio::test]
async fn refused_commands_tell_their_sender_not_every_console() {
    // Real time: rates are per simulated second, and at a speed-up the streams to the
    // sender, unread for a second, would overflow its socket buffer and drop ACKs.
    let h = Harness::start(1.0, |_| {}).await;
    let other = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    h.drain().await;
    // 50 DO_CHANGE_SPEED to 1000 m/s, each DENIED with a reason.
    let refused = command(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [0.0, 1000.0, -1.0, 0.0, 0.0, 0.0, 0.0], 0);
    let n = 50u8;
    for seq in 0..n {
        other.send_to(&frame(200, seq, &refused), h.bridge_addr).await.unwrap();
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    // The mission service's refusals: a mission too long to store (NO_SPACE) and a
    // current item that does not exist, 10 of each, each with a reason.
    let too_long = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: 5000,
        target_system: 1,
        target_component: 1,
        ..MISSION_COUNT_DATA::DEFAULT
    });
    #[allow(deprecated)]
    let no_such_item =
        MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA { seq: 999, target_system: 1, target_component: 1 });
    let mission_refusals = 20u8;
    for seq in 0..mission_refusals {
        let msg = if seq % 2 == 0 { &too_long } else { &no_such_item };
        other.send_to(&frame(200, n + seq, msg), h.bridge_addr).await.unwrap();
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let mut texts_seen = 0;
    let _: Option<()> = h
        .wait_msg(Duration::from_millis(500), |m| {
            if let MavMessage::STATUSTEXT(t) = m {
                texts_seen += 1;
                eprintln!("the bystander saw: {:?}", t.text.to_str());
            }
            None
        })
        .await;
    assert_eq!(texts_seen, 0, "another client's refusals reached the bystander's console");
    // The sender got its reasons and its ACKs.
    let mut buf = [0u8; 2048];
    let mut frames = Vec::new();
    let (mut reasons, mut denied, mut mission_reasons) = (0, 0, 0);
    // It is a peer now and gets streams too: read for a while, not until silence.
    let until = tokio::time::Instant::now() + Duration::from_millis(500);
    while let Ok(Ok((len, _))) = tokio::time::timeout_at(until, other.recv_from(&mut buf)).await {
        wire::frames(&buf[..len], &mut frames);
        for f in &frames {
            if f.message_id == wire::COMMAND_ACK_ID && ack_of(f).1 == DENIED {
                denied += 1;
            } else if let Ok(MavMessage::STATUSTEXT(t)) = f.parse() {
                reasons += 1;
                let text = t.text.to_str().unwrap_or_default();
                mission_reasons += usize::from(text.starts_with("Mission"));
            }
        }
    }
    assert_eq!(denied, usize::from(n));
    assert!(reasons >= usize::from(n + mission_refusals), "{reasons} reasons for {n} + {mission_refusals} refusals");
    assert!(mission_reasons >= usize::from(mission_refusals), "{mission_reasons} mission reasons for {mission_refusals}");
    h.stop().await;
}

#[tokio::test]
async fn one_clients_message_intervals_are_its_own() {
    // Real time, so the counts per wall second below are the rates per simulated second.
    let h = Harness::start(1.0, |_| {}).await;
    let other = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let to = h.bridge_addr;
    // Every stream off (legacy), then ATTITUDE (30) at 100 Hz and VFR_HUD (74) off.
    let stop_all = MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
        req_message_rate: 0,
        target_system: 1,
        target_component: 1,
        req_stream_id: mavlink::dialects::ardupilotmega::MavDataStream::MAV_DATA_STREAM_ALL,
        start_stop: 0,
    });
    other.send_to(&frame(201, 0, &stop_all), to).await.unwrap();
    let fast = command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [30.0, 10_000.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    other.send_to(&frame(201, 1, &fast), to).await.unwrap();
    let off = command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [74.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0);
    other.send_to(&frame(201, 2, &off), to).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    h.drain().await;
    // The bystander keeps the defaults: ATTITUDE 10 Hz, VFR_HUD 5 Hz.
    let window = Duration::from_secs(2);
    let (mut attitude, mut vfr_hud) = (0, 0);
    let _: Option<()> = h
        .wait_for(window, |f| {
            match f.message_id {
                30 => attitude += 1,
                74 => vfr_hud += 1,
                _ => {}
            }
            None
        })
        .await;
    assert!((16..=24).contains(&attitude), "bystander ATTITUDE {attitude} in 2 s, default 10 Hz");
    assert!((8..=12).contains(&vfr_hud), "bystander VFR_HUD {vfr_hud} in 2 s, default 5 Hz");
    // The asker got what it asked for.
    let mut buf = [0u8; 2048];
    let mut frames = Vec::new();
    let (mut its_attitude, mut its_vfr_hud) = (0, 0);
    let until = tokio::time::Instant::now() + Duration::from_secs(1);
    while let Ok(Ok((len, _))) = tokio::time::timeout_at(until, other.recv_from(&mut buf)).await {
        wire::frames(&buf[..len], &mut frames);
        for f in &frames {
            match f.message_id {
                30 => its_attitude += 1,
                74 => its_vfr_hud += 1,
                _ => {}
            }
        }
    }
    assert!(its_attitude > 50, "the asker's ATTITUDE at 100 Hz: {its_attitude} in 1 s");
    assert_eq!(its_vfr_hud, 0);
    h.stop().await;
}
