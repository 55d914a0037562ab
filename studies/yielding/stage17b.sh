#!/usr/bin/env bash
# Replaces stage17.sh's lane b (stopped by hand on 2026-12-22 while its stage 16d sweep ran on;
# see logs/stage17_b.log): Phi = 0.8 placement 0 (stages 17, 18) once stage 16d has finished.
# Placement 2 is not run this session (the session's time), as the docs say:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage17b.sh &
#       # logs/stage17_b.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
while pgrep -f stage16d_aged_stokes10_phi0.9_s0.toml > /dev/null; do sleep 30; done
tag=phi0.8_s0
lane stage17_b "stage17_age_$tag"
f=$(ls studies/yielding/runs/stage17_age_phi0.8/s0/d=*/Pe=0.0/seed=0/t_sim=*/final_state.bin)
cp "$f" "$K/stage17_${tag}_aged.bin" && lane stage17_b "stage18_aged_$tag"
