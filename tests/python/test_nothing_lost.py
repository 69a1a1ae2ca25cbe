"""Nothing lost: a clean stop (SIGINT, SIGTERM) closes the tlog and writes the run
summary; a killed run (SIGKILL) leaves a tlog that mavutil reads up to its last
complete frame."""

import json
import signal
import time

import pytest
from pymavlink import mavutil

from conftest import Server

mav = mavutil.mavlink


def read_tlog(path):
    """Every message mavutil reads from the tlog, by type; raises if mavutil does."""
    log = mavutil.mavlink_connection(str(path))
    seen = {}
    while True:
        msg = log.recv_match()
        if msg is None:
            return seen
        seen[msg.get_type()] = seen.get(msg.get_type(), 0) + 1


def fly_a_little(server):
    m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
    assert m.wait_heartbeat(timeout=10) is not None, server.log()
    for alt in (5010, 5020, 5030):
        m.mav.command_long_send(1, 1, mav.MAV_CMD_DO_CHANGE_ALTITUDE, 0, alt, mav.MAV_FRAME_GLOBAL, 0, 0, 0, 0, 0)
        assert m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3) is not None
    # Past the tlog's one-second flush.
    time.sleep(2.5)
    return m


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_clean_stop_writes_the_summary_and_a_whole_tlog(morphsim_bin, tmp_path, sig):
    tlog = tmp_path / "run.tlog"
    summary_path = tmp_path / "out" / "summary.json"
    summary_path.parent.mkdir()
    server = Server(morphsim_bin, ["--tlog", str(tlog), "--summary", str(summary_path)], tmp_path)
    try:
        fly_a_little(server)
        server.proc.send_signal(sig)
        assert server.proc.wait(timeout=10) == 0, server.log()
    finally:
        server.stop()
    s = json.loads(summary_path.read_text())
    assert s["commands_received"] == 3 and s["commands_acked"] == 3, s
    assert s["wall_s"] > 2.0 and s["sim_s"] > 2.0, s
    assert s["frames_bad"] == 0 and s["signing"] is False and s["controller_fallbacks"] == 0, s
    # No temporary file left beside it: the summary was renamed into place.
    assert [p.name for p in summary_path.parent.iterdir()] == ["summary.json"]
    seen = read_tlog(tlog)
    assert seen.get("COMMAND_LONG") == 3 and seen.get("COMMAND_ACK") == 3, seen


def test_sigkill_leaves_a_tlog_mavutil_reads(morphsim_bin, tmp_path):
    tlog = tmp_path / "killed.tlog"
    server = Server(morphsim_bin, ["--tlog", str(tlog)], tmp_path)
    try:
        fly_a_little(server)
        server.proc.kill()
        assert server.proc.wait(timeout=10) == -signal.SIGKILL
    finally:
        server.stop()
    size = tlog.stat().st_size
    assert size > 0
    seen = read_tlog(tlog)
    assert sum(seen.values()) > 10 and seen.get("HEARTBEAT", 0) >= 1, seen
    # Cut the file in the middle of its last record, as a kill during a write would:
    # mavutil still reads every whole frame before it.
    whole = sum(seen.values())
    with open(tlog, "r+b") as f:
        f.truncate(size - 5)
    cut = read_tlog(tlog)
    assert whole - 1 <= sum(cut.values()) <= whole, (whole, cut)
    assert not (tmp_path / "killed.summary.json").exists(), "no summary from a killed run"
