"""The user examples in missions/examples/ run as a user runs them, against `morphsim serve`."""

import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLES = ROOT / "missions" / "examples"


def run_example(server, name, *args, timeout=240):
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / name), "--connect", server.out_url_pymavlink, "--timeout", str(timeout - 20), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert result.returncode == 0, f"{name} failed:\n{result.stdout}\n{result.stderr}\n{server.log()}"
    return result.stdout


@pytest.mark.flight
def test_climb_and_morph_example(start_server):
    out = run_example(start_server("--speedup", "20"), "climb_and_morph.py", "--climb", "50")
    assert "morphed to xi = 1.000" in out, out
    within = float(out.split("altitude stayed within ")[1].split(" m")[0])
    assert within < 2.0, out


@pytest.mark.flight
def test_airspeed_sweep_example(start_server):
    out = run_example(start_server("--speedup", "20"), "airspeed_sweep.py", "--speeds", "34,46")
    rows = [line.split() for line in out.splitlines() if line.strip() and line.split()[0].replace(".", "").isdigit()]
    assert len(rows) == 2, out
    slow, fast = (float(r[0]) for r in rows)
    assert abs(slow - 34) < 0.3 and abs(fast - 46) < 0.3, out
    # Flying faster on the same wing needs less angle of attack, so the nose comes down.
    assert float(rows[1][1]) < float(rows[0][1]), out
