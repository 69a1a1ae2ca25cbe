"""MAVSDK-Python's own examples/takeoff_and_land.py, its text unchanged but for its
connection string (the server's output port instead of 14540), run with MAVSDK-Python 4
(`mavsdk_grpc`, the gRPC API the example is written for: since 4 the `mavsdk` name is
the native binding, and MAVSDK's own message says to `import mavsdk_grpc as mavsdk`,
which the runner does before running the file; its mavsdk_server gets a free port
instead of 50051, so parallel tests do not meet). Under the generic identity from a
488 m runway at speed-up 5; a pymavlink watcher on a second output judges the flight:
the aircraft climbs above 15 m (MAVSDK's takeoff altitude raised to TKOFF_ALT with
PX4's warning), lands and disarms.

The example is not part of this repository: point MAVSDK_PYTHON_EXAMPLES at the
`examples/` directory of a MAVSDK-Python checkout (the test says so and skips without it).
"""
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

from conftest import free_udp_port
from test_landing import Watch, parked

mav = mavutil.mavlink
LAT, LON = 47.397742, 8.545594
EXAMPLE_CONNECTION = 'system_address="udp://:14540"'
# Runs the example file as `python example.py` would, `mavsdk` being MAVSDK-Python 4's
# gRPC API with its server on the given port.
RUNNER = """
import runpy, sys, types
import mavsdk_grpc

class System(mavsdk_grpc.System):
    def __init__(self, mavsdk_server_address=None, port={port}, **kw):
        super().__init__(mavsdk_server_address, port, **kw)

shim = types.ModuleType("mavsdk")
shim.__dict__.update(mavsdk_grpc.__dict__)
shim.System = System
sys.modules["mavsdk"] = shim
sys.argv = [{path!r}]
runpy.run_path({path!r}, run_name="__main__")
"""


class AltitudeWatch(Watch):
    """Watch, and the highest height above home seen (GLOBAL_POSITION_INT)."""

    def __init__(self, m):
        self.highest_m = float("-inf")
        super().__init__(m)

    def run(self):
        while not self.stop.is_set():
            msg = self.m.recv_match(
                type=["STATUSTEXT", "EXTENDED_SYS_STATE", "HEARTBEAT", "GLOBAL_POSITION_INT"], blocking=True, timeout=0.2
            )
            if msg is None:
                continue
            t = msg.get_type()
            if t == "GLOBAL_POSITION_INT":
                self.highest_m = max(self.highest_m, msg.relative_alt / 1000.0)
            elif t == "STATUSTEXT":
                self.texts.append(msg.text)
                self.severe.append((msg.severity, msg.text))
            elif t == "EXTENDED_SYS_STATE":
                if not self.landed or self.landed[-1] != msg.landed_state:
                    self.landed.append(msg.landed_state)
            elif msg.get_srcSystem() == self.m.target_system:
                self.heartbeat = msg


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def example_source() -> str:
    where = os.environ.get("MAVSDK_PYTHON_EXAMPLES")
    if not where:
        pytest.skip("MAVSDK_PYTHON_EXAMPLES (MAVSDK-Python's examples/ directory) is not set")
    text = (Path(where) / "takeoff_and_land.py").read_text()
    assert text.count(EXAMPLE_CONNECTION) == 1, "the example's connection string changed upstream"
    return text


@pytest.mark.flight
def test_mavsdk_python_takeoff_and_land_example_from_a_488_m_runway(start_server, tmp_path):
    source = example_source()
    watch_port = free_udp_port()
    server = start_server(
        "--start", "ground", "--home", f"{LAT},{LON},488,0", "--identity", "generic", "--speedup", "5",
        "--out", f"127.0.0.1:{watch_port}",
    )
    watcher = mavutil.mavlink_connection(f"udpin:127.0.0.1:{watch_port}", source_system=254)
    watcher.wait_heartbeat(timeout=10)
    # ArduPilot's default LAND_DISARMDELAY is 20 s; 3 s keeps the test short.
    watcher.mav.param_set_send(watcher.target_system, 1, b"LAND_DISARMDELAY", 3.0, mav.MAV_PARAM_TYPE_INT8)
    w = AltitudeWatch(watcher)
    try:
        assert w.standing(), w.landed
        example = tmp_path / "takeoff_and_land.py"
        example.write_text(source.replace(EXAMPLE_CONNECTION, f'system_address="udpin://127.0.0.1:{server.out_port}"'))
        runner = RUNNER.format(port=free_tcp_port(), path=str(example))
        run = subprocess.run([sys.executable, "-c", runner], capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, f"{run.stdout}\n{run.stderr}\n{server.log()}"
        assert "-- Landing" in run.stdout, run.stdout
        assert w.until(lambda: parked(w), 120), (w.texts, w.landed, w.heartbeat, w.highest_m)
    finally:
        w.close()
    print(f"highest {w.highest_m:.1f} m above home; {w.texts}")
    assert w.highest_m > 15.0, (w.highest_m, w.texts)
    assert any(t.startswith("Using minimum takeoff altitude: ") for t in w.texts), w.texts
    assert w.said("Landed ") and w.said("Auto disarmed"), w.texts
    assert not any(s in t for t in w.texts for s in ("HARD LANDING", "STALL", "refused")), w.texts
