#!/usr/bin/env python3
"""Reruns round 3 of the attacks on `morphsim` (tests/attacks.rs and the bridge's
tests/tests/cross/attacks_bridge.rs, rebuild_acks.rs) and writes what each measured into
docs/hardening.md, between `<!-- begin attacks -->` and `<!-- end attacks -->`.

    python3 scripts/attacks.py            # run the attacks, write the table
    python3 scripts/attacks.py --check    # the table lists every attack (no rerun)

The figures are those of the tests' own build (CI's debug build) on this machine; the
tests assert the bounds, the table says what was measured.
"""

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "hardening.md"
BEGIN, END = "<!-- begin attacks -->\n", "<!-- end attacks -->"

# (row, the attack, the test that reruns it)
ATTACKS = [
    (1, "`serve 2>&1 \\| sleep 3600` (a stderr nobody reads) and refused commands from 64 peers", "tests/attacks.rs a_stderr_nobody_reads_stops_neither_the_flight_nor_sigterm"),
    (2, "RC_CHANNELS_OVERRIDE and MANUAL_CONTROL from sysid 77, SYSID_MYGCS 255", "attacks_bridge.rs sticks_from_another_system_id_fly_nothing"),
    (3, "30 writes/s of CTRL_Q_V from another peer while the operator sets CTRL_TYPE; a burst of 100 writes", "rebuild_acks.rs a_stream_of_writes_cannot_starve_a_controller_switch, a_burst_of_writes_is_answered_once_each"),
    (4, "the vehicle's own frames, unsigned and signed, bounced back from 20 sockets", "attacks_bridge.rs echoes_of_the_vehicles_own_frames_make_no_peer"),
    (5, "a flood of refused PARAM_SETs from sysid 77", "attacks_bridge.rs a_flood_of_refused_param_sets_reaches_no_bystander"),
    (6, "`sweep` with three 1000-value axes", "tests/attacks.rs a_sweep_of_a_billion_flights_is_refused_before_it_is_built"),
    (7, "`fly` of an hour stopped by SIGINT, SIGTERM, SIGHUP after a second", "tests/attacks.rs fly_stopped_by_sigint_sigterm_or_sighup_writes_its_summary_and_no_tmp_file"),
    (8, "`--params` file of 100k unknown names", "tests/attacks.rs a_params_file_of_100k_unknown_names_serves_in_seconds"),
    (9, "`--params` file with one 5 MB line", "tests/attacks.rs a_params_file_with_a_5_mb_line_is_refused_with_a_short_error"),
    (10, "8 TCP connections that send half a frame and go silent, then a real client", "attacks_bridge.rs half_frames_on_every_tcp_slot_lock_no_client_out"),
    (11, "SET_MODE to target_system 0 (broadcast)", "attacks_bridge.rs set_mode_to_the_broadcast_system_changes_the_mode"),
    (12, "download of the largest mission accepted at a 0.25 s retry", "attacks_bridge.rs the_largest_mission_downloads_at_a_quarter_second_retry_without_a_retry"),
    (13, "scenario with 1M `controllers` entries, or a 10 MB `name`", "tests/attacks.rs scenarios_with_a_million_controllers_or_a_10_mb_name_are_refused_quickly"),
]

RUNS = [
    ["cargo", "test", "-p", "morphsim", "--test", "attacks", "--", "--nocapture", "--test-threads", "1"],
    # The cross-crate tests are one binary; its modules are the filters.
    ["cargo", "test", "-p", "morphsim-tests", "--test", "cross", "--", "--nocapture", "--test-threads", "1", "attacks_bridge::", "rebuild_acks::"],
]


def measure():
    figures = {}
    for cmd in RUNS:
        out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"{' '.join(cmd)} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}")
        for m in re.finditer(r"^attack-figure (\d+): (.*)$", out.stderr + out.stdout, re.M):
            figures.setdefault(int(m.group(1)), []).append(m.group(2).strip())
    return figures


def table(figures):
    lines = ["| # | attack | measured now | held out by |", "| --- | --- | --- | --- |"]
    for row, attack, test in ATTACKS:
        measured = "; ".join(figures.get(row, [])) or "(no figure)"
        lines.append(f"| {row} | {attack} | {measured.replace('|', '/')} | `{test}` |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    doc = DOC.read_text()
    start = doc.index(BEGIN) + len(BEGIN)
    stop = doc.index(END, start)
    if args.check:
        rows = [l for l in doc[start:stop].splitlines() if l.startswith("| ") and l[2:3].isdigit()]
        numbers = [int(l.split("|")[1]) for l in rows]
        missing = [r for r, _, _ in ATTACKS if r not in numbers]
        empty = [l for l in rows if "(no figure)" in l]
        if missing or empty or len(rows) != len(ATTACKS):
            sys.exit(f"docs/hardening.md's attack table is stale (missing {missing}, no figure {len(empty)}): run python3 scripts/attacks.py")
        return
    DOC.write_text(doc[:start] + table(measure()) + doc[stop:])


if __name__ == "__main__":
    main()
