"""Stream rates are per simulated second, as in ArduPilot SITL: a tlog recorded at a
speed-up holds the default rates and the rates a ground station asked for in
simulated time, and the heartbeat still goes out at least once a wall second."""

import time

import pytest
from pymavlink import mavutil

SPEEDUP = 20
WALL_S = 3.0


def read_tlog(path):
    log = mavutil.mavlink_connection(str(path))
    out = []
    while True:
        msg = log.recv_match()
        if msg is None:
            return out
        out.append(msg)


def rate_per_sim_s(msgs, kind, after_ms=-1):
    boot_ms = [m.time_boot_ms for m in msgs if m.get_type() == kind and m.time_boot_ms > after_ms]
    assert len(boot_ms) >= 10, f"{kind}: {len(boot_ms)} messages"
    span_s = (boot_ms[-1] - boot_ms[0]) / 1000.0
    assert span_s > 0, kind
    return (len(boot_ms) - 1) / span_s, span_s


def test_tlog_at_a_speedup_holds_the_rates_per_simulated_second(start_server, tmp_path):
    tlog = tmp_path / "fast.tlog"
    server = start_server("--speedup", str(SPEEDUP), "--tlog", str(tlog))
    # A ground station asks for GLOBAL_POSITION_INT at 2 Hz (ArduPlane's default: 5).
    gcs = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
    assert gcs.wait_heartbeat(timeout=10) is not None, server.log()
    gcs.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 33, 500_000, 0, 0, 0, 0, 0)
    ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    asked_ms = gcs.recv_match(type="ATTITUDE", blocking=True, timeout=3).time_boot_ms
    time.sleep(WALL_S)
    gcs.close()
    assert server.stop() == 0
    msgs = [m for m in read_tlog(tlog) if m.get_srcSystem() == 1]
    # ATTITUDE at ArduPlane's default 10 Hz throughout; GLOBAL_POSITION_INT at the 2 Hz
    # asked for, from a simulated second after the request.
    for kind, hz, after_ms in (("ATTITUDE", 10.0, -1), ("GLOBAL_POSITION_INT", 2.0, asked_ms + 1000)):
        rate, span_s = rate_per_sim_s(msgs, kind, after_ms)
        assert abs(rate - hz) <= 0.2 * hz, f"{kind}: {rate:.2f} Hz over {span_s:.1f} simulated s, want {hz}"
    # The heartbeat: never more than a wall second apart (tlog stamps are wall time).
    beats = [m._timestamp for m in msgs if m.get_type() == "HEARTBEAT"]
    assert len(beats) >= WALL_S - 1
    gaps = [b - a for a, b in zip(beats, beats[1:])]
    assert max(gaps) <= 1.2, f"longest heartbeat gap {max(gaps):.2f} wall s"


@pytest.mark.parametrize("speedup", [5, 20])
def test_rates_up_to_50_hz_hold_per_simulated_second_at_a_speedup(start_server, speedup):
    """Each message asked for by SET_MESSAGE_INTERVAL comes at its rate per simulated
    second within 2 %, 50 Hz included, at speed-ups up to 20 (a late wake-up sends
    what it owes)."""
    server = start_server("--speedup", str(speedup))
    gcs = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
    assert gcs.wait_heartbeat(timeout=10) is not None, server.log()
    asked = {"ATTITUDE": (30, 50.0), "LOCAL_POSITION_NED": (32, 20.0), "GLOBAL_POSITION_INT": (33, 10.0)}
    for msg_id, hz in asked.values():
        gcs.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / hz, 0, 0, 0, 0, 0)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
        assert ack is not None and ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED, ack
    # Counted over whole simulated seconds from one after the requests.
    start_ms = gcs.recv_match(type="ATTITUDE", blocking=True, timeout=3).time_boot_ms + 1000
    sim_s = 2.0 * speedup
    end_ms = start_ms + sim_s * 1000
    counts = dict.fromkeys(asked, 0)
    deadline = time.time() + 2 * sim_s / speedup + 10
    while time.time() < deadline:
        m = gcs.recv_match(type=list(asked), blocking=True, timeout=1)
        if m is None:
            continue
        if m.time_boot_ms >= end_ms and m.get_type() == "ATTITUDE":
            break
        if start_ms <= m.time_boot_ms < end_ms:
            counts[m.get_type()] += 1
    gcs.close()
    for kind, (_, hz) in asked.items():
        rate = counts[kind] / sim_s
        assert abs(rate - hz) <= 0.02 * hz, f"{kind} at x{speedup}: {rate:.2f} per simulated s, asked {hz}"
