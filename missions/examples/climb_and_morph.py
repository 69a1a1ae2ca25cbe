#!/usr/bin/env python3
"""Climb 100 m in GUIDED, then extend the wing to full span (xi = 1), with pymavlink.

Start the vehicle first:   cargo run --release -- serve
then:                      python3 missions/examples/climb_and_morph.py

It listens where `morphsim serve` sends telemetry (udpin:127.0.0.1:14550 by
default) and exits 0 once the aircraft has climbed and morphed, 1 on a timeout.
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink connection string")
    ap.add_argument("--climb", type=float, default=100.0, help="climb, m")
    ap.add_argument("--timeout", type=float, default=600.0, help="give up after this many wall-clock seconds")
    args = ap.parse_args()

    m = mavutil.mavlink_connection(args.connect, source_system=255, source_component=190)
    m.wait_heartbeat(timeout=30)
    print(f"connected to system {m.target_system}, mode {m.flightmode}")

    m.set_mode("GUIDED")
    pos = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=5)
    target = pos.alt / 1000.0 + args.climb
    m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_DO_CHANGE_ALTITUDE, 0,
                            target, mav.MAV_FRAME_GLOBAL, 0, 0, 0, 0, 0)
    if wait_ack(m, mav.MAV_CMD_DO_CHANGE_ALTITUDE) != mav.MAV_RESULT_ACCEPTED:
        sys.exit("altitude command refused")
    print(f"climbing to {target:.0f} m")

    deadline = time.time() + args.timeout
    settled_since = None
    while True:
        pos = m.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=5)
        if time.time() > deadline:
            sys.exit("timed out climbing")
        if pos is None:
            continue
        alt, t = pos.alt / 1000.0, pos.time_boot_ms / 1000.0
        if abs(alt - target) < 1.0:
            settled_since = settled_since if settled_since is not None else t
            if t - settled_since > 5.0:
                break
        else:
            settled_since = None
    print(f"level at {alt:.1f} m")

    # DO_SET_ACTUATOR: actuator 1 in [-1, 1] maps to xi in [0, 1]; NaN leaves the others alone.
    nan = math.nan
    m.mav.command_long_send(m.target_system, m.target_component, mav.MAV_CMD_DO_SET_ACTUATOR, 0,
                            1.0, nan, nan, nan, nan, nan, 0)
    if wait_ack(m, mav.MAV_CMD_DO_SET_ACTUATOR) != mav.MAV_RESULT_ACCEPTED:
        sys.exit("morph command refused")
    worst = 0.0
    xi = 0.0
    while xi < 1.0 - 1e-6:  # the actuator ends exactly at full span
        msg = m.recv_match(type=["NAMED_VALUE_FLOAT", "GLOBAL_POSITION_INT"], blocking=True, timeout=5)
        if time.time() > deadline:
            sys.exit("timed out morphing")
        if msg is None:
            continue
        if msg.get_type() == "NAMED_VALUE_FLOAT" and msg.name == "XI":
            xi = msg.value
        elif msg.get_type() == "GLOBAL_POSITION_INT":
            worst = max(worst, abs(msg.alt / 1000.0 - target))
    print(f"morphed to xi = {xi:.3f}; altitude stayed within {worst:.2f} m of {target:.0f} m")


if __name__ == "__main__":
    main()
