#!/usr/bin/env bash
# A third lane beside stage17.sh's two (docs/yielding.md, section 8.10): stage 19 (Pe d = 6.4,
# 12.8 from the five aged Phi = 0.9 states, 48-site boxes), then stage 18b (the same from each
# aged Phi = 0.8 state, once stage17.sh has kept it):
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage19.sh &
#       # logs/stage19.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
S=studies/yielding/states
cp -n "$S"/stage4_phi0.9_s0_ctrl_final.bin "$S"/stage7b_phi0.9_s1_aged.bin \
    "$S"/stage7b_phi0.9_s2_aged.bin "$S"/stage11_fss_phi0.9_L128_s3_aged.bin \
    "$S"/stage11_fss_phi0.9_L128_s4_aged.bin "$K/"
lane stage19 stage19_aged_high_phi0.9_s0 stage19_aged_high_phi0.9_s1 stage19_aged_high_phi0.9_s2 \
    stage19_aged_high_phi0.9_s3 stage19_aged_high_phi0.9_s4
for s in 0 1 2; do
    until [ -f "$K/stage17_phi0.8_s${s}_aged.bin" ]; do sleep 30; done
    lane stage19 "stage18b_aged_high_phi0.8_s$s"
done
