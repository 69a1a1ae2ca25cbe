#!/usr/bin/env bash
# The whole test suite, as CI runs it: Rust unit, integration and CLI tests,
# then the Python MAVLink clients against the real binary.
# Installs what the tests need on a fresh machine; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --workspace --all-targets --locked
cargo test --workspace --locked -- --test-threads 2

# Real MAVLink clients from PyPI (pymavlink, MAVSDK, MAVProxy) against `morphsim serve`.
bash tests/python/run.sh
