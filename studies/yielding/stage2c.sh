#!/usr/bin/env bash
# Stage 2 at jamming (docs/yielding.md, section 8.2): rough walls, stokes, d = 0.5, nominal
# Phi = 1.0 and 1.05 (effectively 0.83 and, on 40-site boxes, 0.79: section 8.2), each
# placement relaxed 5e5 once with the fluid on, then its Pe = 0 control and Pe d = 0.05, 0.2
# (4e5), 0.8, 3.2 (2e5), as stage 2. One lane of one worker (~35 min per placement); rerun
# to go on (finished points are skipped, the others resume):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage2c.sh &
#   # log: studies/yielding/logs/stage2c.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
lane stage2c stage2_rough_stokes_phi1.0_s0 stage2_rough_stokes_phi1.05_s0 \
    stage2_rough_stokes_phi1.0_s1 stage2_rough_stokes_phi1.05_s1 \
    stage2_rough_stokes_phi1.0_s2 stage2_rough_stokes_phi1.05_s2
