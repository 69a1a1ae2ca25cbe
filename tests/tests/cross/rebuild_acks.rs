//! Commands whose effect needs a controller build, served with the builds off the
//! control step: the answer tells the truth. A PARAM_SET is echoed (PARAM_VALUE) once
//! decided, with the value then held; a COMMAND_LONG the vehicle answers in progress
//! gets MAV_RESULT_IN_PROGRESS, then its final result.

use std::collections::VecDeque;
use std::time::Duration;

use autopilot::vehicle::{names, CommandOutcome, ParamTable, Ticket, Vehicle, VehicleCommand, VehicleTelemetry};
use mavlink::dialects::ardupilotmega::{MavCmd, MavMessage, MavParamType, PARAM_SET_DATA};
use mavlink_bridge::wire;
use morphsim::vehicle::{Builds, SimVehicle, VehicleSetup};

use crate::common;
use common::*;

const IN_PROGRESS: u8 = 5;

fn served(altitude_m: f64, airspeed_mps: f64) -> SimVehicle {
    let setup = VehicleSetup {
        altitude_m,
        airspeed_mps,
        builds: Builds::Threaded,
        ..VehicleSetup::paper(sim::Aircraft::default_aircraft())
    };
    SimVehicle::new(setup).expect("vehicle")
}

fn ctrl_type(value: f32) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: names::CTRL_TYPE.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_INT8,
    })
}

/// The first PARAM_VALUE of CTRL_TYPE within `within`, and the STATUSTEXTs before it.
async fn ctrl_type_echo(h: &Harness, within: Duration) -> (Option<f32>, Vec<String>) {
    let mut texts = Vec::new();
    let value = h
        .wait_msg(within, |m| match m {
            MavMessage::PARAM_VALUE(p) if p.param_id.to_str().ok() == Some(names::CTRL_TYPE) => Some(p.param_value),
            MavMessage::STATUSTEXT(t) => {
                texts.push(t.text.to_str().unwrap_or("").to_owned());
                None
            }
            _ => None,
        })
        .await;
    (value, texts)
}

#[tokio::test]
async fn a_controller_switch_is_echoed_once_it_flies() {
    let mut h = Harness::start_vehicle(served(5000.0, 40.0), 1.0, |_| {}).await;
    h.heartbeat().await;
    h.send_v2(&ctrl_type(2.0)).await;
    // Longer than the bridge's 3 s command timeout: a debug build takes seconds.
    let (value, _) = ctrl_type_echo(&h, Duration::from_secs(30)).await;
    assert_eq!(value, Some(2.0), "the first echo is the new value, sent when the tube flies");
    assert_eq!(h.telemetry.borrow().controller, autopilot::vehicle::ControllerKind::Tube);
    assert_eq!(h.telemetry.borrow().ctrl_deadline_misses, 0, "the build ran off the control step");
    h.stop().await;
}

#[tokio::test]
async fn a_failed_build_is_echoed_with_the_old_value_and_the_reason() {
    // At 2000 m, 40 m/s the tube has no terminal set (docs/controllers.md).
    let mut h = Harness::start_vehicle(served(2000.0, 40.0), 1.0, |_| {}).await;
    h.heartbeat().await;
    h.send_v2(&ctrl_type(2.0)).await;
    let (value, texts) = ctrl_type_echo(&h, Duration::from_secs(30)).await;
    assert_eq!(value, Some(0.0), "refused: the MPC still flies");
    assert!(texts.iter().any(|t| t.starts_with("CTRL_TYPE refused")), "{texts:?}");
    assert_eq!(h.telemetry.borrow().controller, autopilot::vehicle::ControllerKind::Mpc);
    h.stop().await;
}

/// A vehicle that answers an airspeed command in progress and decides it after
/// `steps` steps: the bridge's side of a long command, alone.
struct SlowVehicle {
    inner: SimVehicle,
    decided_in: Option<(Ticket, u32)>,
    outcomes: VecDeque<(Ticket, CommandOutcome)>,
}

impl Vehicle for SlowVehicle {
    fn command(&mut self, command: VehicleCommand) -> CommandOutcome {
        match command {
            VehicleCommand::SetAirspeed { .. } => {
                let ticket = Ticket(7);
                self.decided_in = Some((ticket, 500));
                CommandOutcome::InProgress { ticket }
            }
            other => self.inner.command(other),
        }
    }
    fn step(&mut self) {
        self.inner.step();
        if let Some((ticket, left)) = self.decided_in.take() {
            if left == 0 {
                self.outcomes.push_back((ticket, CommandOutcome::failed("no such speed today")));
            } else {
                self.decided_in = Some((ticket, left - 1));
            }
        }
    }
    fn step_s(&self) -> f64 {
        self.inner.step_s()
    }
    fn telemetry(&self) -> VehicleTelemetry {
        self.inner.telemetry()
    }
    fn params(&self) -> &ParamTable {
        self.inner.params()
    }
    fn poll_outcome(&mut self) -> Option<(Ticket, CommandOutcome)> {
        self.outcomes.pop_front()
    }
}

#[tokio::test]
async fn a_long_command_is_acked_in_progress_then_finally() {
    let vehicle = SlowVehicle { inner: served(5000.0, 40.0), decided_in: None, outcomes: VecDeque::new() };
    // 500 steps of 10 ms at speed-up 1: 5 s, past the bridge's 3 s command timeout.
    let mut h = Harness::start_vehicle(vehicle, 1.0, |_| {}).await;
    h.heartbeat().await;
    h.send_v2(&command(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [0.0, 42.0, -1.0, 0.0, 0.0, 0.0, 0.0], 0)).await;
    let mut acks = Vec::new();
    let _: Option<()> = h
        .wait_for(Duration::from_secs(10), |frame| {
            if frame.message_id == wire::COMMAND_ACK_ID {
                let p = frame.payload();
                acks.push((ack_of(frame).1, p.get(3).copied().unwrap_or(0)));
            }
            (acks.len() == 2).then_some(())
        })
        .await;
    assert_eq!(acks, vec![(IN_PROGRESS, u8::MAX), (FAILED, 0)], "IN_PROGRESS (progress unknown), then the final result");
    h.stop().await;
}

fn ctrl_q_v(value: f32) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: "CTRL_Q_V".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

fn frame_from(sysid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut raw = mavlink::MAVLinkV2MessageRaw::new();
    raw.serialize_message(mavlink::MavHeader { system_id: u32::from(sysid), component_id: 190, sequence: seq }, msg);
    raw.raw_bytes().to_vec()
}

/// CTRL_Q_V answers (PARAM_VALUE) `socket` receives within `within`.
async fn q_v_answers(socket: &tokio::net::UdpSocket, within: Duration) -> usize {
    let mut buf = [0u8; 2048];
    let mut frames = Vec::new();
    let mut n = 0;
    let until = tokio::time::Instant::now() + within;
    while let Ok(Ok((len, _))) = tokio::time::timeout_at(until, socket.recv_from(&mut buf)).await {
        wire::frames(&buf[..len], &mut frames);
        n += frames
            .iter()
            .filter(|f| matches!(f.parse(), Ok(MavMessage::PARAM_VALUE(p)) if p.param_id.to_str().ok() == Some("CTRL_Q_V")))
            .count();
    }
    n
}

#[tokio::test]
async fn a_stream_of_writes_cannot_starve_a_controller_switch() {
    let mut h = Harness::start_vehicle(served(5000.0, 40.0), 1.0, |_| {}).await;
    h.heartbeat().await;
    let flooder = std::sync::Arc::new(tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap());
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    // 30 writes a second of CTRL_Q_V from another peer, each needing an MPC build.
    let flood = {
        let (flooder, stop, to) = (flooder.clone(), stop.clone(), h.bridge_addr);
        tokio::spawn(async move {
            let mut sent = 0usize;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                let value = if sent % 2 == 0 { 11.0 } else { 12.0 };
                flooder.send_to(&frame_from(77, sent as u8, &ctrl_q_v(value)), to).await.unwrap();
                sent += 1;
                tokio::time::sleep(Duration::from_millis(33)).await;
            }
            sent
        })
    };
    tokio::time::sleep(Duration::from_millis(300)).await;
    h.send_v2(&ctrl_type(3.0)).await;
    let started = tokio::time::Instant::now();
    let (value, texts) = ctrl_type_echo(&h, Duration::from_secs(20)).await;
    let took = started.elapsed();
    assert_eq!(value, Some(3.0), "the switch to the LQR never landed during the flood ({took:?}): {texts:?}");
    assert_eq!(h.telemetry.borrow().controller, autopilot::vehicle::ControllerKind::Lqr);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let sent = flood.await.unwrap();
    // Every write answered once, when its build landed.
    let answered = q_v_answers(&flooder, Duration::from_secs(10)).await;
    assert_eq!(answered, sent, "{answered} answers to {sent} writes");
    eprintln!("attack-figure 3: CTRL_TYPE landed {:.2} s after it was written under 30 writes/s; {answered} of {sent} writes answered once", took.as_secs_f64());
    h.stop().await;
}

#[tokio::test]
async fn a_burst_of_writes_is_answered_once_each() {
    let h = Harness::start_vehicle(served(5000.0, 40.0), 1.0, |_| {}).await;
    h.heartbeat().await;
    let writer = tokio::net::UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let burst = 100usize;
    for i in 0..burst {
        let value = 11.0 + (i % 7) as f32;
        writer.send_to(&frame_from(77, i as u8, &ctrl_q_v(value)), h.bridge_addr).await.unwrap();
        if i % 20 == 19 {
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    }
    let answered = q_v_answers(&writer, Duration::from_secs(15)).await;
    assert_eq!(answered, burst, "{answered} of a burst of {burst} writes answered");
    eprintln!("attack-figure 3: a burst of {burst} writes: {answered} answered once each");
    h.stop().await;
}
