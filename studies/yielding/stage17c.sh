#!/usr/bin/env bash
# Replaces stage17.sh's lane a (stopped by hand on 2026-12-22 while its stage 14 sweep, d = 2
# placement 1, ran on; see logs/stage17_a.log), as two lanes: Phi = 0.8 placement 1 (stages 17,
# 18) at once, and stage 15 (d = 2 placement 1) once that stage 14 sweep has finished:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage17c.sh &
#       # logs/stage17_a.log, logs/stage17_c.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
{
    tag=phi0.8_s1
    lane stage17_c "stage17_age_$tag"
    f=$(ls studies/yielding/runs/stage17_age_phi0.8/s1/d=*/Pe=0.0/seed=1/t_sim=*/final_state.bin)
    cp "$f" "$K/stage17_${tag}_aged.bin" && lane stage17_c "stage18_aged_$tag"
} &
{
    while pgrep -f stage14_age_d2.0_phi0.9_s1.toml > /dev/null; do sleep 30; done
    tag=d2.0_phi0.9_s1
    f=$(ls studies/yielding/runs/stage14_age_phi0.9/d2.0/s1/d=*/Pe=0.0/seed=1/t_sim=*/final_state.bin)
    cp "$f" "$K/stage14_${tag}_aged.bin" && lane stage17_a "stage15_aged_$tag"
} &
wait
