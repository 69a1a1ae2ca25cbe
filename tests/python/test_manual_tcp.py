"""Manual flying and TCP, with real clients.

- RC_CHANNELS_OVERRIDE and MANUAL_CONTROL in FBWA bank the aircraft to the angle the
  roll stick asks for, judged on ATTITUDE over simulated time.
- MAVProxy over `tcp:` connects, loads the parameters and changes mode.
- Two pymavlink `tcp:` clients at once, each its own peer.
The server's TCP port is ephemeral (`--tcp 127.0.0.1:0`), learnt from its log line.
"""

import math
import sys
import time
from pathlib import Path

from pymavlink import mavutil

from test_mavproxy import Console
from test_pymavlink import ack_for, command, connect, set_mode, statustexts
from test_sysid_mygcs import set_param

mav = mavutil.mavlink

SPEEDUP = "5"
# ROLL_LIMIT_DEG for the test: inside the 14 deg the stall margin leaves the short
# wing at the start's 40 m/s, so full right stick asks for exactly this bank.
ROLL_LIMIT_DEG = 10.0
# Tolerance on the bank held, deg (the roll loop settles in about a second).
BANK_TOLERANCE_DEG = 1.0
# ArduPilot's RCn_MIN/TRIM/MAX and ArduPlane's dead zone, us.
PULSE_MIN, PULSE_TRIM, PULSE_MAX, DEAD_ZONE = 1100, 1500, 1900, 30


def pitch_pulse(theta_deg, limit_deg=20.0):
    """The pitch-channel pulse for a nose-up FBWA pitch of theta_deg (PTCH_LIM_MAX_DEG 20)."""
    stick = max(0.0, min(1.0, theta_deg / limit_deg))
    high = PULSE_TRIM + DEAD_ZONE
    return round(high + stick * (PULSE_MAX - high))


def throttle_pulse(fraction):
    low = PULSE_MIN + DEAD_ZONE
    return round(low + fraction * (PULSE_MAX - low))


def trim(m):
    """The pitch (deg) and throttle (0..1) the start trim flies at."""
    a = m.recv_match(type="ATTITUDE", blocking=True, timeout=3)
    hud = m.recv_match(type="VFR_HUD", blocking=True, timeout=3)
    assert a is not None and hud is not None
    return math.degrees(a.pitch), hud.throttle / 100.0


def hold_and_measure(m, send, settle_s, measure_s):
    """Sends the sticks (send()) at 20 Hz of wall time; returns the ATTITUDE rolls,
    deg, of the last measure_s of simulated time after settle_s."""
    rolls, start = [], None
    deadline = time.time() + 60
    while time.time() < deadline:
        send()
        a = m.recv_match(type="ATTITUDE", blocking=True, timeout=0.05)
        if a is None:
            continue
        t = a.time_boot_ms / 1000.0
        start = t if start is None else start
        if t - start > settle_s:
            rolls.append(math.degrees(a.roll))
        if t - start > settle_s + measure_s:
            return rolls
    raise AssertionError("flight too slow")


def fly_fbwa(server, send_sticks):
    m = connect(server)
    set_param(m, "ROLL_LIMIT_DEG", ROLL_LIMIT_DEG)
    pitch_deg, throttle = trim(m)
    # Without RC input FBWA is accepted in flight, as ArduPlane accepts it.
    command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5)
    a = ack_for(m, mav.MAV_CMD_DO_SET_MODE)
    assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED, a
    send = lambda: send_sticks(m, pitch_deg, throttle)
    send()
    time.sleep(0.1)
    set_mode(m, "FBWA")
    rolls = hold_and_measure(m, send, settle_s=6.0, measure_s=4.0)
    worst = max(abs(r - ROLL_LIMIT_DEG) for r in rolls)
    print(f"bank {min(rolls):.2f}..{max(rolls):.2f} deg, asked {ROLL_LIMIT_DEG}, worst error {worst:.2f} deg")
    assert worst < BANK_TOLERANCE_DEG, rolls
    return m


def test_rc_override_in_fbwa_banks_to_the_commanded_angle(start_server):
    server = start_server("--speedup", SPEEDUP)

    def sticks(m, pitch_deg, throttle):
        m.mav.rc_channels_override_send(
            1, 1, PULSE_MAX, pitch_pulse(pitch_deg), throttle_pulse(throttle), PULSE_TRIM, 0, 0, 0, 0
        )

    m = fly_fbwa(server, sticks)
    rc = m.recv_match(type="RC_CHANNELS", blocking=True, timeout=3)
    assert rc is not None and rc.chan1_raw == PULSE_MAX and rc.chancount == 8, rc
    servo = m.recv_match(type="SERVO_OUTPUT_RAW", blocking=True, timeout=3)
    # Servo 1 is the aileron: once the bank is held it is near neutral (the roll loop
    # has stopped the roll; a bank command would read 1500 + 500 x 30/75 here).
    assert servo is not None and abs(servo.servo1_raw - 1500) < 100, servo.servo1_raw
    # An out-of-range value is not taken, and said once.
    for _ in range(3):
        m.mav.rc_channels_override_send(1, 1, 3000, 65535, 65535, 65535, 0, 0, 0, 0)
    texts = statustexts(m, 1.5)
    assert sum("RC override ignored: ch1 3000" in t for t in texts) == 1, texts


def test_manual_control_in_fbwa_banks_to_the_commanded_angle(start_server):
    server = start_server("--speedup", SPEEDUP)

    def sticks(m, pitch_deg, throttle):
        # ArduPlane's axes: x forward (nose down) -1000..1000, y roll, z throttle 0..1000.
        pulse = pitch_pulse(pitch_deg)
        x = -round((pulse - PULSE_MIN) / (PULSE_MAX - PULSE_MIN) * 2000 - 1000)
        z = round((throttle_pulse(throttle) - PULSE_MIN) / (PULSE_MAX - PULSE_MIN) * 1000)
        m.mav.manual_control_send(1, x, 1000, z, 0, 0)

    fly_fbwa(server, sticks)


def test_mavproxy_over_tcp_connects_loads_params_changes_mode(start_server, tmp_path):
    server = start_server()
    mavproxy = Path(sys.executable).parent / "mavproxy.py"
    console = Console(
        [sys.executable, str(mavproxy), f"--master=tcp:127.0.0.1:{server.tcp_port()}", "--nowait"],
        cwd=tmp_path,
    )
    try:
        assert console.wait_for("online system 1", 20), console.output
        assert console.wait_for(r"Received \d+ parameters", 30), console.output
        console.send("mode LOITER")
        assert console.wait_for("Got COMMAND_ACK: DO_SET_MODE: ACCEPTED", 10), console.output
        assert console.wait_for("LOITER>", 10), console.output
    finally:
        console.close()
    assert "TCP client connected" in server.log()


def test_two_pymavlink_tcp_clients_are_each_their_own_peer(start_server):
    server = start_server()
    url = f"tcp:127.0.0.1:{server.tcp_port()}"
    a = mavutil.mavlink_connection(url, source_system=255, source_component=190)
    b = mavutil.mavlink_connection(url, source_system=254, source_component=190)
    try:
        for m in (a, b):
            assert m.wait_heartbeat(timeout=10) is not None, server.log()
        # Streams are per peer: a asks ATTITUDE off; b keeps its 10 Hz.
        command(a, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_ATTITUDE, -1)
        ack = ack_for(a, mav.MAV_CMD_SET_MESSAGE_INTERVAL)
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
        time.sleep(0.5)
        for m in (a, b):
            while m.recv_match(blocking=False) is not None:
                pass
        t0, counts = time.time(), {"a": 0, "b": 0}
        while time.time() - t0 < 2.0:
            for name, m in (("a", a), ("b", b)):
                if m.recv_match(type="ATTITUDE", blocking=True, timeout=0.02) is not None:
                    counts[name] += 1
        assert counts["a"] == 0 and counts["b"] >= 10, counts
        # A command from one is answered to it; the mode change shows on both.
        set_mode(b, "LOITER")
        deadline = time.time() + 3
        while time.time() < deadline and a.flightmode != "LOITER":
            a.wait_heartbeat(timeout=1)
        assert a.flightmode == "LOITER"
    finally:
        a.close()
        b.close()
    deadline = time.time() + 5
    while time.time() < deadline and server.log().count("TCP client disconnected") < 2:
        time.sleep(0.1)
    assert server.log().count("TCP client disconnected") == 2, server.log()
