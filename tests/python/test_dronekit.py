"""dronekit (the maintained fork, `dronekit2` on PyPI) the way its examples use it:
connect with wait_ready, wait for is_armable, read the version, simple_goto."""

import math
import time

import pytest

from test_guided import CIRCLE_AIRSPEED_MPS, GUIDED_SPEEDUP, MARGIN_M, ne_from, offset


@pytest.mark.flight
def test_dronekit_wait_ready_is_armable_version_and_simple_goto(start_server):
    from dronekit import LocationGlobalRelative, VehicleMode, connect

    server = start_server("--speedup", GUIDED_SPEEDUP)
    vehicle = connect(f"udpin:127.0.0.1:{server.out_port}", wait_ready=True, timeout=60, heartbeat_timeout=30)
    try:
        deadline = time.time() + 20
        while not vehicle.is_armable:
            assert time.time() < deadline, "is_armable never True (EKF_STATUS_REPORT, GPS fix)"
            time.sleep(0.2)
        # AUTOPILOT_VERSION answers dronekit's REQUEST_AUTOPILOT_CAPABILITIES: 4.5.0.
        while vehicle.version.major is None:
            assert time.time() < deadline, "no AUTOPILOT_VERSION"
            time.sleep(0.2)
        assert (vehicle.version.major, vehicle.version.minor) == (4, 5), str(vehicle.version)
        vehicle.mode = VehicleMode("GUIDED")
        deadline = time.time() + 10
        while vehicle.mode.name != "GUIDED":
            assert time.time() < deadline, vehicle.mode
            time.sleep(0.2)
        vehicle.airspeed = CIRCLE_AIRSPEED_MPS
        # Positions with their simulation time: the judgement is on simulation time.
        track = []
        vehicle.add_message_listener(
            "GLOBAL_POSITION_INT", lambda _v, _n, msg: track.append((msg.time_boot_ms / 1000.0, msg.lat * 1e-7, msg.lon * 1e-7))
        )
        while not track:
            time.sleep(0.1)
        start_s, start_lat, start_lon = track[-1]
        lat, lon = offset(start_lat, start_lon, 2000.0, 2000.0)
        vehicle.simple_goto(LocationGlobalRelative(lat, lon, 5000.0 - vehicle.home_location.alt
                                                   if vehicle.home_location else 4512.0))
        radius = abs(vehicle.parameters["WP_LOITER_RAD"])
        # Within 4 min of simulation time it is within WP_LOITER_RAD + 60 m of the point.
        wall_deadline = time.time() + 240.0 / float(GUIDED_SPEEDUP) * 4 + 30
        arrived_s = None
        closest = math.inf
        while time.time() < wall_deadline and arrived_s is None:
            time.sleep(0.2)
            for t, here_lat, here_lon in list(track):
                n, e = ne_from(lat, lon, here_lat, here_lon)
                closest = min(closest, math.hypot(n, e))
                if closest <= radius + MARGIN_M:
                    arrived_s = t - start_s
                    break
            if track[-1][0] - start_s > 240.0:
                break
        assert arrived_s is not None and arrived_s <= 240.0, f"closest {closest:.0f} m, arrived {arrived_s}"
    finally:
        vehicle.close()


def test_dronekit_vehicle_state_example(start_server):
    """What dronekit's own `examples/vehicle_state/vehicle_state.py` does, step by step:
    the attributes, home, GUIDED, is_armable, observers, and ArduPlane's parameters it
    reads and writes (THR_MIN; THR_MID is Copter's, which ArduPlane lacks too)."""
    from dronekit import VehicleMode, connect

    server = start_server("--speedup", "5")
    vehicle = connect(f"udpin:127.0.0.1:{server.out_port}", wait_ready=True, timeout=60, heartbeat_timeout=30)
    try:
        vehicle.wait_ready("autopilot_version", timeout=20)
        assert vehicle.version.major == 4
        for attribute in ("attitude", "velocity", "gps_0", "battery", "ekf_ok", "heading", "system_status", "groundspeed"):
            assert getattr(vehicle, attribute) is not None, attribute
        deadline = time.time() + 20
        while not vehicle.home_location:
            assert time.time() < deadline, "no home location"
            cmds = vehicle.commands
            cmds.download()
            cmds.wait_ready()
        vehicle.mode = VehicleMode("GUIDED")
        deadline = time.time() + 10
        while vehicle.mode.name != "GUIDED":
            assert time.time() < deadline, vehicle.mode
            time.sleep(0.2)
        while not vehicle.is_armable:
            assert time.time() < deadline, "never armable"
            time.sleep(0.2)
        # The parameters the example reads, writes and observes.
        assert vehicle.parameters["THR_MIN"] == 0
        vehicle.parameters["THR_MIN"] = 10
        assert vehicle.parameters["THR_MIN"] == 10
        listing = dict(vehicle.parameters.items())
        for name in ("THR_MAX", "SYSID_THISMAV", "PTCH_LIM_MAX_DEG", "SERIAL0_BAUD", "LOG_BITMASK"):
            assert name in listing, name
        assert listing["SYSID_THISMAV"] == 1
        seen = []
        vehicle.parameters.add_attribute_listener("THR_MIN", lambda _p, name, value: seen.append((name, value)))
        vehicle.parameters["THR_MIN"] = 20
        deadline = time.time() + 5
        while ("THR_MIN", 20) not in seen:
            assert time.time() < deadline, seen
            time.sleep(0.1)
        assert "THR_MID" not in listing
    finally:
        vehicle.close()
