#!/usr/bin/env bash
# Stages 11 and 12 at L = 128 on two more placements (3, 4; docs/yielding.md, section 8.6), one
# lane each, as stage11.sh does at L = 64, 96 (started beside it at a lower priority, so that it
# fills the cores stage11.sh leaves):
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 10 bash studies/yielding/stage11b.sh &
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
for s in 3 4; do
    tag=phi0.9_L128_s$s
    { lane "stage11b_s$s" "stage11_age_fss_$tag"
      cp "studies/yielding/runs/stage11_age_fss_phi0.9/L128/s$s/L=128/Pe=0.0/seed=$s/t_sim=4000000.0/final_state.bin" \
          "$K/stage11_fss_${tag}_aged.bin" && lane "stage11b_s$s" "stage12_aged_fss_$tag"; } &
done
wait
