#!/usr/bin/env bash
# Stage 2 of the yielding study (docs/yielding.md, section 8): every stage2_*.toml (one
# placement each, relaxed 5e5 once and shared by its points, its Pe = 0 control inside), in two
# lanes of one worker each, each file's own command (the --out at the top of the file).
# Finished points are skipped, a killed point resumes from its checkpoint and a finished
# relaxation is kept (OUT/_relaxed/), so this can be rerun until every point is done:
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage2.sh &
#   # logs: studies/yielding/logs/stage2_<lane>.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
# Phi = 0.9 first (stage 1 left it unconverged), then Phi = 0.8 (stage 1's seed 0 converged)
lane stage2_a stage2_rough_stokes_phi0.9_s0 stage2_rough_stokes_phi0.9_s2 stage2_rough_stokes_phi0.8_s2 &
lane stage2_b stage2_rough_stokes_phi0.9_s1 stage2_rough_stokes_phi0.8_s1 stage2_rough_stokes_phi0.8_s0 &
wait
