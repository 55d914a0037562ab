#!/usr/bin/env bash
# Stage 16b (docs/yielding.md, section 8.9): the three aged d = 0.5 states driven with eta = 6800
# at Pe d = 0.02, 0.05, 0.1, into stage 16's --out (its Pe = 0 control, the same run, is found
# finished there and skipped), one worker, after stage16.sh's stage 16 lane has written each
# placement's control:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage16b.sh &   # logs/stage16b.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
cp -n studies/yielding/states/stage4_phi0.9_s0_ctrl_final.bin "$K/"
cp -n studies/yielding/states/stage7b_phi0.9_s1_aged.bin studies/yielding/states/stage7b_phi0.9_s2_aged.bin "$K/"
lane stage16b stage16b_aged_stokes10_phi0.9_s0 stage16b_aged_stokes10_phi0.9_s1 stage16b_aged_stokes10_phi0.9_s2
