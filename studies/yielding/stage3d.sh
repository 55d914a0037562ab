#!/usr/bin/env bash
# Stage 3d of the yielding study (docs/yielding.md, section 8.1): is the arrest the lattice's?
# The Pe d = 0.2 states of placements 1 and 2 kept at t = 3.6e6 (keep_checkpoints.sh, beside
# stage3c.sh) continued 2e5 under the fast and the paper's numerics, one lane per placement
# (~20 min each on one core with the other busy):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage3d.sh &
#   # logs: studies/yielding/logs/stage3d_s<seed>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
lane stage3d_s1 stage3d_pinning_phi0.9_s1 &
lane stage3d_s2 stage3d_pinning_phi0.9_s2 &
wait
