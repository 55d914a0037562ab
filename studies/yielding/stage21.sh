#!/usr/bin/env bash
# Stage 21 (docs/yielding.md, section 8.11): eta = 6800 on placements 1 and 2 (stage 16e: Pe d =
# 0.05, 0.1 and the control for 4e6 from the aged states, as stages 16c and 16d on placement 0),
# one lane (one core) per placement, on a fresh checkout (the earlier runs are not kept; their
# tables are in results/fixed/). About 92 core-min per placement (--dry-run):
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage21.sh > /dev/null 2>&1 &
#       # logs/stage21_s1.log, logs/stage21_s2.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K" studies/yielding/logs
cp -n studies/yielding/states/stage7b_phi0.9_s*_aged.bin "$K/"
lane stage21_s1 stage16e_aged_stokes10_phi0.9_s1 &
lane stage21_s2 stage16e_aged_stokes10_phi0.9_s2 &
wait
