#!/usr/bin/env bash
# The whole test suite, as CI runs it: Rust unit, integration and CLI tests,
# then the Python MAVLink clients against the real binary.
# Installs what the tests need on a fresh machine; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --workspace --all-targets --locked
# Two halves of the Rust suite at once: most test binaries hold a few long tests and
# would leave a core idle. The cross-crate tests' output is printed when both are done.
# `--workspace --test cross` rather than `-p morphsim-tests`: the same package set as
# the build, so the same features and nothing rebuilt.
cross_log="$(mktemp)"
cargo test --workspace --test cross --locked -- --test-threads 2 >"$cross_log" 2>&1 &
cross_pid=$!
status=0
cargo test --workspace --exclude morphsim-tests --locked -- --test-threads 2 || status=$?
wait "$cross_pid" || status=$?
cat "$cross_log"
rm -f "$cross_log"
if [[ $status -ne 0 ]]; then
  echo "Rust tests failed" >&2
  exit "$status"
fi

# Real MAVLink clients from PyPI (pymavlink, MAVSDK, MAVProxy) against `morphsim serve`.
bash tests/python/run.sh
