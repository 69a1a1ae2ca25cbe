#!/usr/bin/env bash
# Regenerates docs/bench.md: the criterion control-step bench and the sweep rate,
# each beside its reference measured in the same run (see scripts/bench.py).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked --quiet --bin morphsim
exec python3 scripts/bench.py --bin target/release/morphsim "$@"
