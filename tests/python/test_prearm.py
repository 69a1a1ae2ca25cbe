"""ArduPlane's start-up on the runway under its identity (`--prearm-wait`, whose
milestones follow ArduPlane SITL's, scaled to the wait): INITIALISING first, the boot
texts in ArduPilot's order, GPS_RAW_INT without a GPS until the fix, no HOME_POSITION
until home is set (and one again at arming), EKF_STATUS_REPORT converging, SYS_STATUS's
pre-arm check unhealthy and an arm FAILED with ArduPlane's texts; then the same arm is
ACCEPTED. Scripts that wait for ArduPlane's checks (dronekit's `is_armable`, MAVSDK's
health) see them false during the wait, then true, and arm. The fixtures pass
`--prearm-wait 0`."""

import asyncio
import time

from pymavlink import mavutil

from test_mavsdk import first_value, session
from test_pymavlink import connect

mav = mavutil.mavlink
PRED_POS_HORIZ_ABS = 512
WAIT_S = "10"
SPEEDUP = "2"
AHRS_TEXT = "Arm: AHRS: EKF3 still initialising"
GPS_TEXT = "Arm: GPS 1: Bad fix"
BOOT_TEXTS = [
    "Ground start",
    "ArduPilot Ready",
    "GPS 1: detected u-blox",
    "EKF3 IMU0 initialised",
    "EKF3 IMU0 tilt alignment complete",
    "EKF3 IMU0 MAG0 initial yaw alignment complete",
    "AHRS: EKF3 active",
    "EKF3 IMU0 origin set",
    "Field Elevation Set: 584m",
    "EKF3 IMU0 is using GPS",
]
HOME = "-35.363261,149.165230,584,353"


def start(start_server, *extra, speedup=SPEEDUP):
    return start_server("--start", "ground", "--home", HOME, "--prearm-wait", WAIT_S, "--speedup", speedup, *extra)


def arm(m):
    m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    texts = []
    deadline = time.time() + 3
    while time.time() < deadline:
        msg = m.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            if msg.text.startswith("Arm: "):
                assert msg.severity == mav.MAV_SEVERITY_CRITICAL, msg
            texts.append(msg.text)
        elif msg.command == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            return msg.result, texts
    raise AssertionError(f"no ARM ack: {texts}")


def get_home(m):
    m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_GET_HOME_POSITION, 0, 0, 0, 0, 0, 0, 0, 0)
    ack = m.recv_match(type="COMMAND_ACK", condition=f"COMMAND_ACK.command=={mav.MAV_CMD_GET_HOME_POSITION}", blocking=True, timeout=3)
    assert ack is not None, "no GET_HOME_POSITION ack"
    return ack.result


def test_arming_waits_for_the_ekf_as_on_arduplane_sitl(start_server, tmp_path):
    tlog = tmp_path / "startup.tlog"
    server = start(start_server, "--tlog", str(tlog))
    m = connect(server)
    ekf = m.recv_match(type="EKF_STATUS_REPORT", blocking=True, timeout=3)
    assert ekf is not None and ekf.flags == mav.EKF_UNINITIALIZED, ekf
    status = m.recv_match(type="SYS_STATUS", blocking=True, timeout=3)
    assert status.onboard_control_sensors_present & mav.MAV_SYS_STATUS_PREARM_CHECK
    assert not status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
    # No GPS detected yet: its bit is not present, as ArduPilot's.
    assert not status.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_GPS, status
    # ArduPilot's GET_HOME_POSITION fails while home is not set.
    assert get_home(m) == mav.MAV_RESULT_FAILED
    result, texts = arm(m)
    assert result == mav.MAV_RESULT_FAILED, texts
    # Every failing check, AP_Arming's order: the GPS one only before the fix.
    assert texts in ([AHRS_TEXT, GPS_TEXT], [AHRS_TEXT]), texts
    deadline = time.time() + 15
    while True:
        ekf = m.recv_match(type="EKF_STATUS_REPORT", blocking=True, timeout=3)
        if ekf is not None and ekf.flags & PRED_POS_HORIZ_ABS:
            break
        assert time.time() < deadline, "the EKF never reported a solution"
    status = m.recv_match(type="SYS_STATUS", blocking=True, timeout=3)
    assert status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
    gps = mav.MAV_SYS_STATUS_SENSOR_GPS
    assert status.onboard_control_sensors_present & status.onboard_control_sensors_health & gps, status
    m.recv_match(type="HOME_POSITION", blocking=True, timeout=5)
    assert get_home(m) == mav.MAV_RESULT_ACCEPTED
    result, _ = arm(m)
    assert result == mav.MAV_RESULT_ACCEPTED
    # ArduPlane sets home again at arming and sends it: within a second of the arm,
    # not at the next 0.5 Hz stream slot.
    armed_at = time.time()
    assert m.recv_match(type="HOME_POSITION", blocking=True, timeout=3) is not None
    assert time.time() - armed_at < 1.5
    m.close()
    server.stop()

    # The whole start-up as the first listener got it, in order.
    log = mavutil.mavlink_connection(str(tlog))
    beats, fixes, homes, ekf_flags, boot_texts = [], [], [], [], []
    while (msg := log.recv_match(type=["HEARTBEAT", "GPS_RAW_INT", "HOME_POSITION", "EKF_STATUS_REPORT", "STATUSTEXT"])) is not None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            beats.append((msg.custom_mode, msg.base_mode, msg.system_status))
        elif kind == "GPS_RAW_INT":
            fixes.append((msg.time_usec / 1e6, msg.fix_type))
        elif kind == "HOME_POSITION":
            homes.append(msg.time_usec / 1e6)
        elif kind == "EKF_STATUS_REPORT":
            if not ekf_flags or ekf_flags[-1] != msg.flags:
                ekf_flags.append(msg.flags)
        elif not msg.text.startswith("Arm: ") and msg.text != "Throttle armed":
            boot_texts.append(msg.text)
    assert beats[0] == (16, 17, mav.MAV_STATE_CALIBRATING), beats[:3]
    assert (0, 81, mav.MAV_STATE_STANDBY) in beats, beats
    # ArduPlane SITL's milestones (fix at 9.5 s, home at 10 s of its 20.5 s) scaled.
    scale = float(WAIT_S) / 20.5
    first_fix_s = next(t for t, fix in fixes if fix == mav.GPS_FIX_TYPE_3D_FIX)
    assert fixes[0][1] == mav.GPS_FIX_TYPE_NO_GPS and fixes[-1][1] == mav.GPS_FIX_TYPE_3D_FIX, fixes
    assert all(fix == mav.GPS_FIX_TYPE_NO_GPS for t, fix in fixes if t < first_fix_s), fixes
    assert 9.5 * scale <= first_fix_s < 9.5 * scale + 0.6, fixes
    assert homes and 10.0 * scale <= homes[0] < 10.0 * scale + 0.2, homes
    # The 1 Hz stream may miss the second of flags 0 (half a second at this wait).
    assert [f for f in ekf_flags if f != 0] == [1024, 167, 831], ekf_flags
    assert set(ekf_flags) <= {1024, 0, 167, 831}, ekf_flags
    assert boot_texts[: len(BOOT_TEXTS)] == BOOT_TEXTS, boot_texts


def test_dronekit_is_armable_false_during_the_wait_then_true_then_arms(start_server):
    from dronekit import connect as dk_connect

    # In real time: the client's connection must come well before the GPS fix.
    server = start(start_server, speedup="1")
    vehicle = dk_connect(f"udpin:127.0.0.1:{server.out_port}", wait_ready=["mode", "gps_0"], timeout=30, heartbeat_timeout=30)
    try:
        boot_ms, fixes = [], [vehicle.gps_0.fix_type]
        vehicle.add_message_listener("SYSTEM_TIME", lambda _v, _n, msg: boot_ms.append(msg.time_boot_ms))
        vehicle.add_message_listener("GPS_RAW_INT", lambda _v, _n, msg: fixes.append(msg.fix_type))
        assert not vehicle.is_armable, (vehicle.mode, vehicle.gps_0, vehicle.ekf_ok)
        falses = 0
        deadline = time.time() + 30
        while not vehicle.is_armable:
            falses += 1
            assert time.time() < deadline, "is_armable never True"
            time.sleep(0.1)
        assert falses > 10, falses
        # No GPS at first (ArduPlane's first 9.5 s), a 3D fix by the time it is armable.
        assert fixes[0] == 0 and fixes[-1] == 3, fixes
        # Not before ArduPlane's wait (the EKF's full solution) is over.
        assert boot_ms and boot_ms[-1] >= float(WAIT_S) * 1000 - 1100, boot_ms[-1:]
        vehicle.armed = True
        deadline = time.time() + 10
        while not vehicle.armed:
            assert time.time() < deadline, "dronekit never saw the vehicle armed"
            time.sleep(0.1)
    finally:
        vehicle.close()


def test_mavsdk_health_false_during_the_wait_then_true_then_arms(start_server):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    # In real time: MAVSDK's discovery must come well before home is set.
    server = start(start_server, speedup="1")

    async def main():
        mavsdk, system = await session(server)
        try:
            telemetry = TelemetryAsync(system)
            health = await first_value(telemetry.subscribe_health(), 10)
            assert not health.is_armable and not health.is_home_position_ok, health
            assert not await first_value(telemetry.subscribe_health_all_ok(), 10)
            assert await first_value(telemetry.subscribe_health_all_ok(), 30, bool)
            health = await first_value(telemetry.subscribe_health(), 10)
            assert health.is_armable and health.is_home_position_ok and health.is_global_position_ok, health
            await ActionAsync(system).arm()
            assert await first_value(telemetry.subscribe_armed(), 10, bool)
        finally:
            mavsdk.destroy()

    asyncio.run(main())


def landing_mission(m):
    """Home, NAV_TAKEOFF, a waypoint, DO_LAND_START, NAV_LAND at home (part c's shape)."""
    from test_missions import item_int

    lat, lon, alt = (float(v) for v in HOME.split(",")[:3])
    rel = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    return [
        item_int(m, 0, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL, lat=lat, lon=lon, alt=alt),
        item_int(m, 1, mav.MAV_CMD_NAV_TAKEOFF, rel, p1=12.0, lat=lat, lon=lon, alt=80.0),
        item_int(m, 2, mav.MAV_CMD_NAV_WAYPOINT, rel, lat=lat + 0.0135, lon=lon, alt=80.0),
        item_int(m, 3, mav.MAV_CMD_DO_LAND_START, rel, lat=lat + 0.0135, lon=lon, alt=80.0),
        item_int(m, 4, mav.MAV_CMD_NAV_LAND, rel, lat=lat, lon=lon, alt=0.0),
    ]


def prearm_healthy(m):
    status = m.recv_match(type="SYS_STATUS", blocking=True, timeout=3)
    assert status is not None and status.onboard_control_sensors_present & mav.MAV_SYS_STATUS_PREARM_CHECK
    return bool(status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK)


def test_a_landing_mission_without_rtl_autoland_fails_prearm_as_on_arduplane(start_server):
    """ArduPlane SITL (side-by-side part c): a DO_LAND_START uploaded while RTL_AUTOLAND
    is 0 gives "PreArm: DO_LAND_START set and RTL_AUTOLAND disable" (CRITICAL) at once,
    again every 30 s, and SYS_STATUS's pre-arm check unhealthy (MAVSDK's is_armable
    false) until RTL_AUTOLAND is set; then it arms."""
    from test_missions import upload

    speedup = 10.0
    server = start_server("--start", "ground", "--home", HOME, "--prearm-wait", "0", "--speedup", str(speedup))
    m = connect(server)
    assert prearm_healthy(m)
    result, _, _ = upload(m, landing_mission(m))
    assert result == mav.MAV_MISSION_ACCEPTED, result
    shown = []
    deadline = time.time() + 75 / speedup
    while time.time() < deadline:
        msg = m.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
        if msg is not None and msg.text.startswith("PreArm: "):
            assert msg.severity == mav.MAV_SEVERITY_CRITICAL, msg
            shown.append((m.messages["SYSTEM_TIME"].time_boot_ms / 1000.0, msg.text))
    # The reason's first 50 characters are ArduPlane's text (it cuts there; the rest
    # follows in a second chunk here).
    texts = [t for _, t in shown]
    assert texts and all(t == "PreArm: DO_LAND_START set and RTL_AUTOLAND disable" for t in texts), shown
    # At once, then every 30 s of simulation time: twice or three times in 75 s.
    assert len(texts) in (2, 3), shown
    assert 28.0 < shown[1][0] - shown[0][0] < 32.5, shown
    assert not prearm_healthy(m)
    result, texts = arm(m)
    assert result == mav.MAV_RESULT_FAILED and "Arm: DO_LAND_START set and RTL_AUTOLAND disabled" in texts, texts
    m.mav.param_set_send(m.target_system, m.target_component, b"RTL_AUTOLAND", 2.0, mav.MAV_PARAM_TYPE_INT8)
    deadline = time.time() + 5
    while not prearm_healthy(m):
        assert time.time() < deadline, "the pre-arm check never became healthy"
    result, texts = arm(m)
    assert result == mav.MAV_RESULT_ACCEPTED, texts
    m.close()
