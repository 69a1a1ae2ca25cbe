"""ArduPlane's start-up on the runway under its identity: for `--prearm-wait` seconds
of simulation time the EKF reports no solution (EKF_STATUS_REPORT UNINITIALIZED, so
dronekit's `is_armable` is False), SYS_STATUS's pre-arm check is unhealthy and an arm
is FAILED with ArduPlane's text; then the solution comes and the same arm is ACCEPTED.
The fixtures pass `--prearm-wait 0`."""

import time

from pymavlink import mavutil

from test_pymavlink import connect

mav = mavutil.mavlink
PRED_POS_HORIZ_ABS = 512


def arm(m):
    m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    texts = []
    deadline = time.time() + 3
    while time.time() < deadline:
        msg = m.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg.command == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            return msg.result, texts
    raise AssertionError(f"no ARM ack: {texts}")


def test_arming_waits_for_the_ekf_as_on_arduplane_sitl(start_server):
    server = start_server("--start", "ground", "--prearm-wait", "6", "--speedup", "2")
    m = connect(server)
    ekf = m.recv_match(type="EKF_STATUS_REPORT", blocking=True, timeout=3)
    assert ekf is not None and ekf.flags == mav.EKF_UNINITIALIZED, ekf
    status = m.recv_match(type="SYS_STATUS", blocking=True, timeout=3)
    assert status.onboard_control_sensors_present & mav.MAV_SYS_STATUS_PREARM_CHECK
    assert not status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
    result, texts = arm(m)
    assert (result, texts) == (mav.MAV_RESULT_FAILED, ["Arm: AHRS: EKF3 still initialising"])
    deadline = time.time() + 10
    while True:
        ekf = m.recv_match(type="EKF_STATUS_REPORT", blocking=True, timeout=3)
        if ekf is not None and ekf.flags & PRED_POS_HORIZ_ABS:
            break
        assert time.time() < deadline, "the EKF never reported a solution"
    status = m.recv_match(type="SYS_STATUS", blocking=True, timeout=3)
    assert status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
    result, _ = arm(m)
    assert result == mav.MAV_RESULT_ACCEPTED
