#!/usr/bin/env bash
# Stages 14 and 15 at d = 2 on placements 1 and 2 (docs/yielding.md, section 8.8): started
# beside stage14.sh, each lane waits for one of its lanes to finish (lane c after lane a's
# d = 2 placement 0, lane d after lane b's d = 0.1 placement 2), then runs as stage14.sh does:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage14b.sh &
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
L=studies/yielding/logs
mkdir -p "$K"
after() {  # until LOG names FILE and no sweep of FILE is running
    until grep -q "$2" "$L/$1.log" 2>/dev/null && ! pgrep -f "$2.toml" > /dev/null; do
        sleep 30
    done
}
aged() {
    local lane_name=$1 d=$2 s=$3 tag=d$2_phi0.9_s$3 f
    lane "$lane_name" "stage14_age_$tag"
    f=$(ls studies/yielding/runs/stage14_age_phi0.9/d$d/s$s/d=*/Pe=0.0/seed=$s/t_sim=*/final_state.bin)
    cp "$f" "$K/stage14_${tag}_aged.bin" && lane "$lane_name" "stage15_aged_$tag"
}
{ after stage14_a stage15_aged_d2.0_phi0.9_s0; aged stage14_c 2.0 1; } &
{ after stage14_b stage15_aged_d0.1_phi0.9_s2; aged stage14_d 2.0 2; } &
wait
