#!/usr/bin/env bash
# Stage 3c of the yielding study (docs/yielding.md, section 8.1): stage 3's Pe d = 0.2, then its
# Pe = 0 control, to t_sim = 4e6 on placements 1 and 2 of Phi = 0.9 (placement 0 arrested
# there), from stage 2's relaxed states (copied into stage 3's --out _relaxed/, so the sweep
# does not relax again), one lane of one worker per placement; ~1.7 h per lane. Rerun to go on
# (points resume from their checkpoints):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage3c.sh &
#   # logs: studies/yielding/logs/stage3c_s<seed>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
for s in 1 2; do
    out=$(out_of "stage3c_rough_stokes_phi0.9_s$s")
    mkdir -p "$out/_relaxed"
    cp -n "${out/stage3_/stage2_}"/_relaxed/*.bin "$out/_relaxed/" 2>/dev/null || true
done
lane stage3c_s1 stage3c_rough_stokes_phi0.9_s1 &
lane stage3c_s2 stage3c_rough_stokes_phi0.9_s2 &
wait
