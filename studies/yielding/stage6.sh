#!/usr/bin/env bash
# Stage 6 of the yielding study (docs/yielding.md, section 8.4): the aged packing's flow curve,
# from stage 4's placement-0 control at t = 2.4e6 (runs/_kept/stage4_phi0.9_s0_ctrl_aged.bin,
# copied from that run's checkpoint while it ran; sha256 c2d34167...), then (stage 6b) from its
# Pe d = 0.2 run at t = 2.4e6 (runs/_kept/stage4_phi0.9_s0_Pe0.4_aged.bin, sha256 d6558cd8...),
# one lane of one worker:
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage6.sh &   # logs/stage6.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
# the start states, committed in studies/yielding/states/ (runs/ is not)
mkdir -p studies/yielding/runs/_kept
cp -n studies/yielding/states/stage4_phi0.9_s0_{ctrl,Pe0.4}_aged.bin studies/yielding/runs/_kept/
lane stage6 stage6_aged_phi0.9_s0 stage6b_aged_phi0.9_s0
