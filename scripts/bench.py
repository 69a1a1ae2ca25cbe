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
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "bench.md"
README = ROOT / "README.md"
README_BEGIN, README_END = "<!-- begin bench/headline -->\n", "<!-- end bench/headline -->"
# Where criterion writes its estimates: under the cargo target directory, as cargo bench builds.
CRITERION = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")).resolve() / "criterion"

# (row, bench id, reference bench id, what the reference is)
STEPS = [
    ("MPC", "step/mpc", "step/mpc-solver-alone", "Clarabel alone (no fast path)"),
    ("tube MPC", "step/tube", "step/tube-solver-alone", "Clarabel alone (no fast path)"),
    ("paper RMPC, shrinking horizon at its floor (3)", "step/rmpc", "step/rmpc-condensed", "condensed QP, no skip"),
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
# 100 flights: enough that the rate measures flying, not the sweep's fixed costs (one
# schedule, one terminal table, the first flight's trims along the morph).
SWEEP_SET = "disturbance[0].moment_nm=50..149:1"
# Flights per second on 2 jobs the sweeps are to reach: (controller key, target).
SWEEP_TARGETS = [("mpc", 100.0), ("tube", 40.0)]
# Scenarios where the constraints bind: (row, scenario file, what is changed in it).
CEILING_M, PULL_UP_DEG, PULL_UP_S = 5004.6, -8.0, (20.0, 22.0)
BINDING_SCENARIOS = [
    (f"{5005 - CEILING_M:.1f} m under the 5005 m ceiling", "missions/paper/controller-check.toml",
     lambda t: t.replace("altitude_m = 5000.0", f"altitude_m = {CEILING_M}", 1)),
    (f"{PULL_UP_DEG:g} deg elevator offset, {PULL_UP_S[0]:g}..{PULL_UP_S[1]:g} s", "missions/paper/controller-check.toml",
     lambda t: t + f"\n[[input_offset]]\nstart_s = {PULL_UP_S[0]}\nend_s = {PULL_UP_S[1]}\nelevator_deg = {PULL_UP_DEG}\n"),
    ("moderate gust at the paper's point", "missions/robust/paper-point-gust-moderate.toml", lambda t: t),
]
BINDING_CONTROLLERS = [("MPC", "mpc"), ("tube MPC", "tube")]
# (label, [controller] lines): the default, the fast path with Clarabel after it, Clarabel alone.
BINDING_CONFIGS = [("active set", ""), ("fast path + Clarabel", "active_set = false\n"),
                   ("Clarabel alone", "unconstrained_fast_path = false\n")]
# The p99 target of a step where constraints bind, us.
BINDING_P99_TARGET_US = 60.0
# Sweep rates per controller (same grid as the MPC's), and the shard balance.
SWEEP_CONTROLLERS = [("MPC", "mpc"), ("tube MPC", "tube"), ("paper RMPC", "rmpc")]
SHARD_SET = "disturbance[0].moment_nm=0..200:10"
SHARDS = 8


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


def with_controller_lines(text, lines):
    """`text` (a scenario) with `lines` at the top of its [controller] table (made if absent)."""
    marker = "[controller]\n"
    if marker not in text:
        return text + "\n" + marker + lines
    return text.replace(marker, marker + lines, 1)


def without_fast_path(scenario, out_path):
    """A copy of `scenario` with `[controller] unconstrained_fast_path = false`."""
    text = with_controller_lines(Path(scenario).read_text(), "unconstrained_fast_path = false\n")
    Path(out_path).write_text(text)
    return str(out_path)


def fly_best(binary, path, out_prefix, repeats, check=True):
    """{controller: solver summary} of the flight with the smallest p99 of `repeats`
    (the run least disturbed by the rest of the machine; the flights are deterministic,
    so they differ in timing only)."""
    best = {}
    for k in range(repeats):
        out_dir = Path(f"{out_prefix}-{k}")
        subprocess.run([binary, "fly", str(path), "--out", str(out_dir)], cwd=ROOT, check=check,
                       stdout=subprocess.DEVNULL)
        summary = json.loads((out_dir / "summary.json").read_text())
        for key, c in summary["controllers"].items():
            if key not in best or c["solver"]["p99_us"] < best[key]["p99_us"]:
                best[key] = c["solver"]
    return best


def binding_percentiles(binary, tmp, repeats):
    """{(scenario row, config label): {controller: solver summary}} on the binding scenarios.
    Their pass criteria may fail (a ceiling 0.4 m above is left): only the timings count."""
    out = {}
    keys = ", ".join(f'"{k}"' for _, k in BINDING_CONTROLLERS)
    for n, (row, base, edit) in enumerate(BINDING_SCENARIOS):
        text = edit((ROOT / base).read_text())
        text = "\n".join(f"controllers = [{keys}]" if line.startswith("controllers =") else line
                         for line in text.splitlines()) + "\n"
        for c, (label, lines) in enumerate(BINDING_CONFIGS):
            path = Path(tmp) / f"binding-{n}-{c}.toml"
            path.write_text(with_controller_lines(text, lines))
            out[(row, label)] = fly_best(binary, path, Path(tmp) / f"fly-binding-{n}-{c}", repeats, check=False)
    return out


def step_percentiles(binary, tmp, repeats):
    """{(scenario, fast path on?): {controller: solver summary}} from `morphsim fly`: of
    `repeats` flights, the one with the smallest p99 ([`fly_best`])."""
    out = {}
    for name in PAPER_SCENARIOS:
        scenario = ROOT / "missions" / "paper" / f"{name}.toml"
        for fast, path in [(True, str(scenario)), (False, without_fast_path(scenario, Path(tmp) / f"{name}-solver-alone.toml"))]:
            out[(name, fast)] = fly_best(binary, path, Path(tmp) / f"fly-{name}-{'fast' if fast else 'solver'}", repeats)
    return out


def fmt_us(us):
    return fmt_time(us * 1e3)


def bench_load(server, seconds, client):
    """`morphsim bench-load` against `server`, the JSON report."""
    proc = run([client, "bench-load", "--seconds", str(seconds), "--server", server], stdout=subprocess.PIPE, text=True)
    return json.loads(proc.stdout)


def sweep_rate(binary, scenario, out_dir, jobs, controller="mpc"):
    """(flights, flights per second of wall time, sweep.csv, flights per CPU second): the
    CPU time is the sweep process's (user and system, its setup and files included), which
    other processes on the machine do not inflate as they do the wall time."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    run([binary, "sweep", scenario, "--controller", controller, "--set", SWEEP_SET, "--jobs", str(jobs), "--out",
         out_dir], stdout=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    timing = json.loads((Path(out_dir) / "sweep-timing.json").read_text())
    flights = timing["flights"]
    return flights, timing["flights_per_s"], (Path(out_dir) / "sweep.csv").read_bytes(), flights / max(cpu_s, 1e-9)


def shard_balance(binary, tmp):
    """The controller check's four controllers over SHARD_SET in SHARDS shards, one after
    the other on one job each: every shard's wall time, and from the flights' own wall
    times (in shard.json) the load each shard had and the load the interleaved slice
    `i % N` would have given it."""
    walls, flights = [], {}
    for k in range(SHARDS):
        out_dir = Path(tmp) / f"shard-{k}"
        run([binary, "sweep", str(SWEEP_SCENARIO), "--set", SHARD_SET, "--jobs", "1", "--shard", f"{k}/{SHARDS}",
             "--out", str(out_dir)], stdout=subprocess.DEVNULL)
        walls.append(json.loads((out_dir / "sweep-timing.json").read_text())["wall_s"])
        shard = json.loads((out_dir / "shard.json").read_text())
        flights[k] = shard
    plans = flights[0]["plans"]
    # Each shard's rows are in plan order: recover the plan numbers from the dealing rule's
    # count per shard, by walking the plans as the merge does.
    controllers = flights[0]["controllers"]
    groups = plans // controllers
    taken = [0] * SHARDS
    wall_of_plan = [0.0] * plans
    for i in range(plans):
        k = ((i % controllers) * groups + i // controllers) % SHARDS
        wall_of_plan[i] = flights[k]["rows"][taken[k]]["wall_s"]
        taken[k] += 1
    dealt = [sum(wall_of_plan[i] for i in range(plans) if ((i % controllers) * groups + i // controllers) % SHARDS == k)
             for k in range(SHARDS)]
    interleaved = [sum(wall_of_plan[i] for i in range(plans) if i % SHARDS == k) for k in range(SHARDS)]
    return plans, walls, dealt, interleaved


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--reference-bin", help="another morphsim build to serve bench-load's clients as the reference")
    ap.add_argument("--reference-label", help="what the reference build is, for the file (default: its file name)")
    ap.add_argument("--quick", action="store_true", help=f"bench-load for {LOAD_SECONDS_QUICK:g} s: checks the script")
    ap.add_argument("--out", default=str(DOC), help="where to write the markdown (default docs/bench.md)")
    ap.add_argument("--note", help="what else ran on the machine meanwhile, for the file's header")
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
        binding = binding_percentiles(binary, tmp, repeats)
        slow = without_fast_path(SWEEP_SCENARIO, Path(tmp) / "controller-check-solver-alone.toml")
        n_fast, fast, csv_fast, fast_cpu = sweep_rate(binary, str(SWEEP_SCENARIO), f"{tmp}/fast", args.jobs)
        n_slow, slow_rate, csv_slow, slow_cpu = sweep_rate(binary, slow, f"{tmp}/slow", args.jobs)
        rates, cpu_rates = {}, {}
        for _, key in SWEEP_CONTROLLERS:
            _, rates[key], _, cpu_rates[key] = sweep_rate(binary, str(SWEEP_SCENARIO), f"{tmp}/rate-{key}", args.jobs, key)
        balance = shard_balance(binary, tmp)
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
        "else runs; the ratios are measured in the same run and are what to compare." +
        (f" Meanwhile: {args.note}" if args.note else ""),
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
    full, mpc_alone = med["step/rmpc-full-horizon"], med["step/mpc-solver-alone"]
    lines += ["", f"The paper RMPC's full-horizon step takes {full / mpc_alone:.2f} times the MPC's step with Clarabel "
              "alone, in the same run."]
    lines += step_table(steps, repeats)
    lines += binding_table(binding, repeats)
    same = "the same" if csv_fast == csv_slow else "a different"
    lines += [
        "",
        "## Sweep rate",
        "",
        f"`morphsim sweep missions/paper/controller-check.toml --controller mpc --set '{SWEEP_SET}' --jobs {args.jobs}`"
        f" ({n_fast} flights of 70 s), then the same with `[controller] unconstrained_fast_path = false`:",
        "",
        "| MPC | flights/s | flights per CPU second |",
        "|---|---|---|",
        f"| exact fast path | {fast:.2f} | {fast_cpu:.2f} |",
        f"| Clarabel alone | {slow_rate:.2f} | {slow_cpu:.2f} |",
        f"| ratio | {fast / slow_rate:.1f} | {fast_cpu / slow_cpu:.1f} |",
        "",
        f"Both sweeps wrote {same} `sweep.csv` ({n_slow} flights without the fast path).",
        "",
        f"The same grid with each QP controller alone (`--controller KEY`, {args.jobs} jobs), at its defaults. The "
        "wall-time rate is what the cores left by the rest of the machine gave; flights per CPU second (the sweep "
        f"process's user and system time) times the {args.jobs} jobs is the rate on {args.jobs} free cores:",
        "",
        f"| controller | flights/s | / MPC's | flights per CPU second | x {args.jobs} jobs |",
        "|---|---|---|---|---|",
    ]
    for label, key in SWEEP_CONTROLLERS:
        lines.append(f"| {label} | {rates[key]:.2f} | {rates[key] / rates['mpc']:.2f} | {cpu_rates[key]:.2f} | "
                     f"{cpu_rates[key] * args.jobs:.1f} |")
    names = dict((key, label) for label, key in SWEEP_CONTROLLERS)
    def under(rate):
        return [f"{names[k]} ({rate[k]:.1f} < {t:g})" for k, t in SWEEP_TARGETS if rate[k] < t]
    on_cores = {k: v * args.jobs for k, v in cpu_rates.items()}
    lines += ["", "Target on 2 jobs: " + ", ".join(f"{names[k]} >= {t:g} flights/s" for k, t in SWEEP_TARGETS) + ". "
              + (f"On {args.jobs} free cores (CPU time): " + ("; ".join(under(on_cores)) or "met") + ". ")
              + ("In this run's wall time: " + ("; ".join(under(rates)) or "met") + ".")]
    lines += shard_table(*balance)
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


def binding_table(binding, repeats):
    """The control steps where constraints bind: the active-set method against the fast path
    with Clarabel after it and Clarabel alone, same scenarios, same run."""
    labels = [label for label, _ in BINDING_CONFIGS]
    lines = [
        "",
        "## Control steps where constraints bind",
        "",
        "`morphsim fly` on scenarios that drive the MPC and tube MPC into their limits: the controller check started "
        f"{5005 - CEILING_M:.1f} m under the paper box's 5005 m ceiling; the controller check with an elevator offset of "
        f"{PULL_UP_DEG:g} deg over {PULL_UP_S[0]:g}..{PULL_UP_S[1]:g} s on top of the controller's command; "
        "`missions/robust/paper-point-gust-moderate.toml` (seeded moderate turbulence). Each with the defaults (the "
        "active-set method where the fast path's optimum violates a row), with `active_set = false` (Clarabel's "
        "hard-then-slacked chain there) and with `unconstrained_fast_path = false` (Clarabel alone); of "
        f"{repeats} flight(s) the one with the smallest p99. Target: p99 <= {BINDING_P99_TARGET_US:.0f} us.",
        "",
        f"| controller | scenario | fast path | median | p99 | {labels[1]} p99 | {labels[2]} p99 | "
        f"{labels[2]} p99 / p99 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    over = []
    for label, key in BINDING_CONTROLLERS:
        for row, _, _ in BINDING_SCENARIOS:
            s, mid, alone = (binding[(row, c)].get(key) for c in labels)
            if s is None or mid is None or alone is None:
                sys.exit(f"{row}: no summary for {key}")
            if s["p99_us"] > BINDING_P99_TARGET_US:
                over.append(f"{label} ({row})")
            lines.append(f"| {label} | {row} | {100 * s['fast_path_share']:.0f} % | {fmt_us(s['median_us'])} | "
                         f"{fmt_us(s['p99_us'])} | {fmt_us(mid['p99_us'])} | {fmt_us(alone['p99_us'])} | "
                         f"{alone['p99_us'] / s['p99_us']:.1f} |")
    lines += ["", "Every p99 is within the target." if not over else "Over the p99 target: " + ", ".join(over) + "."]
    return lines


def shard_table(plans, walls, dealt, interleaved):
    ratio = lambda xs: max(xs) / min(xs) if min(xs) > 0 else float("inf")
    return [
        "",
        "### Shard balance",
        "",
        f"`morphsim sweep missions/paper/controller-check.toml --set '{SHARD_SET}' --shard K/{SHARDS} --jobs 1` for "
        f"K = 0..{SHARDS - 1}, one after the other ({plans} flights: every grid point with each of the scenario's "
        "four controllers). Slowest over fastest shard:",
        "",
        "| | slowest / fastest |",
        "|---|---|",
        f"| shard wall time (setup included) | {ratio(walls):.2f} |",
        f"| flights' wall time per shard, as dealt | {ratio(dealt):.2f} |",
        f"| the same flights dealt as the interleaved slice `i % {SHARDS}` | {ratio(interleaved):.2f} |",
        "",
    ]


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
