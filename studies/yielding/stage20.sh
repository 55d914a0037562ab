#!/usr/bin/env bash
# Stage 20 (docs/yielding.md, section 8.10): Pe d = 6.4 and 12.8 from the aged d = 2 states in
# 48-site boxes, once stage19.sh has run stage 19 (placement 1 once stage17.sh has kept its aged
# state). d = 0.1's file (stage20_aged_high_d0.1_phi0.9_s0, about 20 core-min) is not run this
# session: the script was restarted without it on 2026-12-22 before it had started anything:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage20.sh &
#       # logs/stage20.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
L=studies/yielding/logs
mkdir -p "$K"
cp -n studies/yielding/states/stage14_d2.0_phi0.9_s0_aged.bin "$K/"
until grep -q "stage18b_aged_high_phi0.8_s0 ->" "$L/stage19.log" 2>/dev/null ||
      { grep -q "stage19_aged_high_phi0.9_s4 ->" "$L/stage19.log" 2>/dev/null &&
        ! pgrep -f stage19_aged_high_phi0.9_s4.toml > /dev/null; }; do
    sleep 30
done
lane stage20 stage20_aged_high_d2.0_phi0.9_s0
until [ -f "$K/stage14_d2.0_phi0.9_s1_aged.bin" ]; do sleep 30; done
lane stage20 stage20_aged_high_d2.0_phi0.9_s1
