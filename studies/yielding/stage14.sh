#!/usr/bin/env bash
# Stages 14 and 15 of the yielding study (docs/yielding.md, section 8.8): the aged protocol at
# d = 0.1 and 2 (L = 128, every time x d / 0.5). Two lanes of one worker each; per (d,
# placement): stage 14 relaxes and ages it at Pe = 0, its final state is kept in runs/_kept/,
# then stage 15 drives it from there. Lane a: d = 2, placement 0 (the costly one: 4.5e6 steps
# on 36-site boxes); lane b: d = 0.1, placements 0, 1, 2:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage14.sh &
#       # logs/stage14_*.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
aged() {
    local lane_name=$1 d=$2 s=$3 tag=d$2_phi0.9_s$3 f
    lane "$lane_name" "stage14_age_$tag"
    f=$(ls studies/yielding/runs/stage14_age_phi0.9/d$d/s$s/d=*/Pe=0.0/seed=$s/t_sim=*/final_state.bin)
    cp "$f" "$K/stage14_${tag}_aged.bin" && lane "$lane_name" "stage15_aged_$tag"
}
{ aged stage14_a 2.0 0; } &
{ aged stage14_b 0.1 0; aged stage14_b 0.1 1; aged stage14_b 0.1 2; } &
wait
