"""Geofence and rally points as ArduPlane: a fence uploaded by MAVSDK 4's `geofence`
plugin turns a flight toward its edge into RTL at the breach (judged on the flight's
positions and simulation time); pymavlink round trips of fence and rally items, the
empty rally upload, MISSION_CLEAR_ALL by type, DO_FENCE_ENABLE and the refusals."""

import asyncio
import math

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.geofence import FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.telemetry import FlightMode
from pymavlink import mavutil

from test_guided import ack_and_texts, ne_from, offset
from test_pymavlink import ack_for, command, connect, statustexts

mav = mavutil.mavlink

HOME = (47.397742, 8.545594)
# The air start flies north from home at 40 m/s: the fence's north edge is ahead.
NORTH_EDGE_M = 1200.0
# Wide to the sides and behind: the turn back (about 720 m radius at 40 m/s, where the
# stall margin leaves 14 deg of bank) stays inside them.
SIDE_M = 4000.0
SPEEDUP = "20"
SIM_LIMIT_S = 200.0


def fence_polygon():
    corners = [(-SIDE_M, -SIDE_M), (-SIDE_M, SIDE_M), (NORTH_EDGE_M, SIDE_M), (NORTH_EDGE_M, -SIDE_M)]
    return [offset(*HOME, n, e) for n, e in corners]


def test_mavsdk_geofence_turns_a_flight_toward_its_edge_into_rtl_at_the_breach(start_server):
    server = start_server("--speedup", SPEEDUP)

    async def main():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        mavsdk = Mavsdk(config)
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{server.out_port}")
        system = await mavsdk.first_autopilot(timeout_s=10.0)
        assert system is not None, server.log()
        try:
            geofence, param, telemetry = GeofenceAsync(system), ParamAsync(system), TelemetryAsync(system)
            points = [Point(lat, lon) for lat, lon in fence_polygon()]
            await geofence.upload_geofence(GeofenceData([Polygon(points, FenceType.INCLUSION)], []))
            back = await geofence.download_geofence()
            assert len(back.polygons) == 1 and back.polygons[0].fence_type == FenceType.INCLUSION
            for p, q in zip(points, back.polygons[0].points):
                assert abs(p.latitude_deg - q.latitude_deg) < 1e-7 and abs(p.longitude_deg - q.longitude_deg) < 1e-7
            # As on ArduPlane, an uploaded fence acts once FENCE_ENABLE is 1.
            await param.set_param_int("FENCE_ENABLE", 1)

            texts = []

            async def collect_texts():
                async for t in telemetry.subscribe_status_text():
                    texts.append(t.text)

            text_task = asyncio.ensure_future(collect_texts())
            state = {"mode": None, "north": None, "east": None}

            async def follow_mode():
                async for m in telemetry.subscribe_flight_mode():
                    state["mode"] = m

            mode_task = asyncio.ensure_future(follow_mode())
            at_rtl = None
            track = []
            back_inside = None
            async for pos in telemetry.subscribe_position():
                n, e = ne_from(*HOME, pos.latitude_deg, pos.longitude_deg)
                track.append((round(n), round(e), state["mode"]))
                if at_rtl is None and state["mode"] == FlightMode.RETURN_TO_LAUNCH:
                    at_rtl = (n, e)
                if at_rtl is not None and n < NORTH_EDGE_M - 50.0:
                    back_inside = (n, e)
                    break
                if len(track) > SIM_LIMIT_S * 5:
                    break
            mode_task.cancel()
            await asyncio.sleep(0.3)
            text_task.cancel()
            assert at_rtl is not None, f"never RTL: {track[::25]}"
            print(f"RTL at {at_rtl[0]:.0f} m north (edge {NORTH_EDGE_M:.0f} m)")
            # RTL at the breach: within two seconds of flight (5 Hz positions at 40 m/s)
            # past the edge, never before it.
            assert NORTH_EDGE_M - 10.0 <= at_rtl[0] <= NORTH_EDGE_M + 80.0, (at_rtl, track[-40:])
            assert back_inside is not None, f"RTL did not bring it back inside: {track[::25]}"
            assert state["mode"] == FlightMode.RETURN_TO_LAUNCH
            assert "Polygon fence breached" in texts, texts
        finally:
            mavsdk.destroy()

    asyncio.run(asyncio.wait_for(main(), 90))


# ---- pymavlink: the protocol itself ----------------------------------------------------


def upload(m, mission_type, items):
    """Uploads MISSION_ITEM_INTs (command, frame, p1, lat, lon, z) of `mission_type`;
    returns (MISSION_ACK type, STATUSTEXTs seen)."""
    m.mav.mission_count_send(1, 1, len(items), mission_type)
    texts = []
    while True:
        msg = m.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK", "STATUSTEXT"], blocking=True, timeout=3)
        assert msg is not None, f"no answer; texts {texts}"
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            texts.append(msg.text)
        elif kind == "MISSION_ACK":
            assert msg.mission_type == mission_type
            return msg.type, texts + statustexts(m, 0.3)
        else:
            assert msg.mission_type == mission_type
            cmd, frame, p1, lat, lon, z = items[msg.seq]
            m.mav.mission_item_int_send(
                1, 1, msg.seq, frame, cmd, 0, 1, p1, 0, 0, 0, int(round(lat * 1e7)), int(round(lon * 1e7)), z, mission_type
            )


def download(m, mission_type):
    m.mav.mission_request_list_send(1, 1, mission_type)
    c = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=3)
    assert c is not None and c.mission_type == mission_type
    items = []
    for seq in range(c.count):
        m.mav.mission_request_int_send(1, 1, seq, mission_type)
        it = m.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=3)
        assert it is not None and it.seq == seq and it.mission_type == mission_type
        items.append((it.command, it.frame, it.param1, it.x, it.y, it.z))
    m.mav.mission_ack_send(1, 1, mav.MAV_MISSION_ACCEPTED, mission_type)
    return items


def as_sent(items):
    twin = {mav.MAV_FRAME_GLOBAL_INT: mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mav.MAV_FRAME_GLOBAL_RELATIVE_ALT}
    return [(c, twin.get(f, f), p1, int(round(lat * 1e7)), int(round(lon * 1e7)), z) for c, f, p1, lat, lon, z in items]


FENCE = mav.MAV_MISSION_TYPE_FENCE
RALLY = mav.MAV_MISSION_TYPE_RALLY
INCL = mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
G_INT = mav.MAV_FRAME_GLOBAL_INT
REL_INT = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def square(cmd=INCL, n=4, frame=G_INT):
    return [(cmd, frame, n, lat, lon, 0.0) for lat, lon in fence_polygon()][:n]


def test_pymavlink_fence_and_rally_round_trip_clear_enable_and_refusals(start_server):
    m = connect(start_server("--speedup", "4"))
    fence = square() + [
        # Off the path flown here (north from home, then the turn to the rally point).
        (mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, mav.MAV_FRAME_GLOBAL, 150.0, *offset(*HOME, -1000.0, 3000.0), 0.0),
        (mav.MAV_CMD_NAV_FENCE_RETURN_POINT, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT, 0.0, *HOME, 0.0),
    ]
    assert upload(m, FENCE, fence)[0] == mav.MAV_MISSION_ACCEPTED
    assert download(m, FENCE) == as_sent(fence)
    rally = [(mav.MAV_CMD_NAV_RALLY_POINT, REL_INT, 0.0, *offset(*HOME, -2000.0, 0.0), 300.0)]
    result, texts = upload(m, RALLY, rally)
    assert result == mav.MAV_MISSION_ACCEPTED and "Rally points received" in texts, texts
    assert download(m, RALLY) == as_sent(rally)
    # RTL goes to the rally point (2 km away, within RALLY_LIMIT_KM), at its altitude.
    command(m, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    ack, texts = ack_and_texts(m, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert "RTL to rally point 0 at 788 m" in texts, texts

    # The fence is present (SYS_STATUS) and DO_FENCE_ENABLE switches it; FENCE_STATUS
    # comes while it is enabled.
    s = m.recv_match(type="SYS_STATUS", blocking=True, timeout=3)
    assert s.onboard_control_sensors_present & mav.MAV_SYS_STATUS_GEOFENCE
    assert s.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
    command(m, mav.MAV_CMD_DO_FENCE_ENABLE, 1)
    assert ack_for(m, mav.MAV_CMD_DO_FENCE_ENABLE).result == mav.MAV_RESULT_ACCEPTED
    status = m.recv_match(type="FENCE_STATUS", blocking=True, timeout=3)
    assert status is not None and status.breach_status == 0 and status.breach_count == 0
    s = m.recv_match(type="SYS_STATUS", blocking=True, timeout=3)
    assert s.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_GEOFENCE
    command(m, mav.MAV_CMD_DO_FENCE_ENABLE, 0)
    assert ack_for(m, mav.MAV_CMD_DO_FENCE_ENABLE).result == mav.MAV_RESULT_ACCEPTED
    command(m, mav.MAV_CMD_DO_FENCE_ENABLE, 3)
    assert ack_for(m, mav.MAV_CMD_DO_FENCE_ENABLE).result == mav.MAV_RESULT_FAILED

    # Refusals name the item and leave the stored fence as it was.
    two = square(n=2)
    mixed = square()
    mixed[2] = (INCL, G_INT, 5, *mixed[2][3:])
    nan = square()
    nan[1] = (INCL, G_INT, float("nan"), *nan[1][3:])
    wrong_frame = [(mav.MAV_CMD_NAV_RALLY_POINT, mav.MAV_FRAME_GLOBAL, 0.0, *HOME, 100.0)]
    cases = [
        (FENCE, two, mav.MAV_MISSION_INVALID_PARAM1, "item 0"),
        (FENCE, mixed, mav.MAV_MISSION_INVALID_PARAM1, "item 2"),
        (FENCE, nan, mav.MAV_MISSION_INVALID_PARAM1, "item 1"),
        (FENCE, square(n=3)[:2] + [(mav.MAV_CMD_NAV_WAYPOINT, G_INT, 0, *HOME, 0.0)], mav.MAV_MISSION_UNSUPPORTED, "item 2"),
        (RALLY, wrong_frame, mav.MAV_MISSION_UNSUPPORTED_FRAME, "item 0"),
    ]
    for mission_type, items, code, named in cases:
        result, texts = upload(m, mission_type, items)
        assert result == code, (items, result, texts)
        assert any(named in t for t in texts), (items, texts)
    assert download(m, FENCE) == as_sent(fence)

    # An empty rally upload (what mission_raw import scripts send) is accepted and clears.
    assert upload(m, RALLY, [])[0] == mav.MAV_MISSION_ACCEPTED
    assert download(m, RALLY) == []
    m.mav.mission_clear_all_send(1, 1, FENCE)
    a = m.recv_match(type="MISSION_ACK", blocking=True, timeout=3)
    assert a.type == mav.MAV_MISSION_ACCEPTED and a.mission_type == FENCE
    assert download(m, FENCE) == []
    command(m, mav.MAV_CMD_DO_FENCE_ENABLE, 1)
    assert ack_for(m, mav.MAV_CMD_DO_FENCE_ENABLE).result == mav.MAV_RESULT_FAILED, "nothing present to enable"
