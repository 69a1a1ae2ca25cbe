"""`morphsim serve --params FILE`: a parameter file saved by MAVProxy, Mission Planner
or QGroundControl is loaded at start and read back over MAVLink. A saved ArduPlane 4.5
file loads: the parameters morphsim models take its values, the others are reported
and skipped (`--params-strict` refuses them); morphsim's old names are refused, naming
the new ones, in a file and in a PARAM_SET."""

import subprocess
import time
from pathlib import Path

from pymavlink import mavutil

ARDUPLANE_PARM = Path(__file__).resolve().parents[1] / "data" / "arduplane-4.5.parm"


def read_param(m, name, timeout=5):
    m.mav.param_request_read_send(1, 1, name.encode(), -1)
    deadline = time.time() + timeout
    while time.time() < deadline:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if p is not None and p.param_id == name:
            return p.param_value
    raise AssertionError(f"no PARAM_VALUE for {name}")


def wait_text(m, needle, timeout=5):
    deadline = time.time() + timeout
    seen = []
    while time.time() < deadline:
        t = m.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
        if t is not None:
            seen.append(t.text)
            if needle in t.text:
                return seen
    raise AssertionError(f"no STATUSTEXT with {needle!r}: {seen}")


def test_mavproxy_and_qgc_parameter_files_are_loaded(start_server, tmp_path):
    for text in (
        "# MAVProxy param save\nAIRSPEED_CRUISE 42.5\nFS_LONG_ACTN,1\n",
        "# Onboard parameters for Vehicle 1\n#\n1\t1\tAIRSPEED_CRUISE\t42.5\t9\n1\t1\tFS_LONG_ACTN\t1\t6\n",
    ):
        path = tmp_path / "saved.parm"
        path.write_text(text)
        server = start_server("--params", str(path))
        m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
        assert m.wait_heartbeat(timeout=10) is not None, server.log()
        assert abs(read_param(m, "AIRSPEED_CRUISE") - 42.5) < 1e-6
        assert read_param(m, "FS_LONG_ACTN") == 1
        m.close()
        assert server.stop() == 0


def test_an_arduplane_4_5_parm_file_loads(start_server, tmp_path):
    # Mission Planner writes the same file as NAME,VALUE.
    mission_planner = tmp_path / "mission-planner.param"
    mission_planner.write_text(
        "#NOTE: saved by Mission Planner\n"
        + "".join(",".join(line.split()) + "\n" for line in ARDUPLANE_PARM.read_text().splitlines() if not line.startswith("#"))
    )
    for path in (ARDUPLANE_PARM, mission_planner):
        server = start_server("--params", str(path))
        m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
        assert m.wait_heartbeat(timeout=10) is not None, server.log()
        expected = {
            "AIRSPEED_CRUISE": 42.0,
            "AIRSPEED_MIN": 28.0,
            "AIRSPEED_MAX": 55.0,
            "FS_GCS_ENABL": 1,
            "FS_LONG_ACTN": 1,
            "ROLL_LIMIT_DEG": 65.0,
            "NAVL1_PERIOD": 15.0,
            "WP_LOITER_RAD": 350.0,
            "WP_RADIUS": 120.0,
            "TECS_CLMB_MAX": 3.0,
            "TECS_SINK_MAX": 4.0,
            "SYSID_MYGCS": 255,
            "TKOFF_THR_MAX": 0,
            "TKOFF_LVL_PITCH": 15.0,
            "LAND_FLARE_SEC": 3.0,
            "LAND_PITCH_DEG": 1.0,
            "PTCH_LIM_MAX_DEG": 25.0,
            "PTCH_LIM_MIN_DEG": -20.0,
            # ArduPlane SITL's inner-loop tuning, taken as written (this airframe flies it
            # with a quarter of the roll feed-forward its own defaults have).
            "RLL_RATE_FF": 0.237212,
            "KFF_RDDRMIX": 0.5,
            "PTCH_RATE_FF": 0.595723,
        }
        for name, value in expected.items():
            assert abs(read_param(m, name) - value) < 1e-4, name
        log = server.log()
        assert f"{path}: 56 parameters loaded" in log, log
        assert f"{path}: 25 parameters morphsim does not model, skipped: ACRO_LOCKING, ARSPD_USE," in log, log
        if path == ARDUPLANE_PARM:
            # A script still using morphsim's old name is told the new one.
            m.mav.param_set_send(1, 1, b"ARSPD_CRUISE", 45.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
            wait_text(m, "ARSPD_CRUISE is now AIRSPEED_CRUISE")
            assert abs(read_param(m, "AIRSPEED_CRUISE") - 42.0) < 1e-4
        m.close()
        assert server.stop() == 0


def test_params_strict_refuses_what_morphsim_does_not_model(morphsim_bin):
    out = subprocess.run(
        [str(morphsim_bin), "serve", "--listen", "127.0.0.1:0", "--out", "127.0.0.1:9",
         "--params", str(ARDUPLANE_PARM), "--params-strict"],
        capture_output=True, text=True, timeout=30,
    )
    assert out.returncode == 2, out.stderr
    assert "arduplane-4.5.parm:10: no parameter ACRO_LOCKING, not modelled by morphsim (--params-strict)" in out.stderr


def test_the_day_is_a_start_condition_set_by_the_file(start_server, tmp_path):
    path = tmp_path / "hot-day.parm"
    path.write_text("SIM_ISA_OFFSET 25\n")
    server = start_server("--start", "ground", "--params", str(path))
    m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
    assert m.wait_heartbeat(timeout=10) is not None, server.log()
    assert read_param(m, "SIM_ISA_OFFSET") == 25
    m.mav.param_set_send(1, 1, b"SIM_ISA_OFFSET", 0.0, mavutil.mavlink.MAV_PARAM_TYPE_REAL32)
    seen = wait_text(m, "start condition")
    assert any("SIM_ISA_OFFSET" in t for t in seen), seen
    assert read_param(m, "SIM_ISA_OFFSET") == 25
    m.close()
    assert server.stop() == 0
