"""`morphsim serve --params FILE`: a parameter file saved by MAVProxy or
QGroundControl is loaded at start and read back over MAVLink."""

import time

from pymavlink import mavutil


def read_param(m, name, timeout=5):
    m.mav.param_request_read_send(1, 1, name.encode(), -1)
    deadline = time.time() + timeout
    while time.time() < deadline:
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if p is not None and p.param_id == name:
            return p.param_value
    raise AssertionError(f"no PARAM_VALUE for {name}")


def test_mavproxy_and_qgc_parameter_files_are_loaded(start_server, tmp_path):
    for text in (
        "# MAVProxy param save\nARSPD_CRUISE 42.5\nFS_GCS_ENABLE,2\n",
        "# Onboard parameters for Vehicle 1\n#\n1\t1\tARSPD_CRUISE\t42.5\t9\n1\t1\tFS_GCS_ENABLE\t2\t6\n",
    ):
        path = tmp_path / "saved.parm"
        path.write_text(text)
        server = start_server("--params", str(path))
        m = mavutil.mavlink_connection(server.out_url_pymavlink, source_system=255, source_component=190)
        assert m.wait_heartbeat(timeout=10) is not None, server.log()
        assert abs(read_param(m, "ARSPD_CRUISE") - 42.5) < 1e-6
        assert read_param(m, "FS_GCS_ENABLE") == 2
        m.close()
        assert server.stop() == 0
