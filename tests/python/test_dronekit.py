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
        start = vehicle.location.global_frame
        lat, lon = offset(start.lat, start.lon, 2000.0, 2000.0)
        vehicle.simple_goto(LocationGlobalRelative(lat, lon, 5000.0 - vehicle.home_location.alt
                                                   if vehicle.home_location else 4512.0))
        radius = abs(vehicle.parameters["WP_LOITER_RAD"])
        # Within 4 min of simulation time it is circling the point.
        wall_deadline = time.time() + 240.0 / float(GUIDED_SPEEDUP) * 4 + 30
        closest = math.inf
        while time.time() < wall_deadline:
            here = vehicle.location.global_frame
            n, e = ne_from(lat, lon, here.lat, here.lon)
            closest = min(closest, math.hypot(n, e))
            if closest <= radius + MARGIN_M:
                break
            time.sleep(0.2)
        assert closest <= radius + MARGIN_M, f"closest {closest:.0f} m"
    finally:
        vehicle.close()
