#!/usr/bin/env bash
# Stage 2 of the yielding study (docs/yielding.md, section 8): every stage2_*.toml (one
# placement each, relaxed 5e5 once and shared by its points, its Pe = 0 control inside), in two
# lanes of one worker each, each file's own command (the --out at the top of the file).
# Finished points are skipped, a killed point resumes from its checkpoint and a finished
# relaxation is kept (OUT/_relaxed/), so this can be rerun until every point is done:
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage2.sh &
#   # logs: studies/yielding/logs/stage2_<lane>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
RD=${RUSTDROPS:-rustdrops}
lane() {
    local name=$1; shift
    for f in "$@"; do
        out=$(sed -n 's/^#   rustdrops sweep .* --out \([^ ]*\) .*/\1/p' "studies/yielding/$f.toml")
        echo "## $(date -u +%FT%TZ) $f -> $out"
        "$RD" sweep "studies/yielding/$f.toml" --out "$out" --workers 1 || echo "## $f: exit $?"
    done >> "studies/yielding/logs/stage2_$name.log" 2>&1
}
# Phi = 0.9 first (stage 1 left it unconverged), then Phi = 0.8 (stage 1's seed 0 converged)
lane a stage2_rough_stokes_phi0.9_s0 stage2_rough_stokes_phi0.9_s2 stage2_rough_stokes_phi0.8_s2 &
lane b stage2_rough_stokes_phi0.9_s1 stage2_rough_stokes_phi0.8_s1 stage2_rough_stokes_phi0.8_s0 &
wait
