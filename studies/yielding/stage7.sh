#!/usr/bin/env bash
# Stages 7 and 8 of the yielding study (docs/yielding.md, section 8.5), the aged protocol:
# stage 8's flow-curve points from placement 0's aged control (states/, t = 4e6 + 1) on both
# cores, then one lane per placement 1, 2: stage 7 ages stage 5's control (t = 4e5) at Pe = 0
# for 2.6e6 more and its final state is kept in runs/_kept/ (and states/); stage7b.sh goes on
# from there (1e6 more, then stage 8 for placements 1, 2, then stages 9 and 10):
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage7.sh &   # logs/stage7*.log
# (as run on 2026-12-21 this script also called stage 8 for placements 1, 2 after stage 7; those
# calls failed by design, their start state being stage 7b's: logs/stage7_s*.log)
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
cp -n studies/yielding/states/stage4_phi0.9_s0_ctrl_final.bin "$K/"
for s in 1 2; do
    cp -n "studies/yielding/runs/stage5_rough_stokes_phi0.9/s$s/d=0.5/Pe=0.0/seed=$s/t_sim=400000.0/final_state.bin" \
        "$K/stage5_phi0.9_s${s}_ctrl_final.bin"
done
out=$(out_of stage8_aged_phi0.9_s0)
{ echo "## $(date -u +%FT%TZ) stage8_aged_phi0.9_s0 -> $out"
  "$RD" sweep studies/yielding/stage8_aged_phi0.9_s0.toml --out "$out" --workers 2 \
      || echo "## exit $?"; } >> studies/yielding/logs/stage7.log 2>&1
aged() {
    local s=$1
    lane "stage7_s$s" "stage7_age_phi0.9_s$s"
    cp "studies/yielding/runs/stage7_age_phi0.9/s$s/d=0.5/Pe=0.0/seed=$s/t_sim=2600000.0/final_state.bin" \
        "$K/stage7_phi0.9_s${s}_aged.bin"
}
aged 1 &
aged 2 &
wait
