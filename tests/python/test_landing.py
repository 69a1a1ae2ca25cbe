"""Ground to ground with real clients, each asserted on the flight and ending on
the runway, stopped, disarmed:
- pymavlink under the ArduPlane identity: arm, TAKEOFF mode, AUTO with a mission
  ending in NAV_LAND;
- the gRPC MAVSDK-Python (`mavsdk<4`, as `mavsdk_grpc`) under the generic
  identity: arm, takeoff(), goto_location(), land(), its usual calls unchanged;
- a QGroundControl plane .plan (NAV_TAKEOFF, waypoints, NAV_LAND) served and
  flown from the ground.
"""
import asyncio
import math
import socket
import threading
import time

from pymavlink import mavutil

from conftest import ROOT
from test_missions import item_int, upload
from test_pymavlink import command, connect

mav = mavutil.mavlink
HOME = (47.397742, 8.545594, 488.0)
HOME_ARG = "47.397742,8.545594,488,0"


def north_of_home(north_m):
    return HOME[0] + math.degrees(north_m / 6_370_064.0), HOME[1]


class Watch:
    """Collects STATUSTEXT (`texts`, and with their severities `severe`), the
    EXTENDED_SYS_STATE landed states (each change once) and the last HEARTBEAT of
    the vehicle on a pymavlink link, in a thread."""

    def __init__(self, m):
        self.m, self.texts, self.severe, self.landed, self.heartbeat = m, [], [], [], None
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        while not self.stop.is_set():
            msg = self.m.recv_match(type=["STATUSTEXT", "EXTENDED_SYS_STATE", "HEARTBEAT"], blocking=True, timeout=0.2)
            if msg is None:
                continue
            t = msg.get_type()
            if t == "STATUSTEXT":
                self.texts.append(msg.text)
                self.severe.append((msg.severity, msg.text))
            elif t == "EXTENDED_SYS_STATE":
                if not self.landed or self.landed[-1] != msg.landed_state:
                    self.landed.append(msg.landed_state)
            elif msg.get_srcSystem() == self.m.target_system:
                self.heartbeat = msg

    def standing(self, timeout=5):
        """Waits until the first landed state has come in: ON_GROUND before the takeoff
        is commanded (the vehicle answers at once, sooner than the next stream message)."""
        return self.until(lambda: self.landed[:1] == [mav.MAV_LANDED_STATE_ON_GROUND], timeout)

    def said(self, start):
        return any(t.startswith(start) for t in self.texts)

    def until(self, pred, timeout):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if pred():
                return True
            time.sleep(0.05)
        return False

    def close(self):
        self.stop.set()
        self.thread.join()


def latest_position(m, seconds=1.0):
    """The newest GLOBAL_POSITION_INT after draining what queued up meanwhile."""
    last, deadline = None, time.time() + seconds
    while time.time() < deadline:
        msg = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.2)
        last = msg or last
    return last


def parked(w):
    """Disarmed, STANDBY and ON_GROUND, all three together."""
    hb = w.heartbeat
    return (
        hb is not None
        and not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
        and hb.system_status == mav.MAV_STATE_STANDBY
        and w.landed[-1:] == [mav.MAV_LANDED_STATE_ON_GROUND]
    )


def test_pymavlink_arm_takeoff_mode_then_auto_to_nav_land(start_server):
    server = start_server("--start", "ground", "--home", HOME_ARG, "--speedup", "25")
    m = connect(server)
    m.mav.param_set_send(m.target_system, m.target_component, b"LAND_DISARMDELAY", 3.0, mav.MAV_PARAM_TYPE_INT8)
    rel = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    wp_lat, wp_lon = north_of_home(2500.0)
    land_lat, land_lon = north_of_home(3800.0)
    items = [
        item_int(m, 0, mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_FRAME_GLOBAL, lat=HOME[0], lon=HOME[1], alt=HOME[2]),
        item_int(m, 1, mav.MAV_CMD_NAV_TAKEOFF, rel, p1=0.0, alt=50.0),
        item_int(m, 2, mav.MAV_CMD_NAV_WAYPOINT, rel, p2=100.0, lat=wp_lat, lon=wp_lon, alt=50.0),
        item_int(m, 3, mav.MAV_CMD_NAV_LAND, rel, lat=land_lat, lon=land_lon, alt=0.0),
    ]
    result, _, text = upload(m, items)
    assert result == mav.MAV_MISSION_ACCEPTED, text
    w = Watch(m)
    try:
        assert w.standing(), w.landed
        command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert w.until(lambda: w.said("Throttle armed"), 5), w.texts
        command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 13)  # TAKEOFF
        assert w.until(lambda: w.said("Takeoff level-off starting at"), 20), (w.texts, server.log())
        command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 10)  # AUTO
        assert w.until(lambda: w.said("Flare "), 20), (w.texts, server.log())
        assert w.until(lambda: parked(w), 10), (w.texts, w.landed, w.heartbeat)
    finally:
        w.close()
    assert w.landed == [
        mav.MAV_LANDED_STATE_ON_GROUND,
        mav.MAV_LANDED_STATE_TAKEOFF,
        mav.MAV_LANDED_STATE_IN_AIR,
        mav.MAV_LANDED_STATE_LANDING,
        mav.MAV_LANDED_STATE_ON_GROUND,
    ], w.landed
    landed = [t for t in w.texts if t.startswith("Landed ")]
    assert len(landed) == 1 and "m from aim" in landed[0], w.texts
    assert w.said("Auto disarmed") and w.said("Distance from LAND point="), w.texts
    assert not any("HARD LANDING" in t or "STALL" in t for t in w.texts), w.texts
    # On the runway, at rest.
    pos = latest_position(m)
    assert pos is not None and abs(pos.relative_alt) < 500 and abs(pos.vx) + abs(pos.vy) == 0, pos


def test_mavsdk_grpc_arm_takeoff_goto_land_under_the_generic_identity(start_server):
    from mavsdk_grpc import System

    from conftest import free_udp_port

    watch_port = free_udp_port()
    server = start_server(
        "--start", "ground", "--home", HOME_ARG, "--identity", "generic", "--speedup", "25",
        "--out", f"127.0.0.1:{watch_port}",
    )
    watcher = mavutil.mavlink_connection(f"udpin:127.0.0.1:{watch_port}", source_system=254)
    watcher.wait_heartbeat(timeout=10)
    watcher.mav.param_set_send(watcher.target_system, 1, b"LAND_DISARMDELAY", 3.0, mav.MAV_PARAM_TYPE_INT8)
    w = Watch(watcher)
    assert w.standing(), w.landed

    async def main():
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            grpc_port = s.getsockname()[1]
        drone = System(port=grpc_port)  # mavsdk_server on a free port: the tests run in parallel
        await drone.connect(system_address=f"udp://:{server.out_port}")
        async for state in drone.core.connection_state():
            if state.is_connected:
                break
        await drone.action.arm()
        await drone.action.set_takeoff_altitude(50.0)
        await drone.action.takeoff()
        async for in_air in drone.telemetry.in_air():
            if in_air:
                break
        async for pos in drone.telemetry.position():
            if pos.relative_altitude_m > 45.0:
                break
        # 1.5 km south-west of home at 60 m above it.
        lat = HOME[0] - 1500.0 / 111_320.0
        lon = HOME[1] - 500.0 / (111_320.0 * math.cos(math.radians(HOME[0])))
        await drone.action.goto_location(lat, lon, HOME[2] + 60.0, float("nan"))
        async for pos in drone.telemetry.position():
            if abs(pos.latitude_deg - lat) * 111_320.0 < 400.0:
                break
        await drone.action.land()
        saw_landing_in_air = False
        async for in_air in drone.telemetry.in_air():
            if in_air:
                saw_landing_in_air = True
            else:
                break
        async for armed in drone.telemetry.armed():
            if not armed:
                break
        return saw_landing_in_air

    try:
        try:
            flew = asyncio.run(asyncio.wait_for(main(), 60))
        except Exception as e:
            raise AssertionError(f"{e}: {w.texts}\n{server.log()}") from e
        assert flew, "in_air through the landing"
        assert w.until(lambda: parked(w), 5), (w.texts, w.landed, w.heartbeat)
    finally:
        w.close()
    assert w.landed[-2:] == [mav.MAV_LANDED_STATE_LANDING, mav.MAV_LANDED_STATE_ON_GROUND], w.landed
    assert mav.MAV_LANDED_STATE_TAKEOFF in w.landed and mav.MAV_LANDED_STATE_IN_AIR in w.landed, w.landed
    assert w.said("AUTOLAND: final approach") and w.said("Landed ") and w.said("Auto disarmed"), w.texts
    assert not any("HARD LANDING" in t or "STALL" in t for t in w.texts), w.texts


def test_qgc_plane_plan_flies_from_the_ground_to_a_stop_on_the_runway(start_server):
    plan = ROOT / "missions" / "examples" / "takeoff-land.plan"
    server = start_server("--scenario", str(plan), "--start", "ground", "--speedup", "25")
    m = connect(server)
    m.mav.param_set_send(m.target_system, m.target_component, b"LAND_DISARMDELAY", 3.0, mav.MAV_PARAM_TYPE_INT8)
    # The plan has a DO_LAND_START: ArduPlane arms with it only when RTL uses it.
    m.mav.param_set_send(m.target_system, m.target_component, b"RTL_AUTOLAND", 2.0, mav.MAV_PARAM_TYPE_INT8)
    w = Watch(m)
    try:
        assert w.standing(), w.landed
        command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert w.until(lambda: w.said("Throttle armed"), 5), w.texts
        command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 10)  # AUTO
        assert w.until(lambda: w.said("Flare "), 20), (w.texts, server.log())
        assert w.until(lambda: parked(w), 10), (w.texts, w.landed, w.heartbeat)
    finally:
        w.close()
    assert w.said("Takeoff complete") and w.said("Landed ") and w.said("Auto disarmed"), w.texts
    assert not any("HARD LANDING" in t or "STALL" in t for t in w.texts), w.texts
    pos = latest_position(m)
    assert pos is not None and abs(pos.relative_alt) < 500 and abs(pos.vx) + abs(pos.vy) == 0, pos
