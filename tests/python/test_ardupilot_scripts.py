"""Scripts written for ArduPlane SITL, unchanged: a takeoff-and-landing mission keeps
its NAV_TAKEOFF, DO_LAND_START and NAV_LAND through MAVProxy's `wp save` / `wp load`
and dronekit's export / import, the re-uploaded mission flies from the runway to a
stop, and the flight's texts are ArduPlane's, in ArduPlane's order, with no warning."""

import math
import re
import sys
import time
from pathlib import Path

from pymavlink import mavutil

from test_landing import HOME, HOME_ARG, Watch, north_of_home, parked
from test_mavproxy import Console
from test_pymavlink import command, connect

mav = mavutil.mavlink
SPEEDUP = "25"
TAKEOFF, LAND_START, LAND = mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_DO_LAND_START, mav.MAV_CMD_NAV_LAND


def write_mission(path):
    """QGC WPL 110: home, NAV_TAKEOFF to 50 m, a waypoint 2.5 km north at 50 m,
    DO_LAND_START, NAV_LAND back on the runway, 700 m north of home, landing south
    (altitudes above home)."""
    wp_lat, wp_lon = north_of_home(2500.0)
    land_lat, land_lon = north_of_home(700.0)
    rows = [
        (0, 1, 0, 16, 0, 0, 0, 0, HOME[0], HOME[1], HOME[2]),
        (1, 0, 3, TAKEOFF, 0, 0, 0, 0, 0, 0, 50),
        (2, 0, 3, 16, 0, 100, 0, 0, wp_lat, wp_lon, 50),
        (3, 0, 0, LAND_START, 0, 0, 0, 0, 0, 0, 0),
        (4, 0, 3, LAND, 0, 0, 0, 0, land_lat, land_lon, 0),
    ]
    lines = ["QGC WPL 110"] + ["\t".join(str(v) for v in row) + "\t1" for row in rows]
    path.write_text("\n".join(lines) + "\n")


def wpl_rows(path):
    """Frame, command, p1-p4, x, y, z of each item after home."""
    return [[float(v) for v in line.split("\t")[2:11]] for line in path.read_text().splitlines()[2:]]


def same_rows(a, b):
    return len(a) == len(b) and all(
        math.isclose(x, y, abs_tol=1e-6) or (math.isnan(x) and math.isnan(y)) for ra, rb in zip(a, b) for x, y in zip(ra, rb)
    )


def wait_count(console, pattern, n, timeout):
    """Waits until `pattern` has appeared `n` times in the console's output."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        if len(re.findall(pattern, console.output)) >= n:
            return True
        time.sleep(0.1)
    return False


def masked(text):
    """The text with its numbers as N, so that a flight's figures do not matter."""
    return re.sub(r"-?\d+(\.\d+)?", "N", text)


# ArduPlane's texts for this flight, in order (../shared/ardupilot-plane-side-by-side.md
# part c, the same mission shape: upload, arm, AUTO from the runway, NAV_TAKEOFF,
# waypoints, DO_LAND_START, NAV_LAND, auto disarm, the pre-arm text), numbers masked, from the arm
# that succeeds: the first is refused with ArduPlane's "Arm: DO_LAND_START set and
# RTL_AUTOLAND disabled" until RTL_AUTOLAND is set, here as there.
ARDUPLANE = [
    "Flight plan received",
    "Throttle armed",
    "Mission: N Takeoff",
    "Takeoff complete at Nm",
    "Mission: N WP",
    "Reached waypoint #N dist Nm",
    "Mission: N LandStart",
    "Mission: N Land",
    "Landing approach start at Nm",
    "Landing glide slope N degrees",
    "Flare Nm sink=N speed=N dist=N",
    "Auto disarmed",
    "Distance from LAND point=Nm",
    # Landed in the landing sequence with no takeoff next: no re-arm.
    "PreArm: In landing sequence",
]
# What morphsim says besides, each INFO: the takeoff's plan (ArduPlane says it in
# TAKEOFF mode), the liftoff and its level-off, and the touchdown (ArduPlane SITL
# says "SIM Hit ground at N m/s").
MORPHSIM_ALSO = {
    "Takeoff to Nm heading N deg",
    "Liftoff at N m/s after N m roll",
    "Takeoff level-off starting at Nm",
    "Touchdown: sink N m/s at N m/s",
    "Landed Nm from aim, N right, sink Nm/s",
}


def test_takeoff_land_mission_survives_mavproxy_wp_save_load_and_flies_with_arduplanes_texts(start_server, tmp_path):
    server = start_server("--start", "ground", "--home", HOME_ARG, "--speedup", SPEEDUP)
    sent, saved, again = tmp_path / "mission.waypoints", tmp_path / "saved.waypoints", tmp_path / "again.waypoints"
    write_mission(sent)
    mavproxy = Path(sys.executable).parent / "mavproxy.py"
    console = Console([sys.executable, str(mavproxy), f"--master=udpin:127.0.0.1:{server.out_port}", "--nowait"], cwd=tmp_path)
    try:
        assert console.wait_for("online system 1", 20), console.output
        # MAVProxy fetches the parameters first; the mission after them.
        assert console.wait_for(r"Saved \d+ parameters", 30), console.output
        console.send(f"wp load {sent}")
        assert wait_count(console, "Flight plan received", 1, 20), console.output
        console.send(f"wp save {saved}")
        assert wait_count(console, f"Saved 5 waypoints to {re.escape(str(saved))}", 1, 20), console.output
        assert same_rows(wpl_rows(saved), wpl_rows(sent)), (wpl_rows(saved), wpl_rows(sent))
        # The saved file loaded back comes back the same again.
        console.send(f"wp load {saved}")
        # MAVProxy prints a text repeated within 2 s once: the second upload shows by its count.
        assert wait_count(console, "Sent all 5 waypoints", 2, 20), console.output
        time.sleep(1.0)
        console.send(f"wp save {again}")
        assert wait_count(console, f"Saved 5 waypoints to {re.escape(str(again))}", 1, 20), console.output
        assert same_rows(wpl_rows(again), wpl_rows(sent)), (wpl_rows(again), wpl_rows(sent))
    finally:
        console.close()
    assert [int(r[1]) for r in wpl_rows(again)] == [TAKEOFF, 16, LAND_START, LAND]

    # The re-uploaded mission flies: arm on the runway, AUTO, to a stop, disarmed.
    m = connect(server)
    m.mav.param_set_send(m.target_system, m.target_component, b"LAND_DISARMDELAY", 3.0, mav.MAV_PARAM_TYPE_INT8)
    w = Watch(m)
    try:
        assert w.standing(), w.landed
        command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert w.until(lambda: w.said("Arm: DO_LAND_START set and RTL_AUTOLAND disabled"), 5), w.texts
        m.mav.param_set_send(m.target_system, m.target_component, b"RTL_AUTOLAND", 2.0, mav.MAV_PARAM_TYPE_INT8)
        time.sleep(0.5)
        w.severe.clear()
        # The first text of the flight is the last upload's, which came before it.
        w.severe.append((mav.MAV_SEVERITY_INFO, "Flight plan received"))
        command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert w.until(lambda: w.said("Throttle armed"), 5), w.texts
        command(m, mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 10)  # AUTO
        assert w.until(lambda: w.said("Distance from LAND point="), 60), (w.texts, server.log())
        assert w.until(lambda: parked(w), 10), (w.texts, w.landed, w.heartbeat)
        assert w.until(lambda: w.said("PreArm: In landing sequence"), 10), w.texts
    finally:
        w.close()
    texts = [masked(t) for _, t in w.severe]
    assert [t for t in texts if t not in MORPHSIM_ALSO] == ARDUPLANE, w.severe
    # From the arm to the disarm nothing is a warning; after it, the pre-arm text is
    # CRITICAL, as ArduPlane's check_failed sends it (and its SITL does here).
    flight = w.severe[: next(i for i, (_, t) in enumerate(w.severe) if t.startswith("PreArm: "))]
    alarms = [(s, t) for s, t in flight if s <= mav.MAV_SEVERITY_WARNING]
    assert not alarms, alarms


def test_dronekit_mission_export_and_import_keeps_every_item(start_server):
    from dronekit import Command, connect as dk_connect

    server = start_server("--start", "ground", "--home", HOME_ARG, "--speedup", SPEEDUP)
    vehicle = dk_connect(f"udpin:127.0.0.1:{server.out_port}", wait_ready=True, timeout=60, heartbeat_timeout=30)
    try:
        wp_lat, wp_lon = north_of_home(2500.0)
        land_lat, land_lon = north_of_home(3800.0)
        rel = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT
        planned = [
            (rel, TAKEOFF, 0, 0, 0, 0, 0.0, 0.0, 50.0),
            (rel, 16, 0, 100, 0, 0, wp_lat, wp_lon, 50.0),
            (mav.MAV_FRAME_GLOBAL, LAND_START, 0, 0, 0, 0, 0.0, 0.0, 0.0),
            (rel, LAND, 0, 0, 0, 0, land_lat, land_lon, 0.0),
        ]

        def upload(items):
            # clear() keeps the vehicle's home as item 0 once a download has fetched it.
            cmds = vehicle.commands
            cmds.download()
            cmds.wait_ready()
            cmds.clear()
            for frame, c, p1, p2, p3, p4, x, y, z in items:
                cmds.add(Command(0, 0, 0, frame, c, 0, 1, p1, p2, p3, p4, x, y, z))
            cmds.upload()

        def export():
            # dronekit's mission_import_export example: download, then every command after home.
            cmds = vehicle.commands
            cmds.download()
            cmds.wait_ready()
            return [(c.frame, c.command, c.param1, c.param2, c.param3, c.param4, c.x, c.y, c.z) for c in cmds]

        upload(planned)
        exported = export()
        upload(exported)
        imported = export()
    finally:
        vehicle.close()

    def same(a, b):
        # dronekit sends and reads MISSION_ITEM: degrees as float32 (about 0.5 m).
        return len(a) == len(b) and all(
            math.isclose(float(x), float(y), abs_tol=1e-5) for ra, rb in zip(a, b) for x, y in zip(ra, rb)
        )

    assert same(exported, planned), exported
    assert same(imported, planned), imported
