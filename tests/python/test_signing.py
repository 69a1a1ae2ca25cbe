"""MAVLink 2 signing with pymavlink: `morphsim serve --signing-key FILE`.

A client with the key (pymavlink's `setup_signing`) commands the vehicle; clients
without it, or with a wrong key, change nothing (mode and parameter stay), and are
counted. The key file holds a passphrase, turned into the secret as MAVProxy's
signing module does (SHA-256 of the passphrase).
"""

import hashlib
import json
import subprocess
import time

from pymavlink import mavutil

from conftest import ROOT  # noqa: F401  (conftest must be imported for its fixtures' module)

mav = mavutil.mavlink
PASSPHRASE = "correct horse battery staple"


def secret(passphrase):
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def signed_client(server, key):
    """The `--out` side, signing with `key`: receives telemetry, replies to the server."""
    m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
    hb = m.wait_heartbeat(timeout=10)
    assert hb is not None, "no heartbeat:\n" + server.log()
    # After the first MAVLink 2 frame: hearing it makes pymavlink switch to MAVLink 2
    # with a new MAVLink object, which would drop signing set up before.
    assert m.mavlink20()
    m.setup_signing(key, sign_outgoing=True)
    return m


def intruder(server, key=None, sysid=250):
    """A sender on its own socket straight to the server's listen port, unsigned or
    signed with a (wrong) key."""
    m = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{server.listen_port}", source_system=sysid, source_component=190
    )
    assert m.mavlink20(), "the process talks MAVLink 2 once it has heard it"
    if key is not None:
        m.setup_signing(key, sign_outgoing=True)
    return m


def attempt_changes(m):
    """Everything that would change the vehicle: mode, a parameter, the mission, a setpoint."""
    m.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15, 0, 0, 0, 0, 0)
    m.mav.param_set_send(1, 1, b"MORPH_XI", 0.75, mav.MAV_PARAM_TYPE_REAL32)
    m.mav.command_long_send(1, 1, mav.MAV_CMD_DO_CHANGE_ALTITUDE, 0, 5200, mav.MAV_FRAME_GLOBAL, 0, 0, 0, 0, 0)
    m.mav.mission_clear_all_send(1, 1)
    m.mav.param_request_read_send(1, 1, b"MORPH_XI", -1)


def param(m, name, timeout=3):
    deadline = time.time() + timeout
    m.mav.param_request_read_send(m.target_system, m.target_component, name.encode(), -1)
    while time.time() < deadline:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.3)
        if p is not None and p.param_id == name:
            return p.param_value
    raise AssertionError(f"no PARAM_VALUE {name}")


def messages(m, within, types):
    seen = []
    deadline = time.time() + within
    while time.time() < deadline:
        msg = m.recv_match(type=types, blocking=True, timeout=0.2)
        if msg is not None:
            seen.append(msg)
    return seen


def test_only_the_key_holder_changes_anything(start_server, tmp_path):
    key_file = tmp_path / "signing.key"
    key_file.write_text(PASSPHRASE + "\n")
    tlog = tmp_path / "signed.tlog"
    server = start_server("--signing-key", str(key_file), "--tlog", str(tlog))
    owner = signed_client(server, secret(PASSPHRASE))
    assert owner.flightmode == "CRUISE"
    xi_before = param(owner, "MORPH_XI")

    unsigned = intruder(server, sysid=250)
    wrong = intruder(server, key=secret("Tr0ub4dor&3"), sysid=251)
    for _ in range(3):
        attempt_changes(unsigned)
        attempt_changes(wrong)
    # Nothing answers them, nothing changes, the operator is told.
    for m in (unsigned, wrong):
        assert m.recv_match(blocking=True, timeout=1.0) is None, "an intruder got an answer"
    seen = messages(owner, 2.5, ["HEARTBEAT", "STATUSTEXT", "NAMED_VALUE_FLOAT", "COMMAND_ACK"])
    assert all(h.custom_mode == 7 for h in seen if h.get_type() == "HEARTBEAT"), "mode changed"
    assert not [a for a in seen if a.get_type() == "COMMAND_ACK"]
    texts = [s.text for s in seen if s.get_type() == "STATUSTEXT"]
    assert any(t.startswith("Signing: 30 frames ignored") for t in texts), texts
    rejects = [v.value for v in seen if v.get_type() == "NAMED_VALUE_FLOAT" and v.name == "SIG_REJ"]
    assert rejects and rejects[-1] == 30.0, rejects
    assert param(owner, "MORPH_XI") == xi_before

    # The key holder: mode and parameter change, answered with signed frames.
    owner.mav.command_long_send(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15, 0, 0, 0, 0, 0)
    ack = owner.recv_match(type="COMMAND_ACK", blocking=True, timeout=3)
    assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
    assert ack._signed, "the ACK is signed"
    deadline = time.time() + 5
    while owner.flightmode != "GUIDED" and time.time() < deadline:
        owner.wait_heartbeat(timeout=2)
    assert owner.flightmode == "GUIDED"
    owner.mav.param_set_send(1, 1, b"MORPH_XI", 0.5, mav.MAV_PARAM_TYPE_REAL32)
    deadline = time.time() + 3
    value = None
    while time.time() < deadline and value != 0.5:
        p = owner.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.3)
        value = p.param_value if p is not None and p.param_id == "MORPH_XI" else value
    assert value == 0.5
    assert owner.mav.signing.badsig_count == 0, "every frame from the server verifies"

    assert server.stop() == 0
    summary = json.loads(tlog.with_suffix(".summary.json").read_text())
    assert summary["signing"] is True
    assert summary["signing_unsigned"] == 15 and summary["signing_bad_signature"] == 15, summary
    assert summary["commands_accepted"] >= 1


def test_hex_key_and_unusable_key_files(start_server, morphsim_bin, tmp_path):
    key = secret("any")
    hex_file = tmp_path / "hex.key"
    hex_file.write_text("  " + key.hex().upper() + "\n")
    server = start_server("--signing-key", str(hex_file))
    m = signed_client(server, key)
    hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
    assert hb is not None and hb._signed
    empty = tmp_path / "empty.key"
    empty.write_text(" \n")
    for path in (empty, tmp_path / "missing.key"):
        out = subprocess.run(
            [str(morphsim_bin), "serve", "--listen", "127.0.0.1:0", "--tcp", "127.0.0.1:0", "--out", "127.0.0.1:9", "--signing-key", str(path)],
            capture_output=True,
            text=True,
            timeout=20,
        )
        assert out.returncode == 2, out
        assert f"signing key {path}" in out.stderr, out.stderr
