#!/usr/bin/env bash
# The whole test suite, as CI runs it: Rust unit, integration and CLI tests.
# Installs what the tests need on a fresh machine; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --workspace --all-targets --locked
cargo test --workspace --locked -- --test-threads 2
