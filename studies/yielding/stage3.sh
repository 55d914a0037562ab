#!/usr/bin/env bash
# Stage 3 of the yielding study (docs/yielding.md, section 8): stage 2's smallest drives and
# their controls run to t_sim = 4e6 (a strain of order 0.1-0.6 instead of 1-9 %), each
# placement from stage 2's relaxed state (copied into its --out's _relaxed/, so the sweep does
# not relax again), in two lanes of one worker each. ~3 core-h per placement (one point
# ~1 h on one core); rerun to go on (points resume from their checkpoints):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage3.sh &
#   # logs: studies/yielding/logs/stage3_<lane>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
prepare() {  # stage 2's relaxed state into stage 3's --out
    local f=$1 out
    out=$(out_of "$f")
    mkdir -p "$out/_relaxed"
    cp -n "${out/stage3_/stage2_}"/_relaxed/*.bin "$out/_relaxed/" 2>/dev/null || true
}
for f in studies/yielding/stage3_*.toml; do prepare "$(basename "$f" .toml)"; done
lane stage3_a stage3_rough_stokes_phi0.9_s0 stage3_rough_stokes_phi0.9_s2 \
    stage3_rough_stokes_phi0.8_s2 &
lane stage3_b stage3_rough_stokes_phi0.9_s1 stage3_rough_stokes_phi0.8_s1 \
    stage3_rough_stokes_phi0.8_s0 &
wait
