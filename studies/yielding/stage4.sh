#!/usr/bin/env bash
# Stage 4 of the yielding study (docs/yielding.md, section 8.3): stage 3's question with the
# engine whose droplet forces conserve momentum, placements 0-2 of Phi = 0.9 (relaxed 5e5 afresh
# per placement, then Pe d = 0.2, its control and Pe d = 0.8 to t_sim = 4e6, final states
# kept), two lanes of one worker; ~3 h per placement on one core. Rerun to go on (points
# resume from their checkpoints):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage4.sh &
#   # logs: studies/yielding/logs/stage4_<lane>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
lane stage4_a stage4_rough_stokes_phi0.9_s0 stage4_rough_stokes_phi0.9_s2 &
lane stage4_b stage4_rough_stokes_phi0.9_s1 &
wait
