#!/usr/bin/env bash
# Stage 13 of the yielding study (docs/yielding.md, section 8.7): the paper's named points at
# d = 0.5 from the three aged L = 128 states (runs/_kept/, or copy them from states/ as
# stage7.sh does), one worker, one placement after another:
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage13.sh &   # logs/stage13.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
cp -n studies/yielding/states/stage4_phi0.9_s0_ctrl_final.bin "$K/"
cp -n studies/yielding/states/stage7b_phi0.9_s1_aged.bin studies/yielding/states/stage7b_phi0.9_s2_aged.bin "$K/"
lane stage13 stage13_named_phi0.9_s0 stage13_named_phi0.9_s1 stage13_named_phi0.9_s2
