#!/usr/bin/env bash
# Regenerates docs/bench.md: the criterion control-step bench, the control steps of the
# paper's scenarios (median, p99), the sweep rate and the served load (bench-load), each
# beside its reference measured in the same run (see scripts/bench.py). Arguments go to
# bench.py: --reference-bin OLD (a reference server for bench-load), --quick --out FILE
# (a 5 s bench-load: checks the script without making the file's numbers).
set -euo pipefail
cd "$(dirname "$0")/.."
# CARGO_TARGET_DIR, if set, holds the build (and criterion's estimates, which bench.py reads there);
# made absolute, as criterion resolves it from the bench's own directory.
if [ -n "${CARGO_TARGET_DIR:-}" ]; then
    CARGO_TARGET_DIR="$(realpath -m "$CARGO_TARGET_DIR")"
    export CARGO_TARGET_DIR
fi
cargo build --release --locked --quiet --bin morphsim
exec python3 scripts/bench.py --bin "${CARGO_TARGET_DIR:-target}/release/morphsim" "$@"
