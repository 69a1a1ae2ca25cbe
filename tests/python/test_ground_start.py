"""A ground start under the ArduPlane identity, driven by pymavlink as a SITL
script would: on the runway at --home, disarmed in MANUAL; arm; NAV_TAKEOFF as a
command fails as on ArduPlane; TAKEOFF mode climbs to TKOFF_ALT; no disarm in the air."""
import subprocess
import time

from pymavlink import mavutil

from test_pymavlink import ack_for, command, connect, set_mode

mav = mavutil.mavlink
HOME = "-35.363261,149.165230,584,353"


def wait_for(m, msg_type, pred, timeout):
    deadline = time.time() + timeout
    while time.time() < deadline:
        msg = m.recv_match(type=msg_type, blocking=True, timeout=0.5)
        if msg is not None and pred(msg):
            return msg
    return None


def test_ground_start_arm_takeoff_mode_climbs(start_server):
    server = start_server("--start", "ground", "--home", HOME, "--speedup", "10")
    m = connect(server)
    hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == m.target_system, 5)
    assert (hb.custom_mode, hb.base_mode, hb.system_status) == (0, 81, mav.MAV_STATE_STANDBY), hb
    pos = wait_for(m, "GLOBAL_POSITION_INT", lambda p: True, 5)
    assert abs(pos.lat / 1e7 + 35.363261) < 1e-6 and abs(pos.alt / 1e3 - 584.0) < 0.5 and abs(pos.relative_alt) < 500
    assert abs(pos.hdg / 100.0 - 353.0) < 0.5

    command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, float("nan"), 0, 0, 50)
    a = ack_for(m, mav.MAV_CMD_NAV_TAKEOFF)
    assert a is not None and a.result == mav.MAV_RESULT_FAILED, "ArduPlane takes off by mode only"

    command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    a = ack_for(m, mav.MAV_CMD_COMPONENT_ARM_DISARM)
    assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED
    # ArduPlane armed on the runway: STANDBY until it flies (vehicle_system_status).
    hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == m.target_system and h.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, 5)
    assert hb.system_status == mav.MAV_STATE_STANDBY, hb
    set_mode(m, "TAKEOFF")
    climbed = wait_for(m, "GLOBAL_POSITION_INT", lambda p: p.relative_alt > 40_000, 30)
    assert climbed is not None, server.log()
    hb = wait_for(m, "HEARTBEAT", lambda h: h.get_srcSystem() == m.target_system, 5)
    assert hb.custom_mode == 13 and hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mav.MAV_STATE_ACTIVE, hb

    command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0)
    a = ack_for(m, mav.MAV_CMD_COMPONENT_ARM_DISARM)
    assert a is not None and a.result == mav.MAV_RESULT_FAILED, "no disarm in the air"


def test_home_out_of_range_exits_2(morphsim_bin):
    for home in ["91,0,0,0", "0,181,0,0", "1,2,3"]:
        run = subprocess.run([str(morphsim_bin), "serve", "--tcp", "127.0.0.1:0", "--home", home], capture_output=True, timeout=20)
        assert run.returncode == 2, (home, run.stderr)
