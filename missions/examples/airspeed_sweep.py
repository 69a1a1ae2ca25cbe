#!/usr/bin/env python3
"""Sweep the airspeed setpoint on the long wing and print the trim the aircraft settles at.

Start the vehicle first:   cargo run --release -- serve
then:                      python3 missions/examples/airspeed_sweep.py

Extends the wing (xi = 1, which lowers the stall speed), then flies each
airspeed in turn in GUIDED and prints airspeed, pitch and throttle once it has
settled: the long wing's speed polar, measured by flying it.
"""

import argparse
import math
import sys
import time

from pymavlink import mavutil

mav = mavutil.mavlink


def wait_ack(m, cmd, timeout=5):
    deadline = time.time() + timeout
    while time.time() < deadline:
        ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if ack is not None and ack.command == cmd:
            return ack.result
    return None


def settle(m, target, deadline, tol=0.3, hold_s=8.0):
    """Waits until VFR_HUD airspeed has stayed within tol of target for hold_s (sim time)."""
    since = None
    while True:
        hud = m.recv_match(type="VFR_HUD", blocking=True, timeout=5)
        if time.time() > deadline:
            sys.exit(f"timed out settling at {target} m/s")
        if hud is None:
            continue
        t = m.messages["SYSTEM_TIME"].time_boot_ms / 1000.0 if "SYSTEM_TIME" in m.messages else time.time()
        if abs(hud.airspeed - target) < tol:
            since = since if since is not None else t
            if t - since >= hold_s:
                return hud
        else:
            since = None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink connection string")
    ap.add_argument("--speeds", default="34,38,42,46,50", help="airspeeds to fly, m/s")
    ap.add_argument("--timeout", type=float, default=900.0, help="give up after this many wall-clock seconds")
    args = ap.parse_args()
    speeds = [float(s) for s in args.speeds.split(",")]

    m = mavutil.mavlink_connection(args.connect, source_system=255, source_component=190)
    m.wait_heartbeat(timeout=30)
    m.set_mode("GUIDED")
    deadline = time.time() + args.timeout

    nan = math.nan
    m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_DO_SET_ACTUATOR, 0,
                            1.0, nan, nan, nan, nan, nan, 0)
    if wait_ack(m, mav.MAV_CMD_DO_SET_ACTUATOR) != mav.MAV_RESULT_ACCEPTED:
        sys.exit("morph command refused")
    xi = 0.0
    while xi < 0.999:
        v = m.recv_match(type="NAMED_VALUE_FLOAT", blocking=True, timeout=5)
        if time.time() > deadline:
            sys.exit("timed out morphing")
        if v is not None and v.name == "XI":
            xi = v.value
    print("xi = 1 (full span)")
    print(f"{'airspeed_mps':>12} {'pitch_deg':>10} {'throttle_pct':>12}")
    for speed in speeds:
        m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_DO_CHANGE_SPEED, 0,
                                0, speed, -1, 0, 0, 0, 0)
        result = wait_ack(m, mav.MAV_CMD_DO_CHANGE_SPEED)
        if result != mav.MAV_RESULT_ACCEPTED:
            print(f"{speed:>12.1f} refused (result {result})")
            continue
        hud = settle(m, speed, deadline)
        att = m.recv_match(type="ATTITUDE", blocking=True, timeout=5)
        print(f"{hud.airspeed:>12.2f} {math.degrees(att.pitch):>10.2f} {hud.throttle:>12d}")


if __name__ == "__main__":
    main()
