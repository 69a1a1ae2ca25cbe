"""The MAVLink mission protocol against `morphsim serve`, with the clients users have:
pymavlink (its `mavwp` loader with MISSION_ITEM, and hand-rolled MISSION_ITEM_INT)
and MAVSDK's `mission_raw`. Under the ArduPilot identity item 0 is home."""

import asyncio
import math
import time

from pymavlink import mavutil, mavwp

from conftest import ROOT
from test_mavsdk import session
from test_pymavlink import connect

mav = mavutil.mavlink
WAYPOINTS = ROOT / "missions" / "examples" / "rectangle.waypoints"
HOME = (47.397742, 8.545594, 488.0)


def upload(m, items, timeout=5):
    """Uploads `items` (MISSION_ITEM or MISSION_ITEM_INT messages, item 0 = home) the
    way a script does; returns the MISSION_ACK type, the request types seen and the
    STATUSTEXT received meanwhile (a refusal's reason comes just before its ACK)."""
    m.mav.mission_count_send(m.target_system, m.target_component, len(items))
    seen, text = [], ""
    types = ["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK", "STATUSTEXT"]
    deadline = time.time() + timeout
    while time.time() < deadline:
        msg = m.recv_match(type=types, blocking=True, timeout=1)
        if msg is None:
            continue
        if msg.get_type() == "STATUSTEXT":
            text += msg.text
        elif msg.get_type() == "MISSION_ACK":
            return msg.type, seen, text
        else:
            seen.append(msg.get_type())
            m.mav.send(items[msg.seq])
    return None, seen, text


def download(m, use_int, timeout=5):
    """MISSION_REQUEST_LIST, then every item with MISSION_REQUEST_INT or MISSION_REQUEST."""
    m.mav.mission_request_list_send(m.target_system, m.target_component)
    count = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=timeout)
    assert count is not None, "no MISSION_COUNT"
    items = []
    want = "MISSION_ITEM_INT" if use_int else "MISSION_ITEM"
    for seq in range(count.count):
        if use_int:
            m.mav.mission_request_int_send(m.target_system, m.target_component, seq)
        else:
            m.mav.mission_request_send(m.target_system, m.target_component, seq)
        item = None
        deadline = time.time() + timeout
        while item is None and time.time() < deadline:
            msg = m.recv_match(type=want, blocking=True, timeout=1)
            if msg is not None and msg.seq == seq:
                item = msg
        assert item is not None, f"no {want} {seq}"
        items.append(item)
    m.mav.mission_ack_send(m.target_system, m.target_component, mav.MAV_MISSION_ACCEPTED)
    return items


def same_item(sent, got):
    """Command, frame (an _INT frame as its non-INT twin), p1-p4 (NaN as NaN), x, y, z."""
    twin = {mav.MAV_FRAME_GLOBAL_INT: mav.MAV_FRAME_GLOBAL, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mav.MAV_FRAME_GLOBAL_RELATIVE_ALT}
    def same(a, b):
        return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-6)
    return (
        got.command == sent.command
        and got.frame == twin.get(sent.frame, sent.frame)
        and all(same(getattr(sent, f), getattr(got, f)) for f in ("param1", "param2", "param3", "param4", "z"))
        and same(float(sent.x), float(got.x)) and same(float(sent.y), float(got.y))
    )


def item_int(m, seq, command, frame, p1=0.0, p2=0.0, p3=0.0, p4=0.0, lat=0.0, lon=0.0, alt=0.0):
    positional = frame != mav.MAV_FRAME_MISSION
    x = int(round(lat * 1e7)) if positional else int(lat)
    y = int(round(lon * 1e7)) if positional else int(lon)
    return m.mav.mission_item_int_encode(
        m.target_system, m.target_component, seq, frame, command, 0, 1, p1, p2, p3, p4, x, y, alt
    )


def circuit_int(m):
    nan = float("nan")
    rel = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    return [
        item_int(m, 0, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL, lat=HOME[0], lon=HOME[1], alt=HOME[2]),
        item_int(m, 1, mav.MAV_CMD_NAV_WAYPOINT, rel, p2=80.0, p4=nan, lat=47.4067, lon=8.5456, alt=4512.0),
        item_int(m, 2, mav.MAV_CMD_DO_CHANGE_SPEED, mav.MAV_FRAME_MISSION, p1=0.0, p2=45.0, p3=-1.0),
        item_int(m, 3, mav.MAV_CMD_DO_SET_ACTUATOR, mav.MAV_FRAME_MISSION, p1=1.0, p2=nan, p3=nan, p4=nan),
        item_int(m, 4, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL_INT, p2=80.0, lat=47.4067, lon=8.5721, alt=5100.0),
        item_int(m, 5, mav.MAV_CMD_DO_JUMP, mav.MAV_FRAME_MISSION, p1=1.0, p2=2.0),
    ]


def test_pymavlink_mavwp_file_upload_and_float_download(server):
    m = connect(server)
    loader = mavwp.MAVWPLoader(target_system=m.target_system, target_component=m.target_component)
    assert loader.load(str(WAYPOINTS)) == 9, "home and 8 items"
    result, requests, _ = upload(m, [loader.wp(i) for i in range(loader.count())])
    assert result == mav.MAV_MISSION_ACCEPTED
    assert set(requests) == {"MISSION_REQUEST"}, "ArduPilot asks with MISSION_REQUEST"
    down = download(m, use_int=False)
    assert len(down) == 9
    assert math.isclose(down[0].x, HOME[0], abs_tol=1e-5) and down[0].z == HOME[2]
    for i in range(1, 9):
        # Every item as uploaded: command, frame (relative stays relative), altitude, params.
        assert same_item(loader.wp(i), down[i]), (i, loader.wp(i), down[i])
    assert down[4].param1 == 1.0, "the morph item: xi = 1"
    cur = m.recv_match(type="MISSION_CURRENT", blocking=True, timeout=3)
    assert cur is not None and cur.seq == 1 and cur.total == 8


def test_pymavlink_mission_item_int_round_trip_and_bad_missions(server):
    m = connect(server)
    good = circuit_int(m)
    result, _, _ = upload(m, good)
    assert result == mav.MAV_MISSION_ACCEPTED, "NaN yaw is allowed"
    down = download(m, use_int=True)
    for i in range(1, len(good)):
        assert same_item(good[i], down[i]), (i, good[i], down[i])
    assert down[1].frame == mav.MAV_FRAME_GLOBAL_RELATIVE_ALT and down[1].z == 4512.0, "6 comes back as 3"

    high = list(good)
    high[4] = item_int(m, 4, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL, lat=47.4, lon=8.55, alt=35000.0)
    land = list(good)
    land[4] = item_int(m, 4, mav.MAV_CMD_NAV_VTOL_LAND, mav.MAV_FRAME_GLOBAL, lat=47.4, lon=8.55, alt=0.0)  # no VTOL here
    nan_lat = list(good)
    nan_lat[1] = m.mav.mission_item_encode(
        m.target_system, m.target_component, 1, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_WAYPOINT,
        0, 1, 0, 80, 0, 0, float("nan"), 8.55, 5000.0,
    )
    for items, code, words in [
        (high, mav.MAV_MISSION_INVALID_PARAM7, ["item 4", "altitude 35000"]),
        (land, mav.MAV_MISSION_UNSUPPORTED, ["item 4", "command 85"]),
        (nan_lat, mav.MAV_MISSION_INVALID_PARAM5_X, ["item 1", "latitude"]),
    ]:
        result, _, text = upload(m, items)
        assert result == code, words
        assert all(w in text for w in words), text
        kept = download(m, use_int=True)
        assert len(kept) == 6 and kept[4].z == 5100.0, "the previous mission stays"


def test_mavsdk_mission_raw_upload_and_download(server):
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.plugins.mission_raw import MissionItem

    def item(seq, command, frame, p=(0.0, 0.0, 0.0, 0.0), x=0, y=0, z=0.0):
        return MissionItem(seq, frame, command, 1 if seq == 0 else 0, 1, *p, x, y, z, 0)

    async def main():
        mavsdk, system = await session(server)
        try:
            raw = MissionRawAsync(system)
            items = [
                item(0, 16, 0, x=473977420, y=85455940, z=488.0),
                item(1, 16, 3, (0.0, 80.0, 0.0, 0.0), x=474067000, y=85456000, z=4512.0),
                item(2, 178, 2, (0.0, 45.0, -1.0, 0.0)),
                item(3, 183, 2, (9.0, 2000.0, 0.0, 0.0)),
                item(4, 16, 0, (0.0, 80.0, 0.0, 0.0), x=474067000, y=85721000, z=5100.0),
            ]
            await raw.upload_mission(items)
            down = await raw.download_mission()
            assert len(down) == 5
            assert (down[0].x, down[0].y) == (473977420, 85455940)
            assert [d.command for d in down] == [16, 16, 178, 183, 16], "every item as uploaded"
            assert down[1].z == 4512.0 and down[1].frame == 3, "relative stays relative"
            assert (down[3].param1, down[3].param2) == (9.0, 2000.0), "the servo morph as sent"
            assert (down[4].x, down[4].y, down[4].z) == (474067000, 85721000, 5100.0)
        finally:
            mavsdk.destroy()

    asyncio.run(main())


def test_serve_loads_the_mission_of_a_plan_file(start_server):
    server = start_server("--scenario", str(ROOT / "missions" / "examples" / "rectangle.plan"))
    m = connect(server)
    down = download(m, use_int=True)
    assert len(down) == 9, "home and the 8 items of the plan"
    assert (down[0].x, down[0].y, down[0].z) == (473977420, 85455940, 488.0), "planned home is item 0"
    assert down[1].z == 5000.0 and down[7].command == mav.MAV_CMD_DO_JUMP and down[7].param1 == 1.0


def test_mavsdk_mission_raw_flies_4_of_4_then_rtl_as_arduplane(start_server):
    """A `mission_raw` plan with home at seq 0 (the workaround for the `mission`
    plugin's lost first item): all four waypoints are flown, MISSION_CURRENT says COMPLETE and
    the mode becomes RTL with ArduPlane's text. MAVSDK counts home in its progress."""
    import threading

    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.mission_raw import MissionItem
    from mavsdk.plugins.telemetry import FlightMode

    from conftest import free_udp_port

    watch_port = free_udp_port()
    server = start_server("--speedup", "10", "--out", f"127.0.0.1:{watch_port}")
    watcher = mavutil.mavlink_connection(f"udpin:127.0.0.1:{watch_port}", source_system=254)
    texts, stop = [], threading.Event()

    def collect():
        while not stop.is_set():
            msg = watcher.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
            if msg is not None:
                texts.append(msg.text)

    reader = threading.Thread(target=collect, daemon=True)
    reader.start()

    def wp(seq, north_m, east_m):
        lat = HOME[0] + north_m / 111_320.0
        lon = HOME[1] + east_m / (111_320.0 * math.cos(math.radians(HOME[0])))
        return MissionItem(seq, 3, 16, 0, 1, 0.0, 0.0, 0.0, float("nan"),
                           int(round(lat * 1e7)), int(round(lon * 1e7)), 4512.0, 0)

    async def main():
        mavsdk, system = await session(server)
        try:
            raw = MissionRawAsync(system)
            items = [MissionItem(0, 0, 16, 1, 1, 0.0, 0.0, 0.0, 0.0, 473977420, 85455940, 488.0, 0)]
            items += [wp(1, 900, 0), wp(2, 1800, 0), wp(3, 1800, 900), wp(4, 900, 900)]
            await raw.upload_mission(items)
            progress = []

            async def until_done():
                async for p in raw.subscribe_mission_progress():
                    progress.append((p.current, p.total))
                    if p.total > 0 and p.current == p.total:
                        return

            await raw.start_mission()
            await asyncio.wait_for(until_done(), 120)
            telemetry = TelemetryAsync(system)
            mode = None
            for _ in range(40):
                mode = await asyncio.wait_for(telemetry.subscribe_flight_mode().__anext__(), 5)
                if mode == FlightMode.RETURN_TO_LAUNCH:
                    break
            return progress, mode
        finally:
            mavsdk.destroy()

    progress, mode = asyncio.run(main())
    # MAVSDK counts home among the items: the four waypoints done is 5 of 5, its "finished".
    assert progress[-1] == (5, 5), progress
    assert mode == FlightMode.RETURN_TO_LAUNCH, (mode, progress)
    stop.set()
    reader.join()
    assert "Mission complete, changing mode to RTL" in texts, texts
    cur = watcher.recv_match(type="MISSION_CURRENT", blocking=True, timeout=3)
    assert cur is not None and cur.mission_state == mav.MISSION_STATE_COMPLETE and cur.seq == 4, cur


def test_mavsdk_mission_plugin_loses_item_0_with_a_warning_naming_it(start_server):
    """MAVSDK's `mission` plugin puts its first item at seq 0, which ArduPilot's rule
    gives to home: stored as ArduPlane stores it (home, then items 2-4), with a
    WARNING naming the lost item; the rest is flown and MAVSDK sees it finished."""
    import threading

    from mavsdk.asyncio.plugins.mission import MissionAsync
    from mavsdk.plugins.mission import MissionItem, MissionPlan

    from conftest import free_udp_port

    watch_port = free_udp_port()
    server = start_server("--speedup", "10", "--out", f"127.0.0.1:{watch_port}")
    watcher = mavutil.mavlink_connection(f"udpin:127.0.0.1:{watch_port}", source_system=254)
    texts, stop = [], threading.Event()

    def collect():
        while not stop.is_set():
            msg = watcher.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
            if msg is not None:
                texts.append((msg.severity, msg.text))

    reader = threading.Thread(target=collect, daemon=True)
    reader.start()
    nan = float("nan")

    def item(north_m, east_m):
        lat = HOME[0] + north_m / 111_320.0
        lon = HOME[1] + east_m / (111_320.0 * math.cos(math.radians(HOME[0])))
        return MissionItem(lat, lon, 4512.0, nan, True, nan, nan, MissionItem.CameraAction.NONE,
                           nan, nan, nan, nan, nan, MissionItem.VehicleAction.NONE)

    async def main():
        mavsdk, system = await session(server)
        try:
            mission = MissionAsync(system)
            await mission.upload_mission(MissionPlan([item(900, 0), item(1800, 0), item(1800, 900), item(900, 900)]))
            await mission.start_mission()
            deadline = time.time() + 60
            while not await mission.is_mission_finished():
                assert time.time() < deadline, "MAVSDK never saw the mission finished"
                await asyncio.sleep(0.5)
        finally:
            mavsdk.destroy()

    asyncio.run(main())
    stop.set()
    reader.join()
    lost = [t for sev, t in texts if sev == mav.MAV_SEVERITY_WARNING and "Item 0" in t]
    assert lost and "cmd 16" in lost[0] and "899 m" in lost[0], texts
    assert any("mission_raw" in t for _, t in texts), texts
    m = connect(server)
    down = download(m, use_int=True)
    assert len(down) == 4, "home and the plan's items 2-4"
    assert (down[0].x, down[0].y) == (473977420, 85455940)
