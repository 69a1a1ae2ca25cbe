//! MAVLink 2 signing end to end on loopback: the bridge with a key, the real vehicle
//! behind it, clients that sign with rust-mavlink's own `SigningData` (not the bridge's
//! code), ephemeral ports only.

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavParamType, COMMAND_LONG_DATA, PARAM_SET_DATA};
use mavlink::{MAVLinkMessageRaw, MAVLinkV2MessageRaw, SigningConfig, SigningData};
use mavlink_bridge::signing::SigningKey;
use mavlink_bridge::wire;
use tokio::net::UdpSocket;
use tokio::time::timeout;

const PASSPHRASE: &str = "morphsim signing test";

use crate::common;
use common::*;

/// Bridge (with `key`) + the real vehicle at speed-up 10.
async fn start(key: Option<SigningKey>) -> Harness {
    Harness::start(10.0, |c| c.signing = key).await
}

impl Harness {
    /// The frame's bytes: signed by `signer` (rust-mavlink's implementation), or unsigned.
    fn frame(&mut self, msg: &MavMessage, signer: Option<&SigningData>) -> Vec<u8> {
        let mut raw = MAVLinkV2MessageRaw::new();
        let header = self.next_header();
        match signer {
            Some(s) => {
                raw.serialize_message_for_signing(header, msg);
                s.sign_message(&mut raw);
            }
            None => raw.serialize_message(header, msg),
        }
        raw.raw_bytes().to_vec()
    }

    async fn send(&mut self, msg: &MavMessage, signer: Option<&SigningData>) {
        let bytes = self.frame(msg, signer);
        self.send_bytes(&bytes).await;
    }

    /// COMMAND_ACKs (command, result) seen during `within`.
    async fn acks(&self, within: Duration) -> Vec<(u16, u8)> {
        self.acks_during(within).await.into_iter().map(|(c, r, _, _)| (c, r)).collect()
    }

    async fn mode(&self) -> u32 {
        self.wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::HEARTBEAT(hb) => Some(hb.custom_mode),
            _ => None,
        })
        .await
        .expect("heartbeat")
    }

    async fn named(&self, name: &str) -> Option<f32> {
        self.wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::NAMED_VALUE_FLOAT(n) if n.name.to_str().ok() == Some(name) => Some(n.value),
            _ => None,
        })
        .await
    }
}

fn signer(passphrase: &str, link_id: u8) -> SigningData {
    let key = SigningKey::from_passphrase(passphrase);
    SigningData::from_config(SigningConfig::new(*key.secret(), link_id, true, false))
}

fn guided() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: 1.0,
        param2: 15.0,
        command: MavCmd::MAV_CMD_DO_SET_MODE,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    })
}

fn set_xi(value: f32) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: autopilot::vehicle::names::MORPH_XI.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

const SET_MODE: u16 = 176;
const CRUISE: u32 = 7;
const GUIDED: u32 = 15;

#[tokio::test]
async fn signed_commands_are_obeyed_and_answered_signed() {
    let mut h = start(Some(SigningKey::from_passphrase(PASSPHRASE))).await;
    assert_eq!(h.mode().await, CRUISE);
    let s = signer(PASSPHRASE, 7);
    h.send(&guided(), Some(&s)).await;
    assert_eq!(h.acks(Duration::from_millis(600)).await, vec![(SET_MODE, 0)]);
    assert_eq!(h.mode().await, GUIDED);
    h.send(&set_xi(0.5), Some(&s)).await;
    assert_eq!(h.named("XI_CMD").await, Some(0.5));
    let stats = h.stop().await;
    assert_eq!(stats.signing_rejects(), 0);
    assert_eq!((stats.commands, stats.acks_accepted), (1, 1));
}

#[tokio::test]
async fn unsigned_and_wrongly_signed_frames_change_nothing_and_are_counted() {
    let mut h = start(Some(SigningKey::from_passphrase(PASSPHRASE))).await;
    assert_eq!(h.mode().await, CRUISE);
    let wrong = signer("not the passphrase", 7);
    for _ in 0..3 {
        h.send(&guided(), None).await;
        h.send(&set_xi(0.5), None).await;
        h.send(&guided(), Some(&wrong)).await;
        h.send(&set_xi(0.5), Some(&wrong)).await;
    }
    // No ACK, no PARAM_VALUE; the operator hears about it; the counter shows it.
    let mut acks = 0;
    let mut param_values = 0;
    let mut texts = Vec::new();
    let _: Option<()> = h
        .wait_msg(Duration::from_millis(2500), |m| {
            match m {
                MavMessage::COMMAND_ACK(_) => acks += 1,
                MavMessage::PARAM_VALUE(_) => param_values += 1,
                MavMessage::STATUSTEXT(t) => texts.push(t.text.to_str().unwrap_or("").to_owned()),
                _ => {}
            }
            None
        })
        .await;
    assert_eq!((acks, param_values), (0, 0));
    assert!(texts.iter().any(|t| t.starts_with("Signing: 12 frames ignored")), "{texts:?}");
    assert_eq!(h.named("SIG_REJ").await, Some(12.0));
    assert_eq!(h.mode().await, CRUISE);
    assert_eq!(h.named("XI_CMD").await, Some(0.0));
    let stats = h.stop().await;
    assert_eq!((stats.rx_unsigned, stats.rx_bad_signature, stats.rx_replayed), (6, 6, 0));
    assert_eq!(stats.commands, 0);
}

#[tokio::test]
async fn a_replayed_frame_is_refused() {
    let mut h = start(Some(SigningKey::from_passphrase(PASSPHRASE))).await;
    h.mode().await;
    let s = signer(PASSPHRASE, 2);
    // COMMAND_LONG with confirmation 0 is a new command every time it arrives, so a
    // replay that got through would be executed and ACKed again.
    let bytes = h.frame(&guided(), Some(&s));
    h.send_bytes(&bytes).await;
    h.send_bytes(&bytes).await;
    h.send_bytes(&bytes).await;
    assert_eq!(h.acks(Duration::from_millis(800)).await, vec![(SET_MODE, 0)]);
    // A frame signed a minute and a half ago on a stream never seen: refused too.
    let old = SigningData::from_config(SigningConfig::new(*SigningKey::from_passphrase(PASSPHRASE).secret(), 9, true, false));
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message_for_signing(GCS, &guided());
    old.sign_message(&mut raw);
    let stale_ts = mavlink_bridge::signing::timestamp_now() - 9_000_000;
    raw.signature_timestamp_bytes_mut().copy_from_slice(&stale_ts.to_le_bytes()[..6]);
    let mut sig = [0u8; 6];
    raw.calculate_signature(SigningKey::from_passphrase(PASSPHRASE).secret(), &mut sig);
    raw.signature_value_mut().copy_from_slice(&sig);
    h.send_bytes(raw.raw_bytes()).await;
    assert_eq!(h.acks(Duration::from_millis(500)).await, vec![]);
    let stats = h.stop().await;
    assert_eq!((stats.rx_replayed, stats.commands), (3, 1));
}

#[tokio::test]
async fn telemetry_is_signed_with_wall_clock_timestamps_that_increase() {
    let key = SigningKey::from_passphrase(PASSPHRASE);
    let h = start(Some(key.clone())).await;
    // rust-mavlink's verifier: right key, and per stream strictly increasing timestamps.
    let verifier = SigningData::from_config(SigningConfig::new(*key.secret(), 0, false, false));
    let mut count = 0;
    let mut last_ts = 0u64;
    let mut link_ids = std::collections::BTreeSet::new();
    let _: Option<()> = h
        .wait_for(Duration::from_millis(1500), |frame| {
            let MAVLinkMessageRaw::V2(raw) = &frame.raw else { panic!("MAVLink 1 sent") };
            assert!(verifier.verify_signature(raw), "frame {} not validly signed", frame.message_id);
            assert!(raw.signature_timestamp() > last_ts);
            last_ts = raw.signature_timestamp();
            link_ids.insert(raw.signature_link_id());
            count += 1;
            None
        })
        .await;
    assert!(count > 20, "{count} frames");
    // Wall clock in 10 us since 2015 (the harness runs at speed-up 10: not sim time).
    let now = mavlink_bridge::signing::timestamp_now();
    assert!(now - last_ts < 200_000, "timestamp {last_ts} is {} s behind the clock", (now - last_ts) / 100_000);
    let since_2015_s = SystemTime::now().duration_since(UNIX_EPOCH).expect("clock").as_secs() - 1_420_070_400;
    assert_eq!(now / 100_000, since_2015_s);
    // The --out target is one link.
    assert_eq!(link_ids.len(), 1);
    // A second peer (signed, so accepted) is served on a link of its own; its ACK is signed.
    let second = UdpSocket::bind("127.0.0.1:0").await.expect("bind");
    let mut raw = MAVLinkV2MessageRaw::new();
    raw.serialize_message_for_signing(GCS, &guided());
    signer(PASSPHRASE, 1).sign_message(&mut raw);
    second.send_to(raw.raw_bytes(), h.bridge_addr).await.expect("send");
    let mut buf = [0u8; 512];
    let mut frames = Vec::new();
    let mut second_link = None;
    while second_link.is_none() {
        let (n, _) = timeout(Duration::from_secs(2), second.recv_from(&mut buf)).await.expect("reply").expect("recv");
        wire::frames(&buf[..n], &mut frames);
        for f in &frames {
            if let (wire::COMMAND_ACK_ID, MAVLinkMessageRaw::V2(raw)) = (f.message_id, &f.raw) {
                assert!(verifier.verify_signature(raw), "ACK not signed");
                second_link = Some(raw.signature_link_id());
            }
        }
    }
    assert!(!link_ids.contains(&second_link.expect("ack")), "{link_ids:?} {second_link:?}");
    h.stop().await;
}

#[tokio::test]
async fn without_a_key_nothing_is_signed_and_unsigned_commands_work() {
    let mut h = start(None).await;
    h.mode().await;
    h.send(&guided(), None).await;
    assert_eq!(h.acks(Duration::from_millis(600)).await, vec![(SET_MODE, 0)]);
    let signed = h
        .wait_for(Duration::from_millis(500), |f| match &f.raw {
            MAVLinkMessageRaw::V2(raw) if raw.incompatibility_flags() & 1 != 0 => Some(()),
            _ => None,
        })
        .await;
    assert!(signed.is_none());
    assert_eq!(h.named("SIG_REJ").await, None);
    h.stop().await;
}
