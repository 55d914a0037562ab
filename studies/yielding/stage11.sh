#!/usr/bin/env bash
# Stages 11 and 12 of the yielding study (docs/yielding.md, section 8.6): the aged protocol at
# L = 64 and 96 (finite size). Two lanes of one worker each; per (L, placement): stage 11 relaxes
# and ages it at Pe = 0 to 4.5e6 after placing, its final state is kept in runs/_kept/, then
# stage 12 drives it from there:
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage11.sh &   # logs/stage11_*.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
mkdir -p "$K"
aged() {
    local lane_name=$1 L=$2 s=$3 tag=phi0.9_L$2_s$3
    lane "$lane_name" "stage11_age_fss_$tag"
    cp "studies/yielding/runs/stage11_age_fss_phi0.9/L$L/s$s/L=$L/Pe=0.0/seed=$s/t_sim=4000000.0/final_state.bin" \
        "$K/stage11_fss_${tag}_aged.bin" && lane "$lane_name" "stage12_aged_fss_$tag"
}
{ aged stage11_a 64 0; aged stage11_a 64 1; aged stage11_a 96 0; } &
{ aged stage11_b 64 2; aged stage11_b 96 1; aged stage11_b 96 2; } &
wait
