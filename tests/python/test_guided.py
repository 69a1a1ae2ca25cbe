"""GUIDED flies to points: pymavlink, MAVSDK and MAVProxy send a point 3 km away and
the aircraft must be circling it within WP_LOITER_RAD + 60 m inside 4 min of
simulation time (judged on GLOBAL_POSITION_INT and its time_boot_ms)."""

import asyncio
import math
import os
import socket
import sys
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from conftest import free_udp_port
from test_mavproxy import Console
from test_pymavlink import ack_for, connect, set_mode, statustexts

mav = mavutil.mavlink

# Simulation time runs this much faster than the wall clock (the judgement is on
# simulation time, so a loaded machine only makes the test slower).
GUIDED_SPEEDUP = os.environ.get("MORPHSIM_GUIDED_SPEEDUP", "10")
SIM_LIMIT_S = 240.0
MARGIN_M = 60.0
EARTH_M_PER_DEG = 111_320.0
# At the start's 40 m/s and xi 0 the stall margin leaves 14 deg of bank: the tightest
# circle is then about 720 m, wider than WP_LOITER_RAD. At 45 m/s it is about 270 m.
CIRCLE_AIRSPEED_MPS = 45.0


def speed_up(m):
    m.mav.command_long_send(1, 1, mav.MAV_CMD_DO_CHANGE_SPEED, 0, 0, CIRCLE_AIRSPEED_MPS, -1, 0, 0, 0, 0)
    a = ack_for(m, mav.MAV_CMD_DO_CHANGE_SPEED)
    assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED


def offset(lat, lon, north_m, east_m):
    """The point north_m, east_m from (lat, lon), degrees (flat earth: 3 km)."""
    return (
        lat + north_m / EARTH_M_PER_DEG,
        lon + east_m / (EARTH_M_PER_DEG * math.cos(math.radians(lat))),
    )


def ne_from(lat0, lon0, lat, lon):
    return (
        (lat - lat0) * EARTH_M_PER_DEG,
        (lon - lon0) * EARTH_M_PER_DEG * math.cos(math.radians(lat0)),
    )


def position(m, timeout=3):
    p = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=timeout)
    assert p is not None, "no GLOBAL_POSITION_INT"
    return p


def param(m, name):
    m.mav.param_request_read_send(m.target_system, m.target_component, name.encode(), -1)
    deadline = time.time() + 5
    while time.time() < deadline:
        v = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if v is not None and v.param_id == name:
            return v.param_value
    raise AssertionError(f"no PARAM_VALUE {name}")


def ack_and_texts(m, cmd, timeout=3):
    """The COMMAND_ACK for `cmd` and the STATUSTEXTs around it (the reason comes first)."""
    texts, ack = [], None
    deadline = time.time() + timeout
    while time.time() < deadline:
        msg = m.recv_match(type=["COMMAND_ACK", "STATUSTEXT"], blocking=True, timeout=0.2)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg.command == cmd:
            ack = msg
            texts += statustexts(m, 0.3)
            break
    return ack, texts


def wait_target(m, lat, lon, context=""):
    """The first POSITION_TARGET_GLOBAL_INT naming (lat, lon) (GUIDED's entry point
    is reported before the commanded one arrives)."""
    deadline = time.time() + 10
    while time.time() < deadline:
        t = m.recv_match(type="POSITION_TARGET_GLOBAL_INT", blocking=True, timeout=1)
        if t is not None and abs(t.lat_int - int(lat * 1e7)) <= 2:
            return t
    raise AssertionError(f"no POSITION_TARGET_GLOBAL_INT at {lat}, {lon} {context}")


def fly_out(m, lat, lon):
    """Watches the flight to (lat, lon) until it has circled the point once or the
    simulation time limit passes; returns (sim s at arrival, sim s at one full
    circle, farthest from the point after arrival m, swept deg, log)."""
    radius = abs(param(m, "WP_LOITER_RAD"))
    start_ms = position(m).time_boot_ms
    arrived = circled = None
    worst_after = 0.0
    swept = 0.0
    last_bearing = None
    wall_deadline = time.time() + SIM_LIMIT_S / float(GUIDED_SPEEDUP) * 4 + 30
    track = []
    while time.time() < wall_deadline:
        p = position(m)
        t = (p.time_boot_ms - start_ms) / 1000.0
        n, e = ne_from(lat, lon, p.lat * 1e-7, p.lon * 1e-7)
        d = math.hypot(n, e)
        track.append((round(t), round(d)))
        if arrived is None and d <= radius + MARGIN_M:
            arrived = t
        if arrived is not None:
            worst_after = max(worst_after, d)
            bearing = math.degrees(math.atan2(e, n))
            if last_bearing is not None:
                swept += (bearing - last_bearing + 180.0) % 360.0 - 180.0
            last_bearing = bearing
            if abs(swept) >= 360.0 and circled is None:
                circled = t
                break
        if t > SIM_LIMIT_S:
            break
    return radius, arrived, circled, worst_after, swept, track[::10]


def assert_circled(result):
    radius, arrived, circled, worst, swept, track = result
    assert arrived is not None, f"never within {radius + MARGIN_M} m: {track}"
    assert circled is not None and circled <= SIM_LIMIT_S, f"swept {swept:.0f} deg by {SIM_LIMIT_S} s: {track}"
    assert worst <= radius + MARGIN_M, f"{worst:.0f} m from the point after arriving: {track}"


@pytest.mark.flight
def test_pymavlink_set_position_target_global_int_circles_the_point(start_server):
    m = connect(start_server("--speedup", GUIDED_SPEEDUP))
    set_mode(m, "GUIDED")
    speed_up(m)
    p = position(m)
    lat, lon = offset(p.lat * 1e-7, p.lon * 1e-7, 1000.0, 2800.0)
    # Position and altitude (relative to home) used, the rest ignored.
    mask = (
        mav.POSITION_TARGET_TYPEMASK_VX_IGNORE | mav.POSITION_TARGET_TYPEMASK_VY_IGNORE
        | mav.POSITION_TARGET_TYPEMASK_VZ_IGNORE | mav.POSITION_TARGET_TYPEMASK_AX_IGNORE
        | mav.POSITION_TARGET_TYPEMASK_AY_IGNORE | mav.POSITION_TARGET_TYPEMASK_AZ_IGNORE
        | mav.POSITION_TARGET_TYPEMASK_YAW_IGNORE | mav.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
    )
    home = m.recv_match(type="HOME_POSITION", blocking=True, timeout=5).altitude / 1000.0
    m.mav.set_position_target_global_int_send(
        0, 1, 1, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mask,
        int(lat * 1e7), int(lon * 1e7), 5020.0 - home, 0, 0, 0, 0, 0, 0, 0, 0,
    )
    target = wait_target(m, lat, lon)
    assert abs(target.lon_int - int(lon * 1e7)) <= 2 and abs(target.alt - 5020.0) < 0.5
    assert_circled(fly_out(m, lat, lon))


def test_unflyable_targets_are_denied_and_change_nothing(start_server):
    m = connect(start_server("--speedup", GUIDED_SPEEDUP))
    # DO_REPOSITION as COMMAND_LONG: UNSUPPORTED, as ArduPlane.
    m.mav.command_long_send(1, 1, mav.MAV_CMD_DO_REPOSITION, 0, -1, 1, 0, 0, 47.4, 8.55, 5000.0)
    a = ack_for(m, mav.MAV_CMD_DO_REPOSITION)
    assert a is not None and a.result == mav.MAV_RESULT_UNSUPPORTED
    p = position(m)
    lat, lon = p.lat * 1e-7, p.lon * 1e-7
    far = offset(lat, lon, 0.0, 150_000.0)
    for (tlat, tlon), alt, why in [
        (offset(lat, lon, 0.0, 3000.0), 50_000.0, "altitude"),
        (far, 5000.0, "km from home"),
    ]:
        m.mav.command_int_send(
            1, 1, mav.MAV_FRAME_GLOBAL_INT, mav.MAV_CMD_DO_REPOSITION, 0, 0,
            -1, mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, 0, int(tlat * 1e7), int(tlon * 1e7), alt,
        )
        a, texts = ack_and_texts(m, mav.MAV_CMD_DO_REPOSITION)
        assert a is not None and a.result == mav.MAV_RESULT_DENIED, why
        assert any("Fly-to refused" in t and why in t for t in texts), texts
        m.wait_heartbeat(timeout=2)
        assert m.flightmode == "CRUISE", "a refused reposition must not change the mode"
    # Without the change-mode flag outside GUIDED: FAILED, as ArduPlane.
    tlat, tlon = offset(lat, lon, 0.0, 3000.0)
    m.mav.command_int_send(
        1, 1, mav.MAV_FRAME_GLOBAL_INT, mav.MAV_CMD_DO_REPOSITION, 0, 0,
        -1, 0, 0, 0, int(tlat * 1e7), int(tlon * 1e7), 5000.0,
    )
    a = ack_for(m, mav.MAV_CMD_DO_REPOSITION)
    assert a is not None and a.result == mav.MAV_RESULT_FAILED


@pytest.mark.flight
def test_guided_without_a_target_circles_the_entry_point(start_server):
    m = connect(start_server("--speedup", GUIDED_SPEEDUP))
    speed_up(m)
    deadline = time.time() + 60
    while m.recv_match(type="VFR_HUD", blocking=True, timeout=3).airspeed < CIRCLE_AIRSPEED_MPS - 0.5:
        assert time.time() < deadline, "airspeed not reached"
    p = position(m)
    set_mode(m, "GUIDED")
    radius = abs(param(m, "WP_LOITER_RAD"))
    start_ms = p.time_boot_ms
    # Circling from the centre, it first turns out onto the circle; then it stays there.
    distances = []
    while True:
        q = position(m)
        t = (q.time_boot_ms - start_ms) / 1000.0
        n, e = ne_from(p.lat * 1e-7, p.lon * 1e-7, q.lat * 1e-7, q.lon * 1e-7)
        if t > 90.0:
            distances.append(math.hypot(n, e))
        if t > 180.0:
            break
    nearest, farthest = min(distances), max(distances)
    assert radius - MARGIN_M <= nearest, f"{nearest:.0f} m from the entry point"
    assert farthest <= radius + MARGIN_M, f"{farthest:.0f} m from the entry point"


@pytest.mark.flight
def test_mavsdk_goto_location_circles_the_point(start_server):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    from test_mavsdk import first_value, session

    server = start_server("--speedup", GUIDED_SPEEDUP)

    async def goto():
        mavsdk, system = await session(server)
        try:
            telemetry = TelemetryAsync(system)
            pos = await first_value(telemetry.subscribe_position(), 10)
            lat, lon = offset(pos.latitude_deg, pos.longitude_deg, -2000.0, 2200.0)
            action = ActionAsync(system)
            await action.set_current_speed(CIRCLE_AIRSPEED_MPS)
            # DO_REPOSITION as COMMAND_INT with the change-mode flag: GUIDED.
            await action.goto_location(lat, lon, 5000.0, float("nan"))
            return lat, lon
        finally:
            mavsdk.destroy()

    lat, lon = asyncio.run(goto())
    m = connect(server)
    m.wait_heartbeat(timeout=2)
    assert m.flightmode == "GUIDED"
    assert_circled(fly_out(m, lat, lon))


@pytest.mark.flight
def test_mavsdk_grpc_goto_location_circles_the_point(start_server):
    # The gRPC MAVSDK (`mavsdk<4`, most existing scripts; PyPI's mavsdk-grpc here),
    # its mavsdk_server on a free port.
    from mavsdk_grpc import System

    server = start_server("--speedup", GUIDED_SPEEDUP)

    async def goto():
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            grpc_port = s.getsockname()[1]
        drone = System(port=grpc_port)
        await drone.connect(system_address=f"udpin://127.0.0.1:{server.out_port}")
        try:
            async for state in drone.core.connection_state():
                if state.is_connected:
                    break
            async for pos in drone.telemetry.position():
                break
            lat, lon = offset(pos.latitude_deg, pos.longitude_deg, 2400.0, 1800.0)
            await drone.action.set_current_speed(CIRCLE_AIRSPEED_MPS)
            await drone.action.goto_location(lat, lon, 5000.0, float("nan"))
            return lat, lon
        finally:
            drone._stop_mavsdk_server()

    lat, lon = asyncio.run(asyncio.wait_for(goto(), 60))
    m = connect(server)
    m.wait_heartbeat(timeout=2)
    assert m.flightmode == "GUIDED"
    assert_circled(fly_out(m, lat, lon))


@pytest.mark.flight
def test_mavproxy_guided_circles_the_point(start_server, tmp_path):
    # MAVProxy gets an output of its own; pymavlink watches the flight on the other.
    console_port = free_udp_port()
    server = start_server("--speedup", GUIDED_SPEEDUP, "--out", f"127.0.0.1:{console_port}")
    m = connect(server)
    speed_up(m)
    p = position(m)
    lat, lon = offset(p.lat * 1e-7, p.lon * 1e-7, 2500.0, -1700.0)
    mavproxy = Path(sys.executable).parent / "mavproxy.py"
    console = Console(
        [sys.executable, str(mavproxy), f"--master=udpin:127.0.0.1:{console_port}", "--nowait"],
        cwd=tmp_path,
    )
    try:
        assert console.wait_for("online system 1", 20), console.output
        console.send("mode GUIDED")
        assert console.wait_for("GUIDED>", 10), console.output
        # MAVProxy's altitude is relative to home.
        home = m.recv_match(type="HOME_POSITION", blocking=True, timeout=5).altitude / 1000.0
        console.send(f"guided {lat:.7f} {lon:.7f} {5000.0 - home:.0f}")
        wait_target(m, lat, lon, console.output)
        assert_circled(fly_out(m, lat, lon))
    finally:
        console.close()
