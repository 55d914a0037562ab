#!/usr/bin/env bash
# Stage 1 of the yielding study (docs/yielding.md, section 5): every stage1_*.toml, in two
# lanes of one worker each (one single-threaded simulation per core), each file's own command
# (the --out written at the top of the file). Finished points are skipped and a killed point
# resumes from its checkpoint, so this script can be rerun until every point is done:
#   bash studies/yielding/stage1.sh          # logs: studies/yielding/logs/stage1_<lane>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
# the main question first: each packing's Pe = 0 control, then its points (the sweep runs the
# longest, smallest-drive points first), one seed of each packing per lane; then the other
# seeds, then the smooth walls beside them
lane stage1_a stage1_control_rough_stokes_phi0.9_s0 stage1_rough_stokes_phi0.9_s0 \
    stage1_control_rough_stokes_phi0.9_s1 stage1_rough_stokes_phi0.9_s1 \
    stage1_control_rough_stokes_phi0.9_s2 stage1_rough_stokes_phi0.9_s2 \
    stage1_control_smooth_stokes stage1_smooth_stokes_phi0.9 &
lane stage1_b stage1_control_rough_stokes_phi0.8_s0 stage1_rough_stokes_phi0.8_s0 \
    stage1_control_rough_stokes_phi0.8_s1 stage1_rough_stokes_phi0.8_s1 \
    stage1_control_rough_stokes_phi0.8_s2 stage1_rough_stokes_phi0.8_s2 \
    stage1_smooth_stokes_phi0.8 &
wait
