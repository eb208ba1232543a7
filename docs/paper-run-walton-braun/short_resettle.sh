#!/bin/bash
# The branch of `make paper-wb` reported here: once runs/punch-paper-wb has finished its fill and settle
# (state.json at phase settle_level, restart/settle_fill.restart written after the levelling), copy it to
# runs/punch-paper-wb-short-resettle, cut the copy's settle after the levelling to one chunk (2000 steps,
# [settle] max_time 0.03686 s; the fill's settle is done and unchanged), and resume the copy: one chunk of
# settling, the punch start, the indentation to 10%, analysis, tracking and report. Run from the checkout,
# beside (or after) `make paper-wb`:
#     docs/paper-run-walton-braun/short_resettle.sh
set -euo pipefail
MAIN=runs/punch-paper-wb
BRANCH=runs/punch-paper-wb-short-resettle
until grep -q '"phase": "settle_level"' "$MAIN/state.json" 2>/dev/null; do sleep 10; done
sleep 5
rm -rf "$BRANCH"
mkdir -p "$BRANCH"
cp -a "$MAIN"/{fill.data,in.liggghts,punch.stl,restart,scene.toml,state.json,simulate.log,snapshots} "$BRANCH"/
.venv/bin/python - "$BRANCH/scene.toml" <<'PY'
import re
import sys
from pathlib import Path

path = Path(sys.argv[1])
text, changes = re.subn(r"^max_time = 2\.5 ", "max_time = 0.03686  # VARIANT: the settle after levelling cut to one chunk "
                        "(2000 steps); was 2.5\n#", path.read_text(), flags=re.M)
text, names = re.subn(r'^name = "punch-paper-wb"', 'name = "punch-paper-wb-short-resettle"', text, flags=re.M)
assert changes == 1 and names == 1, (changes, names)
path.write_text(text)
PY
.venv/bin/forcechains run "$BRANCH/scene.toml" --engine liggghts --out "$BRANCH"
