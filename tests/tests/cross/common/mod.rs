//! The loopback harness the bridge tests share: the real vehicle (`SimVehicle`:
//! plant and autopilot) on its fixed-step thread, the MAVLink bridge in front of it on
//! an ephemeral port, and a client socket that is the bridge's `--out`. Also direct
//! views of the vehicle's published telemetry and parameters, for tests that must
//! check state without going through MAVLink.

// Each test file uses part of it.
#![allow(dead_code)]

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use autopilot::vehicle::{ParamTable, VehicleTelemetry};
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, COMMAND_LONG_DATA, HEARTBEAT_DATA};
use mavlink::{MAVLinkV1MessageRaw, MAVLinkV2MessageRaw, MavHeader};
use mavlink_bridge::wire;
use mavlink_bridge::{Bridge, BridgeConfig, BridgeError, BridgeStats};
use morphsim::vehicle::{SimVehicle, VehicleSetup};
use tokio::net::UdpSocket;
use tokio::sync::{oneshot, watch};
use tokio::time::{timeout, Instant};

/// The client's identity: a ground station.
pub const GCS: MavHeader = MavHeader { system_id: 255, component_id: 190, sequence: 0 };

pub const ACCEPTED: u8 = 0;
pub const DENIED: u8 = 2;
pub const UNSUPPORTED: u8 = 3;
pub const FAILED: u8 = 4;

pub struct Harness {
    pub client: UdpSocket,
    pub bridge_addr: SocketAddr,
    /// The TCP listener's address, when the configuration turned TCP on.
    pub tcp_addr: Option<SocketAddr>,
    pub telemetry: watch::Receiver<VehicleTelemetry>,
    pub params: watch::Receiver<ParamTable>,
    stop_bridge: Option<oneshot::Sender<()>>,
    bridge: tokio::task::JoinHandle<Result<BridgeStats, BridgeError>>,
    stop_vehicle: Arc<AtomicBool>,
    vehicle: Option<std::thread::JoinHandle<()>>,
    /// Sequence number of the client's next frame.
    pub seq: u8,
}

impl Harness {
    /// The paper's start (5000 m, 40 m/s, xi 0, CRUISE) at `speedup`; `configure`
    /// adjusts the bridge (tlog, signing key) before it binds.
    pub async fn start(speedup: f64, configure: impl FnOnce(&mut BridgeConfig)) -> Harness {
        let vehicle = SimVehicle::new(VehicleSetup::paper(sim::Aircraft::default_aircraft())).expect("vehicle");
        Self::start_vehicle(vehicle, speedup, configure).await
    }

    /// As [`Harness::start`], with `vehicle` behind the bridge.
    pub async fn start_vehicle<V: autopilot::vehicle::Vehicle + Send + 'static>(
        vehicle: V,
        speedup: f64,
        configure: impl FnOnce(&mut BridgeConfig),
    ) -> Harness {
        let client = UdpSocket::bind("127.0.0.1:0").await.expect("bind client");
        let (link, mut end) = mavlink_bridge::vehicle_link(
            autopilot::vehicle::Vehicle::telemetry(&vehicle),
            autopilot::vehicle::Vehicle::params(&vehicle).clone(),
        );
        let telemetry = link.watch_telemetry();
        let params = link.watch_params();
        let stop_vehicle = mavlink_bridge::link::stop_flag();
        let stop = stop_vehicle.clone();
        let vehicle_thread = std::thread::spawn(move || {
            let mut vehicle = vehicle;
            morphsim::pacing::run(&mut vehicle, &mut end, morphsim::pacing::Pacing::Paced { speedup }, &stop);
        });
        let mut config = BridgeConfig {
            listen: "127.0.0.1:0".parse().expect("addr"),
            outs: vec![client.local_addr().expect("addr")],
            tcp: None,
            ..BridgeConfig::default()
        };
        configure(&mut config);
        let bridge = Bridge::bind(config, link).await.expect("bind bridge");
        let bridge_addr = bridge.local_addr().expect("addr");
        let tcp_addr = bridge.tcp_local_addr().map(|a| a.expect("tcp addr"));
        let (tx, rx) = oneshot::channel::<()>();
        let task = tokio::spawn(bridge.run(async {
            let _ = rx.await;
        }));
        Harness {
            client,
            bridge_addr,
            tcp_addr,
            telemetry,
            params,
            stop_bridge: Some(tx),
            bridge: task,
            stop_vehicle,
            vehicle: Some(vehicle_thread),
            seq: 0,
        }
    }

    /// Stops bridge and vehicle; the bridge's counters.
    pub async fn stop(mut self) -> BridgeStats {
        if let Some(tx) = self.stop_bridge.take() {
            let _ = tx.send(());
        }
        let stats = (&mut self.bridge).await.expect("join").expect("bridge ok");
        self.stop_vehicle.store(true, Ordering::Relaxed);
        if let Some(v) = self.vehicle.take() {
            v.join().expect("vehicle thread");
        }
        stats
    }

    pub fn next_header(&mut self) -> MavHeader {
        let header = MavHeader { sequence: self.seq, ..GCS };
        self.seq = self.seq.wrapping_add(1);
        header
    }

    pub async fn send_bytes(&self, bytes: &[u8]) {
        self.client.send_to(bytes, self.bridge_addr).await.expect("send");
    }

    pub async fn send_v2(&mut self, msg: &MavMessage) {
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message(self.next_header(), msg);
        self.send_bytes(raw.raw_bytes()).await;
    }

    pub async fn send_v1(&mut self, msg: &MavMessage) {
        let mut raw = MAVLinkV1MessageRaw::new();
        raw.serialize_message(self.next_header(), msg);
        self.send_bytes(raw.raw_bytes()).await;
    }

    /// Drops whatever is queued on the client socket.
    pub async fn drain(&self) {
        let mut buf = [0u8; 2048];
        while let Ok(Ok(_)) = timeout(Duration::from_millis(1), self.client.recv_from(&mut buf)).await {}
    }

    /// Frames received for at most `within`, each passed to `f` until it returns `Some`.
    pub async fn wait_for<T>(&self, within: Duration, mut f: impl FnMut(&wire::Frame) -> Option<T>) -> Option<T> {
        let deadline = Instant::now() + within;
        let mut buf = [0u8; 2048];
        let mut frames = Vec::new();
        loop {
            let left = deadline.checked_duration_since(Instant::now())?;
            let Ok(Ok((n, _))) = timeout(left, self.client.recv_from(&mut buf)).await else {
                return None;
            };
            wire::frames(&buf[..n], &mut frames);
            for frame in &frames {
                if let Some(t) = f(frame) {
                    return Some(t);
                }
            }
        }
    }

    pub async fn wait_msg<T>(&self, within: Duration, mut f: impl FnMut(MavMessage) -> Option<T>) -> Option<T> {
        self.wait_for(within, |frame| frame.parse().ok().and_then(&mut f)).await
    }

    /// Every COMMAND_ACK (command, result, target system, target component) seen
    /// during `within`.
    pub async fn acks_during(&self, within: Duration) -> Vec<(u16, u8, u8, u8)> {
        let mut acks = Vec::new();
        let _: Option<()> = self
            .wait_for(within, |frame| {
                if frame.message_id == wire::COMMAND_ACK_ID {
                    acks.push(ack_of(frame));
                }
                None
            })
            .await;
        acks
    }

    pub async fn heartbeat(&self) -> HEARTBEAT_DATA {
        self.wait_msg(Duration::from_secs(3), |m| match m {
            MavMessage::HEARTBEAT(hb) => Some(hb),
            _ => None,
        })
        .await
        .expect("heartbeat")
    }
}

/// (command, result, target system, target component) of a COMMAND_ACK frame, read
/// from its wire layout (the dialect cannot parse an ACK of an unknown command).
pub fn ack_of(frame: &wire::Frame) -> (u16, u8, u8, u8) {
    let p = frame.payload();
    let mut b = [0u8; 10];
    b[..p.len().min(10)].copy_from_slice(&p[..p.len().min(10)]);
    (u16::from_le_bytes([b[0], b[1]]), b[2], b[8], b[9])
}

/// A ground station's HEARTBEAT.
pub fn gcs_heartbeat() -> MavMessage {
    use mavlink::dialects::ardupilotmega::{MavAutopilot, MavModeFlag, MavState, MavType};
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// COMMAND_LONG to system 1, component 1.
pub fn command(cmd: MavCmd, p: [f32; 7], confirmation: u8) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command: cmd,
        target_system: 1,
        target_component: 1,
        confirmation,
    })
}
