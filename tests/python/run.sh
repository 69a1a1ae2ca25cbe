#!/usr/bin/env bash
# The real-client MAVLink tests: creates/refreshes .venv (pymavlink, MAVSDK 4.x,
# MAVProxy) and runs pytest on tests/python against `morphsim serve`.
# Extra arguments go to pytest (e.g. `-m flight` for the flight-behaviour tests only).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
bash tests/python/setup-venv.sh
# The fixtures build the binary with cargo; build it here once so a compile error is
# reported as such and not as a test failure.
cargo build --quiet --bin morphsim
set +e
# The clients mostly wait on simulated time, so two workers halve the wall time on
# CI's two cores; MORPHSIM_PYTEST_WORKERS=0 runs them in one process.
workers="${MORPHSIM_PYTEST_WORKERS:-2}"
if [[ "$workers" == 0 ]]; then
  .venv/bin/python -m pytest tests/python "$@"
else
  .venv/bin/python -m pytest tests/python -n "$workers" "$@"
fi
code=$?
set -e
# pytest's 5 means "no test collected" (e.g. `-m flight -k nothing`): not a failure.
if [[ $code -eq 5 ]]; then
  exit 0
fi
exit $code
