#!/usr/bin/env bash
# Stage 10 of the yielding study (docs/yielding.md, section 8.5): Pe d = 1.6 and its control
# from the three aged states, after stage9.sh has finished (it waits for it), each sweep on two
# workers (its two points):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage10.sh &  # logs/stage10.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
while pgrep -f "bash studies/yielding/stage[79].sh" > /dev/null; do sleep 60; done
for s in 0 1 2; do
    f=stage10_bracket_phi0.9_s$s
    { echo "## $(date -u +%FT%TZ) $f -> $(out_of $f)"
      "$RD" sweep "studies/yielding/$f.toml" --out "$(out_of $f)" --workers 2 || echo "## exit $?"
    } >> studies/yielding/logs/stage10.log 2>&1
done
