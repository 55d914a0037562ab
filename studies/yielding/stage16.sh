#!/usr/bin/env bash
# Replaces stage14c.sh's two waiting lanes (stopped on 2026-12-22 before either started a
# sweep; its stage 14c sweep went on): stage 15c is run on two workers once stage 14c has
# finished, and the core that d = 2's placement 1 would have held until after the session goes
# to stage 16 (stokes10 from the aged d = 0.5 states, docs/yielding.md section 8.9) instead:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage16.sh &
#       # logs/stage16.log, logs/stage14_e.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
L=studies/yielding/logs
mkdir -p "$K"
cp -n studies/yielding/states/stage4_phi0.9_s0_ctrl_final.bin "$K/"
cp -n studies/yielding/states/stage7b_phi0.9_s1_aged.bin studies/yielding/states/stage7b_phi0.9_s2_aged.bin "$K/"
after() {  # until LOG names FILE and no sweep of FILE is running
    until grep -q "$2" "$L/$1.log" 2>/dev/null && ! pgrep -f "$2.toml" > /dev/null; do
        sleep 30
    done
}
{
    after stage14_a stage15_aged_d2.0_phi0.9_s0
    lane stage16 stage16_aged_stokes10_phi0.9_s0 stage16_aged_stokes10_phi0.9_s1
    # placement 2 only while stage 14c still holds the other core
    pgrep -f stage14c_age_d0.1_phi0.9_s0.toml > /dev/null && lane stage16 stage16_aged_stokes10_phi0.9_s2
} &
{
    after stage14_e stage14c_age_d0.1_phi0.9_s0
    f=$(ls studies/yielding/runs/stage14c_age_phi0.9/d0.1/s0/d=*/Pe=0.0/seed=0/t_sim=*/final_state.bin)
    cp "$f" "$K/stage14c_d0.1_phi0.9_s0_aged.bin" &&
        { echo "## $(date -u +%FT%TZ) stage15c_aged_d0.1_phi0.9_s0 (2 workers)"
          "$RD" sweep studies/yielding/stage15c_aged_d0.1_phi0.9_s0.toml \
              --out "$(out_of stage15c_aged_d0.1_phi0.9_s0)" --workers 2; } >> "$L/stage14_e.log" 2>&1
} &
wait
