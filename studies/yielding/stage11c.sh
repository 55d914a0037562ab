#!/usr/bin/env bash
# Stage 11 and 12 at L = 128, placement 4 only: stage11b.sh's second lane, stopped by hand in its
# relaxation on 2026-12-21 to leave the cores to stage 11 (logs/stage11b_s4.log: exit 143),
# restarted here; run twice that day, the second run resuming from the first's checkpoint
# (docs/yielding.md, section 8.6):
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 10 bash studies/yielding/stage11c.sh &
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
tag=phi0.9_L128_s4
lane stage11b_s4 "stage11_age_fss_$tag"
cp "studies/yielding/runs/stage11_age_fss_phi0.9/L128/s4/L=128/Pe=0.0/seed=4/t_sim=4000000.0/final_state.bin" \
    "$K/stage11_fss_${tag}_aged.bin" && lane stage11b_s4 "stage12_aged_fss_$tag"
