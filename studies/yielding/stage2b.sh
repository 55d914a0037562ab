#!/usr/bin/env bash
# Stage 2, after stage2.sh: the smooth-walled twin at Phi = 0.9 (stage2_smooth_stokes_phi0.9_s0)
# on both cores. Waits for a running stage2.sh to finish first; rerunnable like it.
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage2b.sh &
#   # log: studies/yielding/logs/stage2b.log
set -uo pipefail
cd "$(dirname "$0")/../.."
RD=${RUSTDROPS:-rustdrops}
while pgrep -f "bash studies/yielding/stage2.sh" > /dev/null; do sleep 30; done
f=stage2_smooth_stokes_phi0.9_s0
out=$(sed -n 's/^#   rustdrops sweep .* --out \([^ ]*\) .*/\1/p' "studies/yielding/$f.toml")
{
    echo "## $(date -u +%FT%TZ) $f -> $out"
    "$RD" sweep "studies/yielding/$f.toml" --out "$out" --workers 2 || echo "## $f: exit $?"
} >> studies/yielding/logs/stage2b.log 2>&1
