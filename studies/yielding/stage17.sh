#!/usr/bin/env bash
# This session's lanes (docs/yielding.md, sections 8.8-8.10), one worker each:
#   lane a: d = 2, placement 1 (stages 14 and 15: an error bar on the d = 2 threshold), then
#           Phi = 0.8 placement 1 (stages 17 and 18: the aged protocol at Phi = 0.8);
#   lane b: stage 16d (eta = 6800 at sigma_w = 0.05, 0.1 sigma/R for 4e6), then Phi = 0.8
#           placements 0 and 2.
# Each aged state is kept in runs/_kept/ before its drives start from it:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage17.sh &
#       # logs/stage17_a.log, logs/stage17_b.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
cp -n studies/yielding/states/stage4_phi0.9_s0_ctrl_final.bin "$K/"
d2() {  # stage 14 then 15 at d = 2, placement $2
    local tag=d2.0_phi0.9_s$2 f
    lane "$1" "stage14_age_$tag"
    f=$(ls studies/yielding/runs/stage14_age_phi0.9/d2.0/s$2/d=*/Pe=0.0/seed=$2/t_sim=*/final_state.bin)
    cp "$f" "$K/stage14_${tag}_aged.bin" && lane "$1" "stage15_aged_$tag"
}
phi08() {  # stage 17 then 18 at Phi = 0.8, placement $2
    local tag=phi0.8_s$2 f
    lane "$1" "stage17_age_$tag"
    f=$(ls studies/yielding/runs/stage17_age_phi0.8/s$2/d=*/Pe=0.0/seed=$2/t_sim=*/final_state.bin)
    cp "$f" "$K/stage17_${tag}_aged.bin" && lane "$1" "stage18_aged_$tag"
}
{ d2 stage17_a 1; phi08 stage17_a 1; } &
{ lane stage17_b stage16d_aged_stokes10_phi0.9_s0; phi08 stage17_b 0; phi08 stage17_b 2; } &
wait
