#!/usr/bin/env bash
# Stage 22 (docs/yielding.md, section 8.11): the dry model (flow = "imposed") from the three
# aged d = 0.5, Phi = 0.9 states, Pe d = 0.05-3.2 and the control for 2e5, one lane, started
# beside stage21.sh and stage21b.sh at their lower priority (nice 10). About 18 core-min:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 10 bash studies/yielding/stage22.sh > /dev/null 2>&1 &
#       # logs/stage22.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K" studies/yielding/logs
cp -n studies/yielding/states/stage4_phi0.9_s0_ctrl_final.bin \
    studies/yielding/states/stage7b_phi0.9_s*_aged.bin "$K/"
lane stage22 stage22_aged_dry_phi0.9_s0 stage22_aged_dry_phi0.9_s1 stage22_aged_dry_phi0.9_s2
