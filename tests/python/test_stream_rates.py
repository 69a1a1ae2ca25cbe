"""Stream rates are per simulated second, as in ArduPilot SITL: a tlog recorded at a
speed-up holds the rates asked for in simulated time, and the heartbeat still goes
out at least once a wall second."""

import time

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


def rate_per_sim_s(msgs, kind):
    boot_ms = [m.time_boot_ms for m in msgs if m.get_type() == kind]
    assert len(boot_ms) >= 10, f"{kind}: {len(boot_ms)} messages"
    span_s = (boot_ms[-1] - boot_ms[0]) / 1000.0
    assert span_s > 0, kind
    return (len(boot_ms) - 1) / span_s, span_s


def test_tlog_at_a_speedup_holds_the_rates_per_simulated_second(start_server, tmp_path):
    tlog = tmp_path / "fast.tlog"
    server = start_server("--speedup", str(SPEEDUP), "--tlog", str(tlog))
    time.sleep(WALL_S)
    assert server.stop() == 0
    msgs = [m for m in read_tlog(tlog) if m.get_srcSystem() == 1]
    # ArduPlane's defaults here: ATTITUDE 10 Hz, GLOBAL_POSITION_INT 5 Hz.
    for kind, hz in (("ATTITUDE", 10.0), ("GLOBAL_POSITION_INT", 5.0)):
        rate, span_s = rate_per_sim_s(msgs, kind)
        assert abs(rate - hz) <= 0.2 * hz, f"{kind}: {rate:.2f} Hz over {span_s:.1f} simulated s, want {hz}"
    # The heartbeat: never more than a wall second apart (tlog stamps are wall time).
    beats = [m._timestamp for m in msgs if m.get_type() == "HEARTBEAT"]
    assert len(beats) >= WALL_S - 1
    gaps = [b - a for a, b in zip(beats, beats[1:])]
    assert max(gaps) <= 1.2, f"longest heartbeat gap {max(gaps):.2f} wall s"
