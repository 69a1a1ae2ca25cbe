#!/usr/bin/env bash
# Creates <repo>/.venv with the real MAVLink clients the Python tests drive:
# pymavlink, MAVSDK-Python 4.x (native binding, no mavsdk_server), the gRPC
# MAVSDK-Python API as `mavsdk-grpc` (imported as mavsdk_grpc beside MAVSDK 4; it
# bundles mavsdk_server), MAVProxy and pytest.
# Idempotent: when the venv already has the pinned versions it only checks and exits.
# MAVProxy is installed with --no-deps because its full dependency set pulls GUI
# toolkits (wxPython, matplotlib, opencv) that a headless test never uses; its console
# needs only pymavlink, pyserial and defusedxml.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${MORPHSIM_VENV:-$root/.venv}"
python="${PYTHON:-python3}"

# One place for the versions, so a CI run and a developer run test the same clients.
pins=(
  "pymavlink==2.4.50"
  "mavsdk>=4,<5"
  "mavsdk-grpc>=4,<5"
  "pyserial"
  "defusedxml"
  "pytest"
  "pytest-timeout"
  "pytest-xdist"
  "dronekit2==3.0.0"
)
mavproxy_pin="MAVProxy==1.8.75"
stamp="$venv/.morphsim-deps"
want="$(printf '%s\n' "${pins[@]}" "$mavproxy_pin")"

if [[ -x "$venv/bin/python" && -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
  exit 0
fi

if [[ ! -x "$venv/bin/python" ]]; then
  "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${pins[@]}"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps "$mavproxy_pin"
# Import check: fail here, with a clear message, rather than in the middle of a test.
"$venv/bin/python" -c "import pymavlink.mavutil, mavsdk, mavsdk_grpc, MAVProxy, serial, defusedxml, pytest"
printf '%s\n' "$want" > "$stamp"
