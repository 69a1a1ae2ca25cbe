"""The automatic span schedule (MORPH_MODE 1) through pymavlink against `morphsim serve`:
the parameter switches it on, the target arrives as NAMED_VALUE_FLOAT MORPH_TGT with a
STATUSTEXT naming the reason, morph commands are DENIED with the reason while it flies,
and MORPH_MODE 0 gives the span back to the operator."""

import math

from test_pymavlink import ack_for, command, connect, mav, named_value, statustexts


def set_param(m, name, value, texts=None):
    """The value answered; the STATUSTEXTs read meanwhile go to `texts` (the server may
    say what the write did before its PARAM_VALUE arrives)."""
    m.mav.param_set_send(1, 1, name.encode(), value, mav.MAV_PARAM_TYPE_REAL32)
    while True:
        p = m.recv_match(type=["PARAM_VALUE", "STATUSTEXT"], blocking=True, timeout=3)
        assert p is not None, f"no PARAM_VALUE for {name}"
        if p.get_type() == "STATUSTEXT":
            if texts is not None:
                texts.append(p.text)
        elif p.param_id == name:
            return p.param_value


def test_the_schedule_chooses_the_span_and_refuses_morph_commands(start_server):
    m = connect(start_server("--speedup", "10"))
    texts = []
    assert set_param(m, "MORPH_MODE", 1, texts) == 1
    texts += statustexts(m, 2)
    assert any(t.startswith("Morph auto: xi") for t in texts), texts
    # At the start (5000 m, 40 m/s) the long wing costs least.
    target = named_value(m, "MORPH_TGT")
    assert target > 0.5, target
    nan = math.nan
    command(m, mav.MAV_CMD_DO_SET_ACTUATOR, -1.0, nan, nan, nan, nan, nan, 0)
    a = ack_for(m, mav.MAV_CMD_DO_SET_ACTUATOR)
    assert a is not None and a.result == mav.MAV_RESULT_DENIED, a
    # The reason is said before the ACK (the last STATUSTEXT pymavlink saw).
    said = m.messages.get("STATUSTEXT")
    assert said is not None and "MORPH_MODE 1" in said.text, said
    # A MORPH_XI write is refused too: the value answered is the schedule's command.
    assert abs(set_param(m, "MORPH_XI", 0.0) - target) < 1e-6
    assert abs(named_value(m, "XI_CMD") - target) < 1e-6
    # Commanded again: the operator's command is flown and is the target.
    assert set_param(m, "MORPH_MODE", 0) == 0
    command(m, mav.MAV_CMD_DO_SET_ACTUATOR, 0.0, nan, nan, nan, nan, nan, 0)
    a = ack_for(m, mav.MAV_CMD_DO_SET_ACTUATOR)
    assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED, a
    assert abs(named_value(m, "MORPH_TGT") - 0.5) < 1e-6
