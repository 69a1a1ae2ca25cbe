use super::codes::non_int_twin;
use super::*;
use interface::Home;

const KEY: PeerKey = (SocketAddr::V4(std::net::SocketAddrV4::new(std::net::Ipv4Addr::LOCALHOST, 14550)), 255, 190);

fn item(seq: u16, command: u16, frame: u8, params: [f32; 4], x: f64, y: f64, z: f32) -> RawMissionItem {
    RawMissionItem {
        seq,
        command,
        frame,
        params,
        x,
        y,
        z,
        int: false,
        target_system: 1,
        target_component: 1,
        current: 0,
        autocontinue: 1,
        mission_type: 0,
    }
}

fn wp(seq: u16, alt: f32) -> RawMissionItem {
    item(seq, cmd::NAV_WAYPOINT, frame::GLOBAL, [0.0, 50.0, 0.0, f32::NAN], 47.4, 8.55, alt)
}

fn count(n: u16) -> MISSION_COUNT_DATA {
    MISSION_COUNT_DATA { count: n, target_system: 1, target_component: 1, ..MISSION_COUNT_DATA::DEFAULT }
}

/// Uploads home, a waypoint and `it` (as MISSION_ITEM_INT when `it.int`), then
/// downloads `it` with MISSION_REQUEST_INT and MISSION_REQUEST.
fn round_trip(it: RawMissionItem) -> (MISSION_ITEM_INT_DATA, MISSION_ITEM_DATA) {
    let mut f = Fixture::new();
    let mut s = MissionService::new(Identity::ArdupilotPlane);
    let (mut out, now) = (Vec::new(), Instant::now());
    s.on_count(KEY, &count(3), now, &mut out);
    for i in [wp(0, 5000.0), wp(1, 5000.0), it] {
        out.clear();
        s.on_item(KEY, &i, &f.view(), now, &mut out);
    }
    let Some(Effect::Submit { op, command: VehicleCommand::SetMission(m), .. }) = out.pop() else {
        panic!("{it:?} refused: {out:?}");
    };
    s.on_outcome(KEY, op, MavResult::MAV_RESULT_ACCEPTED, now, &mut out);
    f.mission = m;
    out.clear();
    s.on_request(KEY, 2, MavMissionType::MAV_MISSION_TYPE_MISSION, true, &f.view(), &mut out);
    s.on_request(KEY, 2, MavMissionType::MAV_MISSION_TYPE_MISSION, false, &f.view(), &mut out);
    match &out[..] {
        [Effect::Reply { msg: MavMessage::MISSION_ITEM_INT(a), .. }, Effect::Reply { msg: MavMessage::MISSION_ITEM(b), .. }] => {
            (a.clone(), b.clone())
        }
        other => panic!("{it:?}: {other:?}"),
    }
}

#[test]
fn every_stored_command_and_frame_comes_back_on_both_requests() {
    let (lat, lon) = (47.401_234_5, 8.551_234_5);
    let nan = f32::NAN;
    let home_m = Home::default().altitude_amsl_m as f32;
    // (command, params 1-4, altitude in a GLOBAL frame): a valid item of each command.
    let mut cases: Vec<(u16, [f32; 4], f32)> = vec![
        (cmd::NAV_WAYPOINT, [0.0, 50.0, 0.0, nan], 5000.0),
        (cmd::NAV_LOITER_UNLIM, [0.0, 0.0, 300.0, 0.0], 5000.0),
        (cmd::NAV_LOITER_TURNS, [2.0, 0.0, 300.0, 0.0], 5000.0),
        (cmd::NAV_LOITER_TIME, [30.0, 0.0, -300.0, 0.0], 5000.0),
        (cmd::NAV_RETURN_TO_LAUNCH, [nan; 4], 0.0),
        (cmd::NAV_LAND, [0.0, 0.0, 0.0, nan], 500.0),
        (cmd::NAV_TAKEOFF, [12.0, 0.0, 0.0, nan], 5000.0),
        (cmd::CONDITION_DELAY, [5.0, 0.0, 0.0, 0.0], 0.0),
        (cmd::DO_JUMP, [1.0, 3.0, 0.0, 0.0], 0.0),
        (cmd::DO_CHANGE_SPEED, [0.0, 45.0, -1.0, 0.0], 0.0),
        (cmd::DO_SET_SERVO, [9.0, 1500.0, 0.0, 0.0], 0.0),
        (cmd::DO_CHANGE_ALTITUDE, [5100.0, 0.0, 0.0, 0.0], 0.0),
        (cmd::DO_SET_ACTUATOR, [0.5, nan, nan, nan], 0.0),
        (cmd::DO_LAND_START, [0.0; 4], 0.0),
    ];
    cases.extend(item::PAYLOAD_COMMANDS.map(|(c, _)| (c, [1.0, 2.0, 3.0, 4.0], 100.0)));
    for (command, params, z_global) in cases {
        let has_altitude = item::is_positional(command) || command == cmd::NAV_TAKEOFF;
        let frames = if has_altitude {
            [frame::GLOBAL, frame::GLOBAL_INT, frame::GLOBAL_RELATIVE_ALT, frame::GLOBAL_RELATIVE_ALT_INT]
        } else {
            [frame::MISSION, frame::GLOBAL, frame::GLOBAL_RELATIVE_ALT, frame::GLOBAL_RELATIVE_ALT_INT]
        };
        let located = item::carries_location(command);
        let (x, y): (f64, f64) = if located { (lat, lon) } else { (0.0, 0.0) };
        for fr in frames {
            let relative = matches!(fr, frame::GLOBAL_RELATIVE_ALT | frame::GLOBAL_RELATIVE_ALT_INT);
            let z = if relative && has_altitude { z_global - home_m } else { z_global };
            for int in [false, true] {
                let scale = if int && located { 1e7 } else { 1.0 };
                let mut it = item(2, command, fr, params, (x * scale).round(), (y * scale).round(), z);
                if !int {
                    (it.x, it.y) = (x, y);
                }
                it.int = int;
                let (a, b) = round_trip(it);
                let name = format!("cmd {command} frame {fr} int {int}");
                assert_eq!((a.command as u16, b.command as u16), (command, command), "{name}");
                let twin = non_int_twin(fr);
                assert_eq!((a.frame as u8, b.frame as u8), (twin, twin), "{name}");
                let sent = params.into_iter().chain([z]);
                for (got, want) in [a.param1, a.param2, a.param3, a.param4, a.z].into_iter().zip(sent) {
                    assert!(got == want || got.is_nan() && want.is_nan(), "{name}: {got} != {want}");
                }
                let float_params = [b.param1, b.param2, b.param3, b.param4, b.z].map(f32::to_bits);
                assert_eq!(float_params, [a.param1, a.param2, a.param3, a.param4, a.z].map(f32::to_bits), "{name}");
                let int_xy = ((x * 1e7).round() as i32, (y * 1e7).round() as i32);
                assert_eq!((a.x, a.y), if located { int_xy } else { (0, 0) }, "{name}");
                let close = (f64::from(b.x) - x).abs() < 1e-5 && (f64::from(b.y) - y).abs() < 1e-5;
                assert!(close, "{name}: {} {}", b.x, b.y);
            }
        }
    }
}

fn acks(out: &[Effect]) -> Vec<MavMissionResult> {
    out.iter()
        .filter_map(|e| match e {
            Effect::Reply { msg: MavMessage::MISSION_ACK(a), .. } => Some(a.mavtype),
            _ => None,
        })
        .collect()
}

struct Fixture {
    t: VehicleTelemetry,
    params: ParamTable,
    mission: Mission,
}

impl Fixture {
    fn new() -> Self {
        Fixture {
            t: VehicleTelemetry::level_at(5000.0, 40.0, Home::default()),
            params: ParamTable::with_defaults(),
            mission: Mission::default(),
        }
    }
    fn view(&self) -> VehicleView<'_> {
        VehicleView { telemetry: &self.t, params: &self.params, mission: &self.mission }
    }
}

#[test]
fn ardupilot_upload_skips_home_and_submits_once() {
    let f = Fixture::new();
    let mut s = MissionService::new(Identity::ArdupilotPlane);
    let mut out = Vec::new();
    let now = Instant::now();
    s.on_count(KEY, &count(3), now, &mut out);
    assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST(r), .. } if r.seq == 0));
    for seq in 0..3 {
        out.clear();
        s.on_item(KEY, &wp(seq, 5000.0), &f.view(), now, &mut out);
    }
    let Some(Effect::Submit { op, command: VehicleCommand::SetMission(m), .. }) = out.pop() else {
        panic!("no submit: {out:?}");
    };
    assert_eq!(m.items.len(), 2);
    // A retransmitted last item while the vehicle decides is dropped.
    s.on_item(KEY, &wp(2, 5000.0), &f.view(), now, &mut out);
    assert!(out.is_empty());
    s.on_outcome(KEY, op, MavResult::MAV_RESULT_ACCEPTED, now, &mut out);
    assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_ACCEPTED]);
    // After the end, the same last item gets the same answer.
    out.clear();
    s.on_item(KEY, &wp(2, 5000.0), &f.view(), now, &mut out);
    assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_ACCEPTED]);
}

#[test]
fn refusals_carry_the_matching_code() {
    let f = Fixture::new();
    let now = Instant::now();
    let cases: [(RawMissionItem, MavMissionResult); 5] = [
        (wp(1, 35_000.0), MavMissionResult::MAV_MISSION_INVALID_PARAM7),
        (item(1, 31, 0, [0.0; 4], 47.4, 8.5, 0.0), MavMissionResult::MAV_MISSION_UNSUPPORTED),
        (item(1, 16, 1, [0.0; 4], 47.4, 8.5, 0.0), MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME),
        (item(1, 16, 0, [0.0; 4], f64::NAN, 8.5, 5000.0), MavMissionResult::MAV_MISSION_INVALID_PARAM5_X),
        (wp(2, 5000.0), MavMissionResult::MAV_MISSION_INVALID_SEQUENCE),
    ];
    for (bad, code) in cases {
        let mut s = MissionService::new(Identity::Generic);
        let mut out = Vec::new();
        s.on_count(KEY, &count(3), now, &mut out);
        assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST_INT(_), .. }));
        s.on_item(KEY, &wp(0, 5000.0), &f.view(), now, &mut out);
        out.clear();
        s.on_item(KEY, &bad, &f.view(), now, &mut out);
        if !acks(&out).is_empty() {
            assert_eq!(acks(&out), [code], "{bad:?}");
        } else {
            // Errors found by validation come at the end of the upload.
            out.clear();
            s.on_item(KEY, &wp(2, 5000.0), &f.view(), now, &mut out);
            assert_eq!(acks(&out), [code], "{bad:?}");
        }
        assert!(
            matches!(out[0], Effect::Text { to: Some(to), .. } if to == KEY.0),
            "a STATUSTEXT to the requester names the item first"
        );
        assert!(s.uploads.is_empty());
    }
    let mut s = MissionService::new(Identity::Generic);
    let mut out = Vec::new();
    s.on_count(KEY, &count(1001), now, &mut out);
    assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_NO_SPACE]);
    let other = MISSION_COUNT_DATA { mission_type: MavMissionType::MAV_MISSION_TYPE_ALL, ..count(2) };
    out.clear();
    s.on_count(KEY, &other, now, &mut out);
    assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_UNSUPPORTED]);
}

#[test]
fn fence_upload_has_no_home_item_and_comes_back_as_sent() {
    let f = Fixture::new();
    let mut s = MissionService::new(Identity::ArdupilotPlane);
    let mut out = Vec::new();
    let now = Instant::now();
    let fence = MavMissionType::MAV_MISSION_TYPE_FENCE;
    s.on_count(KEY, &MISSION_COUNT_DATA { mission_type: fence, ..count(3) }, now, &mut out);
    assert!(
        matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST(r), .. } if r.seq == 0 && r.mission_type == fence)
    );
    let corners = [(47.40, 8.54), (47.40, 8.56), (47.39, 8.55)];
    for (seq, (lat, lon)) in corners.into_iter().enumerate() {
        out.clear();
        let mut it = item(
            seq as u16,
            cmd::NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            frame::GLOBAL_INT,
            [3.0, 0.0, 0.0, 0.0],
            lat * 1e7,
            lon * 1e7,
            0.0,
        );
        it.int = true;
        it.mission_type = 1;
        s.on_item(KEY, &it, &f.view(), now, &mut out);
    }
    let Some(Effect::Submit { op, command: VehicleCommand::SetFence(zones), .. }) = out.pop() else { panic!("{out:?}") };
    assert_eq!(zones.zones.len(), 1);
    s.on_outcome(KEY, op, MavResult::MAV_RESULT_ACCEPTED, now, &mut out);
    assert!(matches!(out.last(), Some(Effect::Reply { msg: MavMessage::MISSION_ACK(a), .. })
        if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED && a.mission_type == fence));
    out.clear();
    s.on_request(KEY, 2, fence, true, &f.view(), &mut out);
    let Effect::Reply { msg: MavMessage::MISSION_ITEM_INT(back), .. } = &out[0] else { panic!("{out:?}") };
    assert_eq!((back.x, back.y, back.frame, back.param1), (473_900_000, 85_500_000, MavFrame::MAV_FRAME_GLOBAL, 3.0));
    assert_eq!((back.command, back.mission_type), (MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, fence));
    out.clear();
    s.on_request(KEY, 0, MavMissionType::MAV_MISSION_TYPE_RALLY, true, &f.view(), &mut out);
    assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_INVALID_SEQUENCE], "no rally points");
}

#[test]
fn silent_peer_is_re_requested_then_cancelled() {
    let mut s = MissionService::new(Identity::Generic);
    let mut out = Vec::new();
    let t0 = Instant::now();
    s.on_count(KEY, &count(2), t0, &mut out);
    out.clear();
    for k in 1..=u32::from(MAX_RETRIES) {
        s.poll(t0 + ITEM_TIMEOUT * k, &mut out);
    }
    assert_eq!(out.len(), usize::from(MAX_RETRIES));
    out.clear();
    s.poll(t0 + ITEM_TIMEOUT * (u32::from(MAX_RETRIES) + 1), &mut out);
    assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_OPERATION_CANCELLED]);
    assert!(s.uploads.is_empty());
}

#[test]
fn download_starts_with_home_under_ardupilot() {
    let mut f = Fixture::new();
    f.mission.items.push(MissionCommand::SetMorph { xi: 1.0 });
    let mut s = MissionService::new(Identity::ArdupilotPlane);
    let mut out = Vec::new();
    s.on_request_list(KEY, MavMissionType::MAV_MISSION_TYPE_MISSION, &f.view(), &mut out);
    assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_COUNT(c), .. } if c.count == 2));
    out.clear();
    s.on_request(KEY, 0, MavMissionType::MAV_MISSION_TYPE_MISSION, true, &f.view(), &mut out);
    let Effect::Reply { msg: MavMessage::MISSION_ITEM_INT(home), .. } = &out[0] else { panic!("{out:?}") };
    assert_eq!((home.x, home.z), (473_977_420, 488.0));
    out.clear();
    s.on_request(KEY, 1, MavMissionType::MAV_MISSION_TYPE_MISSION, false, &f.view(), &mut out);
    let Effect::Reply { msg: MavMessage::MISSION_ITEM(m), .. } = &out[0] else { panic!("{out:?}") };
    assert_eq!((m.command, m.param1, m.current), (MavCmd::MAV_CMD_DO_SET_ACTUATOR, 1.0, 1));
    out.clear();
    s.on_request(KEY, 2, MavMissionType::MAV_MISSION_TYPE_MISSION, false, &f.view(), &mut out);
    assert_eq!(acks(&out), [MavMissionResult::MAV_MISSION_INVALID_SEQUENCE]);
}
#[test]
fn one_socket_under_many_system_ids_holds_one_upload_and_the_real_gcs_gets_in() {
    let mut s = MissionService::new(Identity::ArdupilotPlane);
    let mut out = Vec::new();
    let now = Instant::now();
    let attacker = SocketAddr::from(([127, 0, 0, 1], 40000));
    for sysid in 1..=2 * MAX_UPLOADS as u8 {
        s.on_count((attacker, sysid, 190), &count(3), now, &mut out);
    }
    assert_eq!(s.uploads.len(), 1, "each new one replaced the stalled one from the same address");
    out.clear();
    s.on_count(KEY, &count(3), now, &mut out);
    assert!(acks(&out).is_empty(), "{out:?}");
    assert!(matches!(&out[0], Effect::Reply { msg: MavMessage::MISSION_REQUEST(r), .. } if r.seq == 0));
}
