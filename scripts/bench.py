#!/usr/bin/env python3
"""Measures the control steps, the sweep rate and the served command latency in one
run and writes docs/bench.md.

    python3 scripts/bench.py --bin target/release/morphsim [--reference-bin OLD] [--quick] [--out FILE]

`scripts/bench.sh` builds the release binary and runs this. It runs the criterion
bench `control_step` (`--quick`) and reads each step's median from criterion's
estimates; flies the paper's closed-loop scenarios with every controller
(`morphsim fly`), with the exact fast path on and off (`[controller]
unconstrained_fast_path`), and reads the median and 99th percentile of every
control step's wall time from each `summary.json`; flies the same sweep of 70 s
controller checks twice, fast path on and off, and reads flights per second from
each `sweep-timing.json`; and runs `morphsim bench-load` (60 s), whose vehicle-
answered commands are compared with the bridge-answered ones of the same run, and,
with `--reference-bin`, with a reference server (another build of morphsim, served
to the same clients right after). Every row is reported beside its reference of the
same run, as a ratio; the machine, its load average before and after, the date and
the commit head the file, because the absolute numbers depend on them. `--quick`
runs bench-load for 5 s only (a check that the script works: it does not make the
numbers of the file) and is meant with `--out` elsewhere. Standard library only.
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
README = ROOT / "README.md"
README_BEGIN, README_END = "<!-- begin bench/headline -->\n", "<!-- end bench/headline -->"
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
# The paper's closed-loop scenarios, whose states the control-step percentiles are measured on.
PAPER_SCENARIOS = ["controller-check", "robustness-check", "no-disturbance"]
# Controllers in the order of the criterion table, by their summary.json key.
FLOWN_CONTROLLERS = [("MPC", "mpc"), ("tube MPC", "tube"), ("paper RMPC", "rmpc"), ("LQR", "lqr")]
# The 99th-percentile target of a control step, us.
P99_TARGET_US = 400.0
LOAD_SECONDS = 60.0
LOAD_SECONDS_QUICK = 5.0
# Flights of each scenario whose least disturbed p99 is reported (1 with --quick).
STEP_REPEATS = 3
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


def without_fast_path(scenario, out_path):
    """A copy of `scenario` with `[controller] unconstrained_fast_path = false`."""
    text = Path(scenario).read_text()
    marker = "[controller]\n"
    if marker not in text:
        sys.exit(f"{scenario} has no [controller] table")
    Path(out_path).write_text(text.replace(marker, marker + "unconstrained_fast_path = false\n", 1))
    return str(out_path)


def step_percentiles(binary, tmp, repeats):
    """{(scenario, fast path on?): {controller: solver summary}} from `morphsim fly`: of
    `repeats` flights, the one with the smallest p99 (the run least disturbed by the
    rest of the machine; the flights are deterministic, so they differ in timing only)."""
    out = {}
    for name in PAPER_SCENARIOS:
        scenario = ROOT / "missions" / "paper" / f"{name}.toml"
        for fast, path in [(True, str(scenario)), (False, without_fast_path(scenario, Path(tmp) / f"{name}-solver-alone.toml"))]:
            best = {}
            for k in range(repeats):
                out_dir = Path(tmp) / f"fly-{name}-{'fast' if fast else 'solver'}-{k}"
                run([binary, "fly", path, "--out", str(out_dir)], stdout=subprocess.DEVNULL)
                summary = json.loads((out_dir / "summary.json").read_text())
                for key, c in summary["controllers"].items():
                    if key not in best or c["solver"]["p99_us"] < best[key]["p99_us"]:
                        best[key] = c["solver"]
            out[(name, fast)] = best
    return out


def fmt_us(us):
    return fmt_time(us * 1e3)


def bench_load(server, seconds, client):
    """`morphsim bench-load` against `server`, the JSON report."""
    proc = run([client, "bench-load", "--seconds", str(seconds), "--server", server], stdout=subprocess.PIPE, text=True)
    return json.loads(proc.stdout)


def sweep_rate(binary, scenario, out_dir, jobs):
    run([binary, "sweep", scenario, "--controller", "mpc", "--set", SWEEP_SET, "--jobs", str(jobs), "--out", out_dir],
        stdout=subprocess.DEVNULL)
    timing = json.loads((Path(out_dir) / "sweep-timing.json").read_text())
    return timing["flights"], timing["flights_per_s"], (Path(out_dir) / "sweep.csv").read_bytes()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--reference-bin", help="another morphsim build to serve bench-load's clients as the reference")
    ap.add_argument("--reference-label", help="what the reference build is, for the file (default: its file name)")
    ap.add_argument("--quick", action="store_true", help=f"bench-load for {LOAD_SECONDS_QUICK:g} s: checks the script")
    ap.add_argument("--out", default=str(DOC), help="where to write the markdown (default docs/bench.md)")
    ap.add_argument("--readme-only", action="store_true",
                    help="measure nothing: rewrite the README's headline block from docs/bench.md")
    args = ap.parse_args()
    if args.readme_only:
        write_readme_headline(DOC.read_text())
        return
    binary = str(Path(args.bin).resolve())
    reference = str(Path(args.reference_bin).resolve()) if args.reference_bin else None
    load_seconds = LOAD_SECONDS_QUICK if args.quick else LOAD_SECONDS
    load_before = os.getloadavg()
    run(["cargo", "bench", "--locked", "-p", "morphsim-autopilot", "--bench", "control_step", "--", "--quick"],
        stdout=subprocess.DEVNULL)
    med = medians_ns()
    with tempfile.TemporaryDirectory() as tmp:
        repeats = 1 if args.quick else STEP_REPEATS
        steps = step_percentiles(binary, tmp, repeats)
        slow = without_fast_path(SWEEP_SCENARIO, Path(tmp) / "controller-check-solver-alone.toml")
        n_fast, fast, csv_fast = sweep_rate(binary, str(SWEEP_SCENARIO), f"{tmp}/fast", args.jobs)
        n_slow, slow_rate, csv_slow = sweep_rate(binary, slow, f"{tmp}/slow", args.jobs)
    load = bench_load(binary, load_seconds, binary)
    # The reference is driven by its own bench-load client: an older build lacks the
    # serve options a newer client passes (e.g. --tcp).
    load_ref = bench_load(reference, load_seconds, reference) if reference else None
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
    lines += step_table(steps, repeats)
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
    label = args.reference_label or (Path(args.reference_bin).name if args.reference_bin else None)
    lines += load_table(load, load_ref, load_seconds, label)
    out = Path(args.out)
    out.write_text("\n".join(lines))
    print(f"wrote {out}", file=sys.stderr)
    if out.resolve() == DOC.resolve():
        write_readme_headline(out.read_text())


def table_rows(doc, heading):
    """The rows (lists of cells) of the first table under `## heading` in `doc`."""
    section = doc.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    rows = [line.strip().strip("|").split("|") for line in section.splitlines() if line.startswith("|")]
    return [[c.strip() for c in r] for r in rows[2:]]


def readme_headline(doc):
    """The README's headline numbers, read from docs/bench.md (one run's)."""
    step = {r[0]: r for r in table_rows(doc, "One control step")}
    sweep = {r[0]: r[1] for r in table_rows(doc, "Sweep rate")}
    load = {r[0]: r for r in table_rows(doc, "Served load")}
    lines = ["| measured in one run ([docs/bench.md](docs/bench.md)) | this build | reference | reference / this |",
             "| --- | --- | --- | --- |"]
    for row, label in [("MPC", "MPC control step, median"), ("tube MPC", "tube MPC control step, median"),
                       ("paper RMPC, full horizon N = 10", "paper RMPC full-horizon step, median")]:
        _, median, ref, ref_median, ratio = step[row]
        lines.append(f"| {label} | {median} | {ref}: {ref_median} | {ratio} |")
    lines.append(f"| sweep of 70 s MPC flights | {sweep['exact fast path']} flights/s | Clarabel alone: "
                 f"{sweep['Clarabel alone']} flights/s | {sweep['ratio']} |")
    ack = load.get("vehicle-answered ACK p50 (DO_CHANGE_SPEED)")
    if ack and len(ack) == 4:
        name = doc.split("The reference server is `", 1)[1].split("`", 1)[0]
        lines.append(f"| vehicle-answered ACK p50 under `bench-load` | {ack[1]} | {name}: {ack[2]} | {ack[3]} |")
    return "\n".join(lines) + "\n"


def write_readme_headline(doc):
    text = README.read_text()
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    README.write_text(head + README_BEGIN + readme_headline(doc) + README_END + tail)
    print(f"wrote {README}", file=sys.stderr)


def step_table(steps, repeats):
    """The control steps of the paper's scenarios: median and p99 per controller."""
    lines = [
        "",
        "## Control steps on the paper's scenarios",
        "",
        "`morphsim fly missions/paper/NAME.toml` for " + ", ".join(f"`{n}`" for n in PAPER_SCENARIOS) +
        ": the wall time of every control step of the 70 s flight (700 steps per controller), median and 99th "
        f"percentile from `summary.json`, of {repeats} flight(s) the one with the smallest p99 (the flights are "
        "deterministic; a step preempted by another process shows in the tail), then the same with "
        "`[controller] unconstrained_fast_path = false` (the solver alone) as the reference. "
        f"Target: p99 <= {P99_TARGET_US:.0f} us.",
        "",
        "| controller | scenario | median | p99 | max | fast path | solver alone p99 | solver alone p99 / p99 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, key in FLOWN_CONTROLLERS:
        for name in PAPER_SCENARIOS:
            s, ref = steps[(name, True)].get(key), steps[(name, False)].get(key)
            if s is None or ref is None:
                sys.exit(f"{name}: no summary for {key}")
            share = f"{100 * s['fast_path_share']:.0f} %" if key in ("mpc", "tube") else ""
            if key == "lqr":
                # No solver: the fast path setting changes nothing.
                alone = ratio = ""
            else:
                alone = fmt_us(ref["p99_us"])
                ratio = f"{ref['p99_us'] / s['p99_us']:.1f}" if s["p99_us"] > 0 else ""
            lines.append(f"| {label} | {name} | {fmt_us(s['median_us'])} | {fmt_us(s['p99_us'])} | "
                         f"{fmt_us(s['max_us'])} | {share} | {alone} | {ratio} |")
    worst = {key: max(steps[(n, True)][key]["p99_us"] for n in PAPER_SCENARIOS) for _, key in FLOWN_CONTROLLERS}
    over = [label for label, key in FLOWN_CONTROLLERS if worst[key] > P99_TARGET_US]
    lines += ["", "Every controller's p99 is within the target." if not over else
              "Over the p99 target: " + ", ".join(over) + "."]
    return lines


LOAD_ROWS = [
    ("vehicle-answered ACK p50 (DO_CHANGE_SPEED)", "rtt_vehicle_p50_ms", "ms"),
    ("vehicle-answered ACK p99", "rtt_vehicle_p99_ms", "ms"),
    ("bridge-answered ACK p50 (GET_MESSAGE_INTERVAL)", "rtt_bridge_p50_ms", "ms"),
    ("bridge-answered ACK p99", "rtt_bridge_p99_ms", "ms"),
    ("every ACK, max", "rtt_max_ms", "ms"),
    ("messages received, all clients", "rate_total_msgs_s", "/s"),
    ("ACKs missing", "acks_missing", ""),
    ("simulation / wall time", "sim_wall_ratio", ""),
    ("server CPU, % of one core", "server_cpu_pct", ""),
]


def fmt_load(value, unit):
    if unit == "ms":
        return f"{value:.2f} ms"
    if unit == "/s":
        return f"{value:.0f}"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def load_table(load, ref, seconds, reference_name):
    """bench-load's numbers, beside the reference server's when there is one."""
    lines = [
        "",
        "## Served load",
        "",
        f"`morphsim bench-load --seconds {seconds:g}`: 8 ground stations, every stream at 50 Hz, 100 commands/s each, "
        "alternating one the vehicle answers and one the bridge answers, against `morphsim serve` at speed-up 1 "
        "(what it measures: [hardening.md](hardening.md#load)).",
        "",
    ]
    if ref is None:
        lines += ["| | this build |", "|---|---|"]
        lines += [f"| {row} | {fmt_load(load[key], unit)} |" for row, key, unit in LOAD_ROWS]
    else:
        lines += [f"| | this build | reference server | reference / this |", "|---|---|---|---|"]
        for row, key, unit in LOAD_ROWS:
            ratio = f"{ref[key] / load[key]:.1f}" if unit == "ms" and load[key] > 0 else ""
            lines.append(f"| {row} | {fmt_load(load[key], unit)} | {fmt_load(ref[key], unit)} | {ratio} |")
    p50_vehicle, p50_bridge = load["rtt_vehicle_p50_ms"], load["rtt_bridge_p50_ms"]
    lines += [
        "",
        f"A command the vehicle answers took {p50_vehicle / p50_bridge:.1f} times the median round trip of one the bridge "
        "answers itself, in the same run." if p50_bridge > 0 else "",
    ]
    if ref is not None:
        lines.append(f"The reference server is `{reference_name}`, driven by its own `bench-load` client with the same load "
                     "right after this build's run.")
    lines.append("")
    return lines


if __name__ == "__main__":
    main()
