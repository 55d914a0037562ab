#!/usr/bin/env bash
# Stage 15 at d = 2, placement 1, from stage 14's checkpoint at sim t = 8e6 (1.0e7 after
# placing, at rest: |V_par| < 7e-4 over each 5e5 from sim t = 6e6): stage 14 was stopped there
# by hand on 2026-12-22 for the session's time (logs/stage17_a.log), instead of at 1.8e7 as on
# placement 0. The checkpoint is kept as runs/_kept/stage14_d2.0_phi0.9_s1_aged.bin (and in
# states/), where stage 15's and stage 20's files name it:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage17d.sh &
#       # logs/stage17_a.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
f=$(ls studies/yielding/runs/stage14_age_phi0.9/d2.0/s1/d=*/Pe=0.0/seed=1/t_sim=*/checkpoint.bin)
cp -n "$f" "$K/stage14_d2.0_phi0.9_s1_aged.bin" && lane stage17_a stage15_aged_d2.0_phi0.9_s1
