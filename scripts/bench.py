#!/usr/bin/env python3
"""Measures the control steps and the sweep rate in one run and writes docs/bench.md.

    python3 scripts/bench.py --bin target/release/morphsim

`scripts/bench.sh` builds the release binary and runs this. It runs the criterion
bench `control_step` (`--quick`) and reads each step's median from criterion's
estimates, then flies the same sweep of 70 s controller checks twice, with the
MPC's exact fast path on and off (`[controller] unconstrained_fast_path`), and
reads flights per second from each `sweep-timing.json`. Every row is reported
beside its reference row of the same run, as a ratio; the machine, its load
average before and after, the date and the commit head the file, because the
absolute numbers depend on them. Standard library only.
"""

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "bench.md"
CRITERION = ROOT / "target" / "criterion"

# (row, bench id, reference bench id, what the reference is)
STEPS = [
    ("MPC", "step/mpc", "step/mpc-solver-alone", "Clarabel alone (no fast path)"),
    ("tube MPC", "step/tube", "step/tube-solver-alone", "Clarabel alone (no fast path)"),
    ("paper RMPC, one-step phase", "step/rmpc", "step/rmpc-condensed", "condensed QP, no skip"),
    ("paper RMPC, full horizon N = 10", "step/rmpc-full-horizon", "step/rmpc-full-horizon-condensed", "condensed QP, no skip"),
    ("LQR (a load gauge: no solver)", "step/lqr", None, ""),
]
SWEEP_SCENARIO = ROOT / "missions" / "paper" / "controller-check.toml"
SWEEP_SET = "disturbance[0].moment_nm=50..140:10"


def run(cmd, **kw):
    print("+", " ".join(str(c) for c in cmd), file=sys.stderr)
    return subprocess.run(cmd, check=True, cwd=ROOT, **kw)


def medians_ns():
    """Criterion's median of every benchmark it has estimates for, ns, by full id."""
    out = {}
    for bench in CRITERION.glob("**/new/benchmark.json"):
        full_id = json.loads(bench.read_text())["full_id"]
        est = json.loads((bench.parent / "estimates.json").read_text())
        out[full_id] = est["median"]["point_estimate"]
    return out


def fmt_time(ns):
    if ns >= 1e6:
        return f"{ns / 1e6:.2f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.1f} us"
    return f"{ns:.0f} ns"


def sweep_rate(binary, scenario, out_dir, jobs):
    run([binary, "sweep", scenario, "--controller", "mpc", "--set", SWEEP_SET, "--jobs", str(jobs), "--out", out_dir],
        stdout=subprocess.DEVNULL)
    timing = json.loads((Path(out_dir) / "sweep-timing.json").read_text())
    return timing["flights"], timing["flights_per_s"], (Path(out_dir) / "sweep.csv").read_bytes()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    binary = str(Path(args.bin).resolve())
    load_before = os.getloadavg()
    run(["cargo", "bench", "--locked", "-p", "morphsim-autopilot", "--bench", "control_step", "--", "--quick"],
        stdout=subprocess.DEVNULL)
    med = medians_ns()
    with tempfile.TemporaryDirectory() as tmp:
        slow = Path(tmp) / "controller-check-solver-alone.toml"
        text = SWEEP_SCENARIO.read_text()
        marker = "[controller]\n"
        if marker not in text:
            sys.exit(f"{SWEEP_SCENARIO} has no [controller] table")
        slow.write_text(text.replace(marker, marker + "unconstrained_fast_path = false\n", 1))
        n_fast, fast, csv_fast = sweep_rate(binary, str(SWEEP_SCENARIO), f"{tmp}/fast", args.jobs)
        n_slow, slow_rate, csv_slow = sweep_rate(binary, str(slow), f"{tmp}/slow", args.jobs)
    load_after = os.getloadavg()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT, capture_output=True,
                           text=True).stdout.strip()
    lines = [
        "# Benchmarks",
        "",
        f"Generated {datetime.date.today().isoformat()} at commit `{commit}`{' (with uncommitted changes)' if dirty else ''}"
        f" on {os.cpu_count()} cores, {platform.machine()}, by `bash scripts/bench.sh`. Load average "
        f"{load_before[0]:.1f} before, {load_after[0]:.1f} after: absolute times depend on the machine and on what "
        "else runs; the ratios are measured in the same run and are what to compare.",
        "",
        "## One control step",
        "",
        "`cargo bench -p morphsim-autopilot --bench control_step -- --quick`: one step of each controller mid-morph "
        "(xi = 0.5, N = 10, Ts = 0.1 s) with a small perturbation from trim, criterion's median.",
        "",
        "| step | median | reference | reference median | reference / step |",
        "|---|---|---|---|---|",
    ]
    for row, bench, ref, what in STEPS:
        if bench not in med:
            sys.exit(f"criterion has no estimate for {bench}")
        if ref is None:
            lines.append(f"| {row} | {fmt_time(med[bench])} | | | |")
            continue
        if ref not in med:
            sys.exit(f"criterion has no estimate for {ref}")
        lines.append(f"| {row} | {fmt_time(med[bench])} | {what} | {fmt_time(med[ref])} | {med[ref] / med[bench]:.1f} |")
    same = "the same" if csv_fast == csv_slow else "a different"
    lines += [
        "",
        "## Sweep rate",
        "",
        f"`morphsim sweep missions/paper/controller-check.toml --controller mpc --set '{SWEEP_SET}' --jobs {args.jobs}`"
        f" ({n_fast} flights of 70 s), then the same with `[controller] unconstrained_fast_path = false`:",
        "",
        "| MPC | flights/s |",
        "|---|---|",
        f"| exact fast path | {fast:.2f} |",
        f"| Clarabel alone | {slow_rate:.2f} |",
        f"| ratio | {fast / slow_rate:.1f} |",
        "",
        f"Both sweeps wrote {same} `sweep.csv` ({n_slow} flights without the fast path).",
        "",
    ]
    DOC.write_text("\n".join(lines))
    print(f"wrote {DOC.relative_to(ROOT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
