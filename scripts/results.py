#!/usr/bin/env python3
"""Flies the documented scenarios with `morphsim fly` and writes docs/results.md
(and the README's short table of what the morph buys, between its markers).

    python3 scripts/results.py --bin target/release/morphsim            # regenerate docs/results.md
    python3 scripts/results.py --bin BIN --check [--only paper/model-check ...]

`scripts/results.sh` builds the release binary and runs the first form. With
`--check` nothing is written: the scenarios' tables (everything but the header
and the timing section, which depend on the machine) are rendered from a fresh
run and compared with docs/results.md; exit 1 and a diff when they differ. The
plant's tables and the morph's (takeoff roll, energy per km against xi, the takeoff from
airfields at sea level, 1500 m and 2500 m, the span schedule's cruise throttle and mission
energy; also in the README) are always rendered and compared, whatever `--only` flies.
Standard library only.
"""

import argparse
import datetime
import difflib
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "results.md"

# The documented scenarios, in the order the document shows them. Scenarios listed
# in ALL fly every controller (open loop included), as the paper's figures do.
GROUPS = [
    ("The paper's experiments", "missions/paper"),
    ("Robustness at the paper's point", "missions/robust"),
    ("Across the altitude envelope", "missions/envelope"),
    ("Faults", "missions/faults"),
    ("Example missions", "missions/examples"),
]
ALL = {"paper/controller-check", "paper/robustness-check"}
ALWAYS_ON = (
    "no_stall",
    "no_departure",
    "no_overspeed",
    "no_hard_landing",
    "stays_valid",
    "no_refused_item",
    "lifts_off_within_runway",
    "no_runway_excursion",
    "touchdown_on_runway",
    "touchdown_aligned",
)
NAMES = {"mpc": "MPC", "rmpc": "paper RMPC", "tube": "tube MPC", "lqr": "LQR", "open-loop": "open loop"}
ORDER = ["mpc", "rmpc", "tube", "lqr", "open-loop"]
STATES = [
    ("airspeed_mps", "V (m/s)"),
    ("alpha_deg", "alpha (deg)"),
    ("theta_deg", "theta (deg)"),
    ("pitch_rate_dps", "q (deg/s)"),
    ("altitude_m", "h (m)"),
]


def scenarios():
    for title, folder in GROUPS:
        files = sorted((ROOT / folder).glob("*.toml"))
        yield title, [f"{Path(folder).name}/{f.stem}" for f in files]


def fly(binary, key, out):
    path = ROOT / "missions" / f"{key}.toml"
    args = [str(binary), "fly", str(path), "--out", str(out)]
    if key in ALL:
        args += ["--controller", "all"]
    p = subprocess.run(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode not in (0, 1):  # 1: a criterion failed, which the tables show
        sys.exit(f"morphsim fly {key} exited {p.returncode}:\n{p.stderr}")
    return json.loads((out / "summary.json").read_text())


def f2(x):
    return f"{x:.2f}"


def controllers(summary):
    c = summary["controllers"]
    return [(k, c[k]) for k in ORDER if k in c] + [(k, v) for k, v in c.items() if k not in ORDER]


def run_out(binary, *args):
    p = subprocess.run([str(binary), *args], cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"morphsim {' '.join(args)} exited {p.returncode}:\n{p.stderr}")
    return p.stdout


def plant_sections(binary):
    """The plant's own tables: trim, envelope, LPV fit and modes (no flight, no timing)."""
    out = []
    trim = run_out(binary, "trim").rstrip("\n")
    out.append("\n".join(["<!-- begin plant/trim -->", "### Trim of the calibrated aircraft (`morphsim trim`)", "",
                          "```", trim, "```", "<!-- end plant/trim -->", ""]))
    env = run_out(binary, "envelope", "--altitudes", ENVELOPE_ALTITUDES).rstrip("\n")
    out.append("\n".join(["<!-- begin plant/envelope -->", f"### The envelope (`morphsim envelope --altitudes {ENVELOPE_ALTITUDES}`)", "",
                          "```", env, "```", "<!-- end plant/envelope -->", ""]))
    lines = ["<!-- begin plant/lpv -->", "### The LPV fit (`morphsim lpv --degree D --json`)", "",
             "Fit residual max ||A_fit - A||_F / ||A||_F (and the same for B) over the 11 trim points:", "",
             "| degree | A | B |", "| --- | --- | --- |"]
    first = None
    for degree in (1, 2, 3):
        d = json.loads(run_out(binary, "lpv", "--degree", str(degree), "--json"))
        first = first or d
        label = f"{degree} (paper)" if degree == 1 else str(degree)
        lines.append(f"| {label} | {d['residual']['max_relative_a']:.1e} | {d['residual']['max_relative_b']:.1e} |")
    lines += ["", "Modes of the Jacobians (continuous time, degree 1; `re +- im i` rad/s, natural frequency wn, damping zeta):", "",
              "| xi | short period | phugoid | height |", "| --- | --- | --- | --- |"]
    for point in first["modes"]:
        if round(point["xi"], 6) not in (0.0, 0.5, 1.0):
            continue
        cells = []
        for name in ("short period", "phugoid", "height"):
            m = next((m for m in point["modes"] if m["name"] == name), None)
            if m is None:
                cells.append("-")
            elif m["im"] == 0:
                cells.append("about 0 (\\|re\\| < 1e-6)" if abs(m["re"]) < 1e-6 else f"{m['re']:.4f}")
            else:
                cells.append(f"{m['re']:.3f} +- {abs(m['im']):.3f}i (wn {m['natural_frequency_rad_s']:.2f}, zeta {m['damping_ratio']:.3f})")
        lines.append(f"| {point['xi']:.1f} | " + " | ".join(cells) + " |")
    lines += ["<!-- end plant/lpv -->", ""]
    out.append("\n".join(lines))
    return out


ENVELOPE_ALTITUDES = "0,1000,3000,5000,6000,7000,8000"


def scenario_section(key, summary):
    """The timing-free tables of one scenario, between begin/end markers."""
    lines = [f"<!-- begin {key} -->", f"### `{key}`", ""]
    lines.append(
        "| controller | passed | " + " | ".join(h for _, h in STATES)
        + " | elevator RMS / max (deg) | throttle RMS / max (%) | outside state box (steps) | fallbacks | ending |"
    )
    lines.append("| --- " * (7 + len(STATES)) + "|")
    for name, c in controllers(summary):
        dev = c["max_abs_dev"]
        u = c["input_use"]
        closed = name != "open-loop"
        lines.append(
            f"| {NAMES.get(name, name)} | {'yes' if c['passed'] else '**no**'} | "
            + " | ".join(f2(dev[k]) for k, _ in STATES)
            + (f" | {f2(u['elevator_rms_dev_deg'])} / {f2(u['elevator_max_abs_dev_deg'])}"
               f" | {f2(u['throttle_rms_dev_pct'])} / {f2(u['throttle_max_abs_dev_pct'])}" if closed else " | - | -")
            + f" | {c['constraint_violations']} | {c['solver']['fallbacks'] if closed else '-'} | {c['ending']} |"
        )
    lines.append("")
    # The criteria: each scenario's own, and an always-on one only where it failed.
    lines.append("| controller | criterion | verdict | measured |")
    lines.append("| --- | --- | --- | --- |")
    for name, c in controllers(summary):
        for r in c["criteria"]:
            if r["name"] in ALWAYS_ON and r["passed"]:
                continue
            detail = r["detail"].replace("|", "\\|")
            lines.append(f"| {NAMES.get(name, name)} | `{r['name']}` | {'pass' if r['passed'] else '**FAIL**'} | {detail} |")
    always = [n for n in ALWAYS_ON if all(any(r["name"] == n and r["passed"] for r in c["criteria"]) for _, c in controllers(summary))]
    if always:
        lines += ["", "Always-on criteria passed by every controller: " + ", ".join(f"`{n}`" for n in always) + "."]
    for name, c in controllers(summary):
        contacts = c.get("ground_contacts") or []
        if not contacts:
            continue
        lines += ["", f"Ground contacts ({NAMES.get(name, name)}):", ""]
        lines.append("| event | t (s) | airspeed (m/s) | ground roll (m) | sink rate (m/s) | xi |")
        lines.append("| --- | --- | --- | --- | --- | --- |")
        for g in contacts:
            cell = lambda k: f2(g[k]) if g.get(k) is not None else "-"
            lines.append(f"| {g['kind']} | {cell('time_s')} | {cell('airspeed_mps')} | {cell('ground_roll_m')}"
                         f" | {cell('sink_rate_mps')} | {cell('xi')} |")
    for name, c in controllers(summary):
        lpv = c.get("lpv_difference")
        if not lpv:
            continue
        w = lpv["window_s"]
        lines += ["", f"Nonlinear plant against the LPV model ({NAMES.get(name, name)}), max |difference|:", ""]
        lines.append("| window | " + " | ".join(h for _, h in STATES) + " |")
        lines.append("| --- " * (1 + len(STATES)) + "|")
        lines.append(f"| t < {w:g} s | " + " | ".join(f2(lpv["before_window"]["max_abs"][k]) for k, _ in STATES) + " |")
        lines.append("| whole run | " + " | ".join(f2(lpv["whole_run"]["max_abs"][k]) for k, _ in STATES) + " |")
    lines += ["<!-- end " + key + " -->", ""]
    return "\n".join(lines)


# What the morph buys, measured on one mission flown at several spans: the takeoff
# example (from the runway: NAV_TAKEOFF, a 3 km leg, a loiter), at xi = 0 (its
# short-span twin), 0.5 and 1 (the example itself).
MORPH_MISSION = "examples/takeoff"
MORPH_XI = (0.0, 0.5, 1.0)


# The same mission from airfields from sea level up, its runway moved there, on a
# standard day and a hot one (ISA plus this, deg C).
AIRFIELD_ELEVATIONS_M = (0.0, 1500.0, 2500.0)
HOT_DAY_ISA_OFFSET_C = 20.0


def fly_at_xi(binary, key, xi, tmp, elevation_m=None, isa_offset_c=None):
    """`key` flown with its initial xi replaced (the span the whole mission keeps) and,
    given `elevation_m`, its home (the runway) moved to that elevation; given
    `isa_offset_c`, on a day that much warmer than ISA."""
    text = (ROOT / "missions" / f"{key}.toml").read_text()
    at_xi, n = re.subn(r"(?m)^xi = [0-9.]+", f"xi = {xi}", text, count=1)
    if n != 1:
        sys.exit(f"{key}: no `xi = ` line in [initial] to set")
    name = f"{key.replace('/', '-')}-xi{xi:g}"
    if elevation_m is not None:
        # The runway moves, and every altitude (AMSL) with it: the same heights above home.
        home = re.search(r'(?m)^home = "([^,"]+),([^,"]+),([^,"]+),([^,"]+)"', at_xi)
        if home is None:
            sys.exit(f"{key}: no `home = ` line to move")
        shift = elevation_m - float(home[3])
        at_xi = re.sub(r"(?m)^altitude_m = ([0-9.]+)", lambda m: f"altitude_m = {float(m[1]) + shift:g}", at_xi)
        at_xi = at_xi.replace(home[0], f'home = "{home[1]},{home[2]},{elevation_m:g},{home[4]}"', 1)
        name += f"-field{elevation_m:g}"
    if isa_offset_c is not None:
        if re.search(r"(?m)^\[atmosphere\]", at_xi):
            sys.exit(f"{key}: has its own [atmosphere]")
        at_xi += f"\n[atmosphere]\nisa_offset_c = {isa_offset_c:g}\n"
        name += f"-isa{isa_offset_c:+g}"
    path = Path(tmp) / f"{name}.toml"
    path.write_text(at_xi)
    out = Path(tmp) / name
    p = subprocess.run([str(binary), "fly", str(path), "--out", str(out)], cwd=ROOT,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode not in (0, 1):
        sys.exit(f"morphsim fly {key} at xi = {xi} exited {p.returncode}:\n{p.stderr}")
    return json.loads((out / "summary.json").read_text())["controllers"]["mpc"]


def morph_runs(binary, tmp):
    """`MORPH_MISSION` flown with the span held at each of `MORPH_XI`: (xi, summary)."""
    return [(xi, fly_at_xi(binary, MORPH_MISSION, xi, tmp)) for xi in MORPH_XI]


def airfield_runs(binary, tmp):
    """`MORPH_MISSION` from each of `AIRFIELD_ELEVATIONS_M` at each of `MORPH_XI`, at ISA
    and on the hot day: (elevation, xi, summary at ISA, summary on the hot day)."""
    return [(h, xi, fly_at_xi(binary, MORPH_MISSION, xi, tmp, h), fly_at_xi(binary, MORPH_MISSION, xi, tmp, h, HOT_DAY_ISA_OFFSET_C))
            for h in AIRFIELD_ELEVATIONS_M for xi in MORPH_XI]


def airfield_section(runs):
    """The takeoff roll and liftoff airspeed against the field's elevation and xi."""
    lines = ["<!-- begin morph/airfields -->", "### Takeoff from the airfield", "",
             f"`missions/{MORPH_MISSION}.toml` with its runway, and its items' altitudes with it, moved to",
             f"each elevation, the span held at each xi as above, on a standard day (ISA) and a hot one",
             f"(`[atmosphere] isa_offset_c = {HOT_DAY_ISA_OFFSET_C:g}`: ISA+{HOT_DAY_ISA_OFFSET_C:g}). The liftoff airspeed is true",
             "airspeed: the thinner air of a high field or a hot day needs more of it, and the roll grows with it.", "",
             "| field elevation (m) | xi | roll, ISA (m) | liftoff, ISA (m/s) | passed, ISA"
             f" | roll, ISA+{HOT_DAY_ISA_OFFSET_C:g} (m) | liftoff, ISA+{HOT_DAY_ISA_OFFSET_C:g} (m/s) | passed, ISA+{HOT_DAY_ISA_OFFSET_C:g} |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    cell = lambda d, k: f"{d[k]:.1f}" if d.get(k) is not None else "-"
    liftoff = lambda c: next((g for g in c.get("ground_contacts") or [] if g["kind"] == "liftoff"), {})
    for h, xi, std, hot in runs:
        row = [f"{h:g}", f"{xi:g}"]
        for c in (std, hot):
            lift = liftoff(c)
            row += [cell(lift, "ground_roll_m"), cell(lift, "airspeed_mps"), "yes" if c["passed"] else "**no**"]
        lines.append("| " + " | ".join(row) + " |")
    lines += ["<!-- end morph/airfields -->", ""]
    return "\n".join(lines)


README = ROOT / "README.md"
README_BEGIN, README_END = "<!-- begin results/morph -->\n", "<!-- end results/morph -->"


def readme_morph(runs):
    """The README's short table of what the morph buys, from the same flights."""
    lines = ["| xi | ground roll to liftoff (m) | liftoff airspeed (m/s) | energy per km, whole mission (Wh/km) |",
             "| --- | --- | --- | --- |"]
    for xi, c in runs:
        lift = next((g for g in c.get("ground_contacts") or [] if g["kind"] == "liftoff"), {})
        cell = lambda d, k, f: f.format(d[k]) if d.get(k) is not None else "-"
        lines.append(f"| {xi:g} | {cell(lift, 'ground_roll_m', '{:.0f}')} | {cell(lift, 'airspeed_mps', '{:.1f}')}"
                     f" | {cell(c['energy'], 'per_km_wh', '{:.0f}')} |")
    return "\n".join(lines) + "\n"


def readme_block(text):
    """The generated block of README.md, and the text around it."""
    head, rest = text.split(README_BEGIN, 1)
    block, tail = rest.split(README_END, 1)
    return head, block, tail


def energy_cells(e):
    """A summary's energy as table cells: used (Wh), ground distance (km), per km (Wh/km), left (%)."""
    per_km = f"{e['per_km_wh']:.1f}" if e.get("per_km_wh") is not None else "-"
    return f"{e['used_wh']:.0f} | {e['ground_distance_km']:.2f} | {per_km} | {e['remaining_pct']:.1f}"


def morph_sections(runs):
    """The takeoff roll and the energy per km against xi, on the same mission."""
    lines = ["<!-- begin morph/takeoff -->", "### The morph as a takeoff aid", "",
             f"`missions/{MORPH_MISSION}.toml` flown with the span held at each xi (NAV_TAKEOFF at",
             "TKOFF_THR_MAX from rest, rotation at 1.1 x the 1 g stall speed, runway at 488 m). The",
             "ground roll counts from rest.", "",
             "From the liftoff the MPC climbs out on the steady climb at TKOFF_THR_MAX and TKOFF_LVL_PITCH",
             "(12 deg), never slower than 1.2 x stall: the climb-out columns are means from the liftoff to",
             "the level-off.", "",
             "| xi | rotation airspeed (m/s) | ground roll to rotation (m) | liftoff airspeed (m/s) | ground roll to liftoff (m)"
             " | climb-out airspeed (m/s) | climb-out pitch (deg) | climb rate (m/s) | passed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for xi, c in runs:
        r = c.get("rotation") or {}
        lift = next((g for g in c.get("ground_contacts") or [] if g["kind"] == "liftoff"), {})
        climb = c.get("climb_out") or {}
        cell = lambda d, k: f"{d[k]:.1f}" if d.get(k) is not None else "-"
        lines.append(f"| {xi:g} | {cell(r, 'airspeed_mps')} | {cell(r, 'ground_roll_m')} | {cell(lift, 'airspeed_mps')}"
                     f" | {cell(lift, 'ground_roll_m')} | {cell(climb, 'airspeed_mps')} | {cell(climb, 'pitch_deg')}"
                     f" | {cell(climb, 'climb_rate_mps')} | {'yes' if c['passed'] else '**no**'} |")
    lines += ["<!-- end morph/takeoff -->", ""]
    out = ["\n".join(lines)]
    lines = ["<!-- begin morph/energy -->", "### Energy per km against xi", "",
             f"The same flights of `missions/{MORPH_MISSION}.toml` (takeoff, climb, the leg and the loiter",
             "to the end of its duration): electrical energy drawn from the battery (docs/model.md,",
             "\"Electric propulsion\") over the distance flown over the ground.", "",
             "| xi | energy used (Wh) | ground distance (km) | energy per km (Wh/km) | battery left (%) |",
             "| --- | --- | --- | --- | --- |"]
    for xi, c in runs:
        lines.append(f"| {xi:g} | {energy_cells(c['energy'])} |")
    lines += ["<!-- end morph/energy -->", ""]
    out.append("\n".join(lines))
    return out


# The span schedule (MORPH_MODE 1, autopilot::pilot::morph): level flight's throttle
# against airspeed at these altitudes for fixed spans and for the schedule, and a
# mission (takeoff, climb, legs at 35 and 55 m/s, a loiter, a landing) flown at each
# fixed span and with the schedule.
SCHEDULE_ALTITUDES_M = (600.0, 3000.0)
SCHEDULE_AIRSPEEDS_MPS = (25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)
SCHEDULE_MISSION = "examples/morph-mission"
# Seconds a cruise is flown (the schedule's from a middle span: the morph and the
# settling), and the closing window its throttle is the mean of.
CRUISE_FIXED_S, CRUISE_AUTO_S, CRUISE_WINDOW_S = 30.0, 120.0, 10.0
# The schedule's cruise starts from the first of these spans that trims there.
CRUISE_AUTO_START_XI = (0.5, 1.0, 0.0)


def fly_text(binary, text, name, tmp):
    """A scenario given as text, flown by the MPC: (summary, rows of timeseries.csv),
    or None where the flight cannot start (no trim at its initial condition)."""
    import csv
    path = Path(tmp) / f"{name}.toml"
    path.write_text(text)
    out = Path(tmp) / name
    p = subprocess.run([str(binary), "fly", str(path), "--out", str(out)], cwd=ROOT,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode not in (0, 1):
        return None
    with open(out / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    return json.loads((out / "summary.json").read_text())["controllers"]["mpc"], rows


def cruise(binary, tmp, altitude_m, airspeed_mps, xi, automatic):
    """Level cruise: (mean throttle % over the closing window, xi at the end, passed), or None."""
    duration = CRUISE_AUTO_S if automatic else CRUISE_FIXED_S
    params = "[params]\nMORPH_MODE = 1\n" if automatic else ""
    text = (f'name = "cruise"\nduration_s = {duration:g}\ncontrollers = ["mpc"]\n[initial]\n'
            f"altitude_m = {altitude_m:g}\nairspeed_mps = {airspeed_mps:g}\nxi = {xi:g}\n{params}")
    name = f"cruise-{altitude_m:g}m-{airspeed_mps:g}mps-xi{xi:g}{'-auto' if automatic else ''}"
    flown = fly_text(binary, text, name, tmp)
    if flown is None:
        return None
    c, rows = flown
    tail = [r for r in rows if float(r["time_s"]) >= duration - CRUISE_WINDOW_S]
    throttle = sum(float(r["throttle_pct"]) for r in tail) / len(tail)
    return throttle, float(rows[-1]["xi"]), c["passed"]


def schedule_cruise_runs(binary, tmp):
    """For each altitude and airspeed: the fixed spans' cruises and the schedule's."""
    runs = []
    for h in SCHEDULE_ALTITUDES_M:
        for v in SCHEDULE_AIRSPEEDS_MPS:
            fixed = [cruise(binary, tmp, h, v, xi, False) for xi in MORPH_XI]
            auto = next((r for r in (cruise(binary, tmp, h, v, xi, True) for xi in CRUISE_AUTO_START_XI) if r), None)
            runs.append((h, v, fixed, auto))
    return runs


def schedule_mission_runs(binary, tmp):
    """`SCHEDULE_MISSION` at each fixed span, then with the schedule (from the short wing)."""
    runs = [(f"xi {xi:g}", fly_at_xi(binary, SCHEDULE_MISSION, xi, tmp)) for xi in MORPH_XI]
    text = (ROOT / "missions" / f"{SCHEDULE_MISSION}.toml").read_text()
    text, n = re.subn(r"(?m)^xi = [0-9.]+", "xi = 0", text, count=1)
    text, m = re.subn(r"(?m)^\[params\].*$", lambda p: p[0] + "\nMORPH_MODE = 1", text, count=1)
    if n != 1 or m != 1:
        sys.exit(f"{SCHEDULE_MISSION}: needs an `xi = ` line in [initial] and a [params] table")
    flown = fly_text(binary, text, f"{SCHEDULE_MISSION.replace('/', '-')}-auto", tmp)
    if flown is None:
        sys.exit(f"{SCHEDULE_MISSION} with MORPH_MODE 1 did not fly")
    runs.append(("automatic (MORPH_MODE 1)", flown[0]))
    return runs


def schedule_sections(cruise_runs, mission_runs):
    """The throttle of level flight against airspeed, and the mission's energy, per span policy."""
    lines = ["<!-- begin morph/schedule-cruise -->", "### The span schedule: throttle of level flight", "",
             "Level cruise flown at each altitude and airspeed: by the MPC holding the span (xi 0, 0.5, 1;",
             f"{CRUISE_FIXED_S:g} s) and by the autopilot in CRUISE with `MORPH_MODE` 1 ({CRUISE_AUTO_S:g} s from xi",
             f"{CRUISE_AUTO_START_XI[0]:g}, else the first of {', '.join(f'{x:g}' for x in CRUISE_AUTO_START_XI[1:])} that trims), the schedule choosing the span of",
             f"least power from the aircraft's trims. Mean throttle (%) over the last {CRUISE_WINDOW_S:g} s (power grows with",
             "it at one airspeed and altitude); \"-\": no trim at that span; a failed flight is marked.", ""]
    cell = lambda r: "-" if r is None else f"{r[0]:.1f}" + ("" if r[2] else " (**failed**)")
    for h in SCHEDULE_ALTITUDES_M:
        lines += [f"At {h:g} m:", "", "| airspeed (m/s) | xi 0 | xi 0.5 | xi 1 | automatic | automatic's xi |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for hh, v, fixed, auto in cruise_runs:
            if hh != h:
                continue
            lines.append(f"| {v:g} | " + " | ".join(cell(r) for r in fixed) + f" | {cell(auto)} | "
                         + ("-" if auto is None else f"{auto[1]:.2f}") + " |")
        lines.append("")
    lines += ["<!-- end morph/schedule-cruise -->", ""]
    out = ["\n".join(lines)]
    lines = ["<!-- begin morph/schedule-mission -->", "### The span schedule: a mission's energy", "",
             f"`missions/{SCHEDULE_MISSION}.toml` (NAV_TAKEOFF, a climb at 35 m/s, a 35 m/s leg, a 55 m/s",
             "leg, a loiter at 35 m/s, NAV_LAND) flown at each fixed span and with `MORPH_MODE` 1 from the",
             "short wing: electrical energy drawn from the battery.", "",
             "| span | energy used (Wh) | ground distance (km) | energy per km (Wh/km) | battery left (%) | passed |",
             "| --- | --- | --- | --- | --- | --- |"]
    for label, c in mission_runs:
        lines.append(f"| {label} | {energy_cells(c['energy'])} | {'yes' if c['passed'] else '**no**'} |")
    lines += ["<!-- end morph/schedule-mission -->", ""]
    out.append("\n".join(lines))
    return out


SWEEP_AMPLITUDE = "disturbance[0].lift_n,disturbance[0].drag_n,disturbance[0].moment_nm"
SWEEP_ARGS = ["--set", SWEEP_AMPLITUDE + "=120..360:30", "--set", "morph[0].end_s=40..70:30"]


def sweep(binary, out):
    """The paper's robustness check with its disturbance scaled and two morph speeds."""
    args = [str(binary), "sweep", str(ROOT / "missions/paper/robustness-check.toml"), "--out", str(out), *SWEEP_ARGS]
    p = subprocess.run(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"morphsim sweep exited {p.returncode}:\n{p.stderr}")
    import csv
    with open(out / "sweep.csv") as f:
        return list(csv.DictReader(f))


def sweep_section(rows):
    amp_key = SWEEP_AMPLITUDE.split(",")[0]
    lines = [
        "<!-- begin sweep/robustness-check -->",
        "### Sweep: how much disturbance before it fails",
        "",
        "`morphsim sweep missions/paper/robustness-check.toml " + " ".join(f"'{a}'" if a.startswith("d") or a.startswith("m") else a for a in SWEEP_ARGS) + "`:",
        "lift, drag and moment scaled together (N, N m), the morph ending at 40 s (a 30 s morph, the",
        "fastest the actuator allows) or 70 s (60 s), one seed (the scenario has no gusts), judged by",
        "the scenario's own criteria. Max |dV| (m/s) / |dtheta| (deg) / |dh| (m) at three amplitudes.",
        "",
        "| controller | morph | largest passing amplitude | at 120 | at 240 | at 360 | first failure |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for ctrl in ORDER:
        for end in ("40", "70"):
            rs = [r for r in rows if r["controller"] == ctrl and r["morph[0].end_s"] == end]
            if not rs:
                continue
            rs.sort(key=lambda r: float(r[amp_key]))
            passing = [r for r in rs if r["passed"] == "true"]
            failing = [r for r in rs if r["passed"] != "true"]
            def at(a):
                r = next((r for r in rs if float(r[amp_key]) == a), None)
                return "-" if r is None else " / ".join(f2(float(r[f"max_abs_dev_{k}"])) for k in ("airspeed_mps", "theta_deg", "altitude_m"))
            first = failing[0] if failing else None
            lines.append(
                f"| {NAMES[ctrl]} | {float(end) - 10:g} s | {float(passing[-1][amp_key]):g} | " if passing else f"| {NAMES[ctrl]} | {float(end) - 10:g} s | none | "
            )
            lines[-1] += f"{at(120)} | {at(240)} | {at(360)} | " + (
                f"{float(first[amp_key]):g}: {first['failed_criteria']}" if first else "none") + " |"
    lines += ["<!-- end sweep/robustness-check -->", ""]
    return "\n".join(lines)


# The candidates for the served default (issue: a robust default that wins): the MPC
# family with and without the offset-free estimator and the retuned Q, each flown on
# the paper's checks and the binding cases. A bare scenario gets the candidate as a
# [controller] table, a mission scenario as the CTRL_ parameters a ground station sets.
CANDIDATE_SCENARIOS = [
    "paper/controller-check",
    "paper/robustness-check",
    "robust/paper-point-periodic-120",
    "robust/paper-point-gust-light",
    "robust/paper-point-gust-moderate",
    "robust/paper-point-turbulence-auto",
    "envelope/quiet-morph-1000m",
    "envelope/quiet-morph-8000m",
    "faults/throttle-loss-auto",
    "examples/rectangle-morph",
]
# (label, controller, offset-free, Q_V = Q_h = 1000)
CANDIDATES = [
    (f"{NAMES[kind]}{', offset-free' if of else ''}{', Q_V = Q_h = 1000' if q else ''}", kind, of, q)
    for kind in ("mpc", "tube") for of in (False, True) for q in (False, True)
]
RETUNED_Q = 1000.0
# The done-when on the paper's checks: max |dV| m/s, max |dh| m.
DONE_DV_MPS, DONE_DH_M = 0.3, 0.5


def candidate_text(text, offset_free, retuned):
    """The scenario file with the candidate's settings added."""
    if "[[mission_item]]" in text or "mission_file" in text:
        keys = (["CTRL_OFFSETFREE = 1"] if offset_free else []) + (
            [f"CTRL_Q_V = {RETUNED_Q}", f"CTRL_Q_H = {RETUNED_Q}"] if retuned else [])
        header = "[params]"
    else:
        keys = [f"state_weight = [{RETUNED_Q}, 10.0, 10.0, 10.0, {RETUNED_Q}]"] if retuned else []
        header = "[controller]"
        if offset_free and "[controller.offset_free]" not in text:
            text += "\n[controller.offset_free]\nenabled = true\ntime_constant_s = 0.5\n"
    if not keys:
        return text
    pattern = r"^" + re.escape(header) + r"\s*$"
    if re.search(pattern, text, flags=re.M):
        return re.sub(pattern, header + "\n" + "\n".join(keys), text, count=1, flags=re.M)
    return text + f"\n{header}\n" + "\n".join(keys) + "\n"


def candidate_runs(binary, tmp):
    """{(label, scenario): that controller's summary} over CANDIDATES x CANDIDATE_SCENARIOS."""
    runs = {}
    for key in CANDIDATE_SCENARIOS:
        text = (ROOT / "missions" / f"{key}.toml").read_text()
        for i, (label, kind, of, q) in enumerate(CANDIDATES):
            path = Path(tmp) / f"candidate-{i}-{key.replace('/', '-')}.toml"
            path.write_text(candidate_text(text, of, q))
            out = Path(tmp) / f"candidate-{i}-{key.replace('/', '-')}"
            p = subprocess.run([str(binary), "fly", str(path), "--controller", kind, "--out", str(out)],
                               cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
            if p.returncode not in (0, 1):
                sys.exit(f"morphsim fly {key} ({label}) exited {p.returncode}:\n{p.stderr}")
            runs[(label, key)] = json.loads((out / "summary.json").read_text())["controllers"][kind]
    return runs


def candidate_cell(c):
    dev = c["max_abs_dev"]
    notes = []
    if c["solver"]["fallbacks"]:
        notes.append(f"{c['solver']['fallbacks']} fb")
    if any(r["name"] == "no_stall" and not r["passed"] for r in c["criteria"]):
        notes.append("stall")
    return f"{f2(dev['airspeed_mps'])} / {f2(dev['altitude_m'])}" + (f" ({', '.join(notes)})" if notes else "")


def candidates_section(runs):
    lines = [
        "<!-- begin candidates/default -->",
        "### Candidates for the served default",
        "",
        "Each candidate flies each scenario (`scripts/results.py`: the scenario file with the",
        "candidate's `[controller]` table, or for a mission the `CTRL_OFFSETFREE`, `CTRL_Q_V` and",
        "`CTRL_Q_H` parameters). Cells: max |dV| (m/s) / max |dh| (m) from the trim over the",
        "flight, with the fallbacks (fb) and a failed `no_stall`. \"Meets\" is the issue's",
        f"done-when: both paper checks within |dV| <= {DONE_DV_MPS} m/s and |dh| <= {DONE_DH_M} m, and",
        "`robust/paper-point-gust-moderate` without a stall or a fallback.",
        "",
        "| candidate | " + " | ".join(f"`{k}`" for k in CANDIDATE_SCENARIOS) + " | meets |",
        "| --- " * (len(CANDIDATE_SCENARIOS) + 2) + "|",
    ]
    for label, _, _, _ in CANDIDATES:
        cells = [candidate_cell(runs[(label, k)]) for k in CANDIDATE_SCENARIOS]
        checks = [runs[(label, k)]["max_abs_dev"] for k in ("paper/controller-check", "paper/robustness-check")]
        gust = runs[(label, "robust/paper-point-gust-moderate")]
        meets = all(d["airspeed_mps"] <= DONE_DV_MPS and d["altitude_m"] <= DONE_DH_M for d in checks) and (
            gust["solver"]["fallbacks"] == 0 and all(r["passed"] for r in gust["criteria"] if r["name"] == "no_stall"))
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {'yes' if meets else 'no'} |")
    lines += ["<!-- end candidates/default -->", ""]
    return "\n".join(lines)


def timing_section(results):
    """Wall time of each controller's flight as a ratio to the MPC's in the same run."""
    lines = [
        "## Timing (this machine, this run)",
        "",
        "Wall time of each flight (setup excluded) divided by the MPC's flight of the same",
        "scenario in the same run; the LQR solves no QP. Not checked by the staleness test.",
        "",
        "| scenario | " + " | ".join(NAMES[k] for k in ORDER[1:4]) + " |",
        "| --- " * 4 + "|",
    ]
    for key, s in results:
        c = s["controllers"]
        if "mpc" not in c or c["mpc"]["wall_s"] <= 0 or not any(k in c for k in ORDER[1:4]):
            continue
        ref = c["mpc"]["wall_s"]
        cells = [f"{c[k]['wall_s'] / ref:.2f}" if k in c else "-" for k in ORDER[1:4]]
        lines.append(f"| `{key}` | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def header():
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    return "\n".join([
        "# Results",
        "",
        "<!-- Generated by scripts/results.sh; do not edit. tests/docs.rs checks the tables against a fresh run. -->",
        "",
        f"Generated {datetime.date.today().isoformat()} at commit `{commit}`{' (with uncommitted changes)' if dirty else ''}"
        f" on {os.cpu_count()} cores, {platform.machine()}, by `bash scripts/results.sh`.",
        "",
        "Every scenario below is flown by `morphsim fly missions/<scenario>.toml` (the paper's",
        "controller-check and robustness-check with `--controller all`). Deviations are the",
        "maximum |deviation| from the trim at the current xi over the whole flight; input use is",
        "RMS / max deviation from the trim input; \"outside state box\" counts steps outside the",
        "state limits; \"fallbacks\" counts control steps that used a fallback. The criteria table",
        "lists each scenario's own criteria and any always-on criterion (`no_stall`,",
        "`no_departure`, `no_overspeed`, `no_hard_landing`, `stays_valid`) that failed.",
        "",
    ])


def render(binary, keys, tmp):
    results = []
    for key in keys:
        results.append((key, fly(binary, key, Path(tmp) / key.replace("/", "-"))))
    return results


def sections(text):
    return {m.group(1): m.group(0) for m in re.finditer(r"<!-- begin (\S+) -->\n.*?<!-- end \1 -->", text, re.S)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True, help="the morphsim binary")
    ap.add_argument("--check", action="store_true", help="compare with docs/results.md instead of writing it")
    ap.add_argument("--only", nargs="*", help="scenarios to fly, e.g. paper/model-check (default: all)")
    args = ap.parse_args()
    if args.only and not args.check:
        ap.error("--only flies a subset, which only --check can use: the document holds every scenario")
    all_keys = [k for _, keys in scenarios() for k in keys]
    keys = args.only or all_keys
    unknown = [k for k in keys if k not in all_keys]
    if unknown:
        sys.exit(f"not a documented scenario: {', '.join(unknown)}")
    with tempfile.TemporaryDirectory(prefix="morphsim-results-") as tmp:
        results = dict(render(args.bin, keys, tmp))
        plant = plant_sections(args.bin)
        runs = morph_runs(args.bin, tmp)
        morph = morph_sections(runs) + [airfield_section(airfield_runs(args.bin, tmp))]
        morph += schedule_sections(schedule_cruise_runs(args.bin, tmp), schedule_mission_runs(args.bin, tmp))
        readme = readme_morph(runs)
        sweep_rows = None if (args.check or args.only) else sweep(args.bin, Path(tmp) / "sweep")
        candidates = None if args.only else candidates_section(candidate_runs(args.bin, tmp))
    if args.check:
        documented = sections(DOC.read_text()) if DOC.exists() else {}
        stale = False
        fresh_plant = sections("\n".join(plant + morph + ([candidates] if candidates else [])))
        for key, text in fresh_plant.items():
            if documented.get(key) != text:
                stale = True
                sys.stdout.writelines(difflib.unified_diff(
                    (documented.get(key, "") + "\n").splitlines(True), (text + "\n").splitlines(True),
                    f"docs/results.md ({key})", f"fresh run ({key})"))
        if sorted(k for k in documented if k.split("/")[0] not in ("sweep", "plant", "morph", "candidates")) != sorted(all_keys):
            stale = True
            print(f"documented scenarios {sorted(documented)} are not the scenario files {sorted(all_keys)}")
        for key in keys:
            fresh = scenario_section(key, results[key]).rstrip("\n")
            old = documented.get(key, "")
            if fresh != old:
                stale = True
                sys.stdout.writelines(difflib.unified_diff(
                    (old + "\n").splitlines(True), (fresh + "\n").splitlines(True),
                    f"docs/results.md ({key})", f"fresh run ({key})"))
        documented_readme = readme_block(README.read_text())[1]
        if documented_readme != readme:
            stale = True
            sys.stdout.writelines(difflib.unified_diff(
                documented_readme.splitlines(True), readme.splitlines(True), "README.md (results/morph)", "fresh run"))
        if stale:
            print("\ndocs/results.md or README.md is stale: run `bash scripts/results.sh` and commit them.")
            sys.exit(1)
        print(f"docs/results.md matches a fresh run of {len(keys)} scenarios")
        return
    body = [header(), "## The plant\n"] + plant
    for title, group in scenarios():
        group = [k for k in group if k in results]
        if group:
            body.append(f"## {title}\n")
            body += [scenario_section(k, results[k]) for k in group]
            if sweep_rows and group[0].startswith("paper/"):
                body.append(sweep_section(sweep_rows))
            if candidates and group[0].startswith("robust/"):
                body.append(candidates)
            if group[0].startswith("examples/"):
                body += morph

    body.append(timing_section([(k, results[k]) for k in keys]))
    DOC.write_text("\n".join(body))
    head, _, tail = readme_block(README.read_text())
    README.write_text(head + README_BEGIN + readme + README_END + tail)
    print(f"wrote {DOC.relative_to(ROOT)} ({len(keys)} scenarios)")


if __name__ == "__main__":
    main()
