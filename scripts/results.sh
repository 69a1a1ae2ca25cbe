#!/usr/bin/env bash
# Regenerates docs/results.md: builds the release binary, flies every documented
# scenario (missions/{paper,robust,envelope,faults,examples}/*.toml) with
# `morphsim fly` and writes their tables, the machine, the date and the commit; then
# reruns the attacks of docs/hardening.md (scripts/attacks.py) and writes their figures.
#   bash scripts/results.sh            # write docs/results.md
#   bash scripts/results.sh --check    # compare a fresh run with docs/results.md
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin morphsim
python3 scripts/results.py --bin target/release/morphsim "$@"
# docs/hardening.md's attack table: rerun the attacks (or, with --check, its rows).
if [[ " $* " == *" --check "* ]]; then
    exec python3 scripts/attacks.py --check
fi
exec python3 scripts/attacks.py
