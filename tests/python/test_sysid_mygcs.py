"""SYSID_MYGCS: only the named ground station's heartbeats keep the ground-link
failsafe quiet (ArduPilot's rule), 255 by default as ArduPlane 4.5's."""

import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mav

from test_pymavlink import connect

OTHER_GCS_SYSID = 200


def set_param(m, name, value):
    m.mav.param_set_send(1, 1, name.encode(), value, mav.MAV_PARAM_TYPE_REAL32)
    deadline = time.time() + 3
    while time.time() < deadline:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if p is not None and p.param_id == name:
            assert p.param_value == value
            return
    raise AssertionError(f"no PARAM_VALUE for {name}")


def gcs_heartbeat(link):
    link.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def heartbeats_from(sender, listener, seconds):
    """Ground-station heartbeats from `sender` five times a second; returns the
    STATUSTEXTs `listener` sees meanwhile."""
    texts = []
    end = time.time() + seconds
    while time.time() < end:
        gcs_heartbeat(sender)
        msg = listener.recv_match(type="STATUSTEXT", blocking=True, timeout=0.2)
        if msg is not None:
            texts.append(msg.text)
    return texts


def other_gcs(server):
    return mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{server.listen_port}", source_system=OTHER_GCS_SYSID, source_component=190
    )


def test_only_the_named_gcs_keeps_the_failsafe_quiet(server):
    m = connect(server)
    set_param(m, "FS_GCS_ENABL", 1)
    set_param(m, "FS_LONG_TIMEOUT", 1)
    set_param(m, "SYSID_MYGCS", 255)
    gcs_heartbeat(m)
    other = other_gcs(server)
    # Silence from 255 for the timeout plus the 1 s check: 200's heartbeats do not count.
    texts = heartbeats_from(other, m, 4)
    assert any("GCS link lost" in t for t in texts), (texts, server.log())
    texts = heartbeats_from(m, m, 2)
    assert any("GCS link regained" in t for t in texts), texts


def test_by_default_only_255_keeps_the_failsafe_quiet(server):
    m = connect(server)
    set_param(m, "FS_GCS_ENABL", 1)
    set_param(m, "FS_LONG_TIMEOUT", 1)
    gcs_heartbeat(m)
    texts = heartbeats_from(other_gcs(server), m, 4)
    assert any("GCS link lost" in t for t in texts), (texts, server.log())
