"""RAW_IMU, SCALED_IMU and ATTITUDE's rates read by pymavlink as a ground station
reads them: ArduPilot's units (mG, mrad/s), agreeing with each other and with the
attitude the aircraft flies."""

import math
import time

from pymavlink import mavutil

mav = mavutil.mavlink


def connect(server, timeout=10):
    m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
    assert m.wait_heartbeat(timeout=timeout) is not None, "no heartbeat:\n" + server.log()
    return m


def test_the_imu_reads_one_g_in_level_flight_in_ardupilots_units(start_server):
    server = start_server("--speedup", "5")
    m = connect(server)
    # SCALED_IMU is on request, as ArduPilot's; RAW_IMU streams by default.
    m.mav.command_long_send(
        m.target_system, m.target_component, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0, mav.MAVLINK_MSG_ID_SCALED_IMU, 200000, 0, 0, 0, 0, 0
    )
    seen = {}
    deadline = time.time() + 10
    while time.time() < deadline and not {"RAW_IMU", "SCALED_IMU", "ATTITUDE"} <= seen.keys():
        msg = m.recv_match(type=["RAW_IMU", "SCALED_IMU", "ATTITUDE"], blocking=True, timeout=0.5)
        if msg is not None:
            seen[msg.get_type()] = msg
    assert {"RAW_IMU", "SCALED_IMU", "ATTITUDE"} <= seen.keys(), f"{seen.keys()}:\n{server.log()}"
    raw, scaled, att = seen["RAW_IMU"], seen["SCALED_IMU"], seen["ATTITUDE"]
    # Holding the paper's trim, straight and level: 1 g up the aircraft's vertical,
    # split between x and z by the pitch, and (almost) no rotation.
    g_mg = math.sqrt(raw.xacc**2 + raw.yacc**2 + raw.zacc**2)
    assert abs(g_mg - 1000) < 30, raw
    assert raw.zacc < -900 and abs(raw.yacc) < 20, raw
    pitch_from_accel = math.atan2(raw.xacc, -raw.zacc)
    assert abs(pitch_from_accel - att.pitch) < math.radians(2), (raw, att)
    assert max(abs(raw.xgyro), abs(raw.ygyro), abs(raw.zgyro)) < 20, raw
    assert abs(att.rollspeed) < 0.02 and abs(att.yawspeed) < 0.02, att
    # SCALED_IMU carries the same scaling (ArduPilot's are identical).
    assert abs(scaled.zacc - raw.zacc) < 30 and scaled.xmag == 0 and raw.xmag == 0, (scaled, raw)
