#!/usr/bin/env bash
# Rewrites the parameter table in docs/commands-and-parameters.md (between its
# `<!-- begin params -->` and `<!-- end params -->` markers) from the definitions,
# as `morphsim params --markdown` prints them; tests/docs.rs checks it.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin morphsim
target/release/morphsim params --markdown > target/params-table.md
python3 - <<'PY'
from pathlib import Path
doc = Path("docs/commands-and-parameters.md")
text = doc.read_text()
begin, end = "<!-- begin params -->\n", "<!-- end params -->"
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
doc.write_text(head + begin + Path("target/params-table.md").read_text() + end + tail)
PY
