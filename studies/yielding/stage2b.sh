#!/usr/bin/env bash
# Stage 2, after stage2.sh: the smooth-walled twins at Phi = 0.9 (stage2_smooth_stokes_phi0.9_s*),
# in two lanes; waits for a running stage2.sh first; rerunnable like it.
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage2b.sh &
#   # logs: studies/yielding/logs/stage2b_<lane>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
while pgrep -f "bash studies/yielding/stage2.sh" > /dev/null; do sleep 30; done
# seed 1 blows up at relaxation step 11 (docs/yielding.md, section 8): seed 3 stands in
lane stage2b_a stage2_smooth_stokes_phi0.9_s0 stage2_smooth_stokes_phi0.9_s3 &
lane stage2b_b stage2_smooth_stokes_phi0.9_s2 &
wait
