#!/usr/bin/env bash
# Stage 9 of the yielding study (docs/yielding.md, section 8.5): stage 8's points at
# Pe d = 0.05, 0.2, 0.8 and the control continued 4e5 from their own final states, placement
# by placement in two lanes (each sweep one point), after stage7.sh has finished (it waits):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage9.sh &   # logs/stage9_*.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
while pgrep -f "bash studies/yielding/stage7.sh" > /dev/null; do sleep 60; done
K=studies/yielding/runs/_kept
for s in 0 1 2; do
    R=studies/yielding/runs/stage8_aged_phi0.9/s$s/d=0.5
    for pt in 0.0/seed=$s/t_sim=400000.0 0.1/seed=$s/t_sim=400000.0 \
              0.4/seed=$s/t_sim=400000.0 1.6/seed=$s/t_sim=200000.0; do
        cp -n "$R/Pe=$pt/final_state.bin" "$K/stage8_phi0.9_s${s}_Pe${pt%%/*}_final.bin"
    done
done
lane stage9_a stage9_creep_phi0.9_s{0,1,2}_Pe0.1 stage9_creep_phi0.9_s{0,1}_Pe0.0 \
    stage9_creep_phi0.9_s2_Pe1.6 &
lane stage9_b stage9_creep_phi0.9_s{0,1,2}_Pe0.4 stage9_creep_phi0.9_s2_Pe0.0 \
    stage9_creep_phi0.9_s{0,1}_Pe1.6 &
wait
