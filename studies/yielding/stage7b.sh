#!/usr/bin/env bash
# Stages 7b, 8 (placements 1, 2), 9 and 10 of the yielding study (docs/yielding.md, section
# 8.5), after stage7.sh has finished (it waits for it): one lane per placement 1, 2 ages stage
# 7's final state 1e6 more (to 4.5e6 after placing, placement 0's age), keeps it in runs/_kept/
# and runs stage 8 from it; then stage9.sh, then stage10.sh:
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage7b.sh &
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
while pgrep -f "bash studies/yielding/stage7.sh" > /dev/null; do sleep 30; done
K=studies/yielding/runs/_kept
aged() {
    local s=$1
    lane "stage7_s$s" "stage7b_age_phi0.9_s$s"
    cp "studies/yielding/runs/stage7b_age_phi0.9/s$s/d=0.5/Pe=0.0/seed=$s/t_sim=1000000.0/final_state.bin" \
        "$K/stage7b_phi0.9_s${s}_aged.bin" && lane "stage7_s$s" "stage8_aged_phi0.9_s$s"
}
aged 1 &
aged 2 &
wait
bash studies/yielding/stage9.sh
bash studies/yielding/stage10.sh
