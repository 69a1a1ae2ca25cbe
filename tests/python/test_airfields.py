"""From the user's airfield, below sea level to a high field, with either span: by
pymavlink under the ArduPlane identity, an AUTO mission from the ground (NAV_TAKEOFF,
waypoints 100 m above home, DO_LAND_START, NAV_LAND) lands and disarms, then (its
NAV_TAKEOFF made current, as on ArduPlane, which will not arm in the landing sequence)
TAKEOFF mode climbs to TKOFF_ALT. Nothing is refused for the field's elevation.
"""
import math

import pytest
from pymavlink import mavutil

from test_landing import Watch, parked
from test_missions import item_int, upload
from test_pymavlink import command, connect

mav = mavutil.mavlink
LAT, LON = 47.397742, 8.545594
TAKEOFF_HEIGHT_M = 50.0


def north_of(north_m):
    return LAT + math.degrees(north_m / 6_370_064.0), LON


@pytest.mark.parametrize("xi", [0.0, 1.0])
@pytest.mark.parametrize("elevation_m", [-400.0, 0.0, 1500.0, 2500.0])
def test_auto_mission_and_takeoff_mode_from_the_field(start_server, elevation_m, xi):
    server = start_server("--start", "ground", "--home", f"{LAT},{LON},{elevation_m},0", "--speedup", "50")
    m = connect(server)
    for name, value, kind in [
        (b"LAND_DISARMDELAY", 3.0, mav.MAV_PARAM_TYPE_INT8),
        (b"TKOFF_ALT", TAKEOFF_HEIGHT_M, mav.MAV_PARAM_TYPE_REAL32),
        (b"MORPH_XI", xi, mav.MAV_PARAM_TYPE_REAL32),
        # ArduPlane arms with a DO_LAND_START only when RTL uses it.
        (b"RTL_AUTOLAND", 2.0, mav.MAV_PARAM_TYPE_INT8),
    ]:
        m.mav.param_set_send(m.target_system, m.target_component, name, value, kind)
    rel = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    wp1, wp2, land = north_of(2500.0), north_of(4000.0), north_of(6500.0)
    items = [
        item_int(m, 0, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL, lat=LAT, lon=LON, alt=elevation_m),
        item_int(m, 1, mav.MAV_CMD_NAV_TAKEOFF, rel, p1=0.0, alt=100.0),
        item_int(m, 2, mav.MAV_CMD_NAV_WAYPOINT, rel, lat=wp1[0], lon=wp1[1], alt=100.0),
        item_int(m, 3, mav.MAV_CMD_DO_LAND_START, mav.MAV_FRAME_GLOBAL, lat=wp2[0], lon=wp2[1]),
        item_int(m, 4, mav.MAV_CMD_NAV_WAYPOINT, rel, lat=wp2[0], lon=wp2[1], alt=100.0),
        item_int(m, 5, mav.MAV_CMD_NAV_LAND, rel, lat=land[0], lon=land[1], alt=0.0),
    ]
    result, _, text = upload(m, items)
    assert result == mav.MAV_MISSION_ACCEPTED, text
    w = Watch(m)
    try:
        assert w.standing(), w.landed
        command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert w.until(lambda: w.said("Throttle armed"), 5), w.texts
        command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 10)  # AUTO
        assert w.until(lambda: w.said("Flare "), 40), (w.texts, server.log())
        assert w.until(lambda: parked(w), 10), (w.texts, w.landed, w.heartbeat)
        assert w.said("Landed ") and w.said("Auto disarmed"), w.texts
        assert not any("HARD LANDING" in t or "STALL" in t or "refused" in t for t in w.texts), w.texts

        # As ArduPlane SITL, landed in the landing sequence it does not arm again
        # until a NAV_TAKEOFF is next: what ArduPlane scripts do, item 1 current.
        assert w.until(lambda: w.said("PreArm: In landing sequence"), 5), w.texts
        command(m, mav.MAV_CMD_DO_SET_MISSION_CURRENT, 1)
        # TAKEOFF mode from the same runway climbs to TKOFF_ALT above it.
        command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 0)  # MANUAL
        command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert w.until(lambda: w.texts.count("Throttle armed") == 2, 5), w.texts
        command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 13)  # TAKEOFF
        # The mission's NAV_TAKEOFF said it first.
        level_offs = lambda: sum(t.startswith("Takeoff level-off starting at") for t in w.texts)  # noqa: E731
        assert w.until(lambda: level_offs() == 2, 30), (w.texts, server.log())
    finally:
        w.close()
    # Then it holds TKOFF_ALT above the runway (read here, the watch stopped: one reader per link).
    heights = []
    for _ in range(200):
        pos = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1)
        if pos is not None:
            heights.append(pos.relative_alt / 1000.0)
            if len(heights) > 20 and all(abs(h - TAKEOFF_HEIGHT_M) < 3.0 for h in heights[-20:]):
                break
    assert all(abs(h - TAKEOFF_HEIGHT_M) < 3.0 for h in heights[-20:]), heights[-40:]
    assert not any("refused" in t for t in w.texts), w.texts


def test_mavsdk_grpc_takeoff_and_land_example_calls_from_a_488_m_runway(start_server):
    """MAVSDK-Python's examples/takeoff_and_land.py, call for call (connect, wait for
    the position, arm, takeoff() at MAVSDK's own takeoff altitude, 10 s, land()),
    under the generic identity at speed-up 5: the takeoff below TKOFF_ALT is raised
    to it with PX4's warning, the aircraft flies above 15 m, lands and disarms."""
    import asyncio
    import socket

    from mavsdk_grpc import System

    from conftest import free_udp_port

    watch_port = free_udp_port()
    server = start_server(
        "--start", "ground", "--home", f"{LAT},{LON},488,0", "--identity", "generic", "--speedup", "5",
        "--out", f"127.0.0.1:{watch_port}",
    )
    watcher = mavutil.mavlink_connection(f"udpin:127.0.0.1:{watch_port}", source_system=254)
    watcher.wait_heartbeat(timeout=10)
    watcher.mav.param_set_send(watcher.target_system, 1, b"LAND_DISARMDELAY", 3.0, mav.MAV_PARAM_TYPE_INT8)
    w = Watch(watcher)
    assert w.standing(), w.landed
    highest = []

    async def example():
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            grpc_port = s.getsockname()[1]
        drone = System(port=grpc_port)
        await drone.connect(system_address=f"udpin://0.0.0.0:{server.out_port}")
        async for state in drone.core.connection_state():
            if state.is_connected:
                break
        async for health in drone.telemetry.health():
            if health.is_global_position_ok and health.is_home_position_ok:
                break
        await drone.action.arm()
        await drone.action.takeoff()
        await asyncio.sleep(10)
        async for pos in drone.telemetry.position():
            highest.append(pos.relative_altitude_m)
            break
        await drone.action.land()

    try:
        try:
            asyncio.run(asyncio.wait_for(example(), 60))
        except Exception as e:
            raise AssertionError(f"{e}: {w.texts}\n{server.log()}") from e
        assert highest and highest[0] > 15.0, (highest, w.texts)
        assert w.until(lambda: parked(w), 100), (w.texts, w.landed, w.heartbeat)
    finally:
        w.close()
    assert any(t.startswith("Using minimum takeoff altitude: ") for t in w.texts), w.texts
    assert w.said("Landed ") and w.said("Auto disarmed"), w.texts
    assert not any("HARD LANDING" in t or "STALL" in t or "refused" in t for t in w.texts), w.texts
