#!/usr/bin/env bash
# Stage 5 of the yielding study (docs/yielding.md, section 8.4): stage 2's Phi = 0.9 rough-walled
# flow curve (d = 0.5, Pe d = 0.05, 0.2 for 4e5, 0.8, 3.2 for 2e5, the Pe = 0 control; relaxed
# 5e5, shared) again with the engine whose droplet forces conserve momentum, placements 0-2;
# then stage 4's placement 0 (Pe d = 0.2 and its control to 4e6, two workers) from stage 5's
# relaxed state of the same placement (the same relaxation: the sweep finds it in _relaxed/).
# Two lanes of one worker; rerun to go on (points resume from their checkpoints):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage5.sh &
#   # logs: studies/yielding/logs/stage5_<lane>.log, stage4_s0.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
lane stage5_a stage5_rough_stokes_phi0.9_s0 stage5_rough_stokes_phi0.9_s2 &
(
    lane stage5_b stage5_rough_stokes_phi0.9_s1
    src=$(out_of stage5_rough_stokes_phi0.9_s0)/_relaxed
    dst=$(out_of stage4_rough_stokes_phi0.9_s0)/_relaxed
    # placement 0's relaxation, once lane a has made it (first in its lane)
    while [ ! -d "$src" ] || ! ls "$src"/*.bin > /dev/null 2>&1; do sleep 60; done
    mkdir -p "$dst" && cp -n "$src"/*.bin "$dst"/
    f=stage4_rough_stokes_phi0.9_s0
    echo "## $(date -u +%FT%TZ) $f -> $(out_of $f)" >> studies/yielding/logs/stage4_s0.log
    "$RD" sweep "studies/yielding/$f.toml" --out "$(out_of $f)" --workers 2 \
        >> studies/yielding/logs/stage4_s0.log 2>&1
) &
wait
