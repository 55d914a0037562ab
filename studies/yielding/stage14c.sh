#!/usr/bin/env bash
# Stages 14c, 15c (d = 0.1 aged on to 4.5e6 in lattice time, driven over d = 0.5's windows)
# and stages 14, 15 at d = 2 on placement 1 (docs/yielding.md, section 8.8). Started beside
# stage14.sh (whose lane b was stopped after d = 0.1's placement 0: that state was not at
# rest): lane e waits for stage 15 at d = 0.1, placement 0, lane c for stage14.sh's lane a:
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage14c.sh &
# Run on 2026-12-21 until its stage 14c sweep had started; its two lanes were then stopped
# (lane c before it started, lane e's stage 15c left to stage16.sh, on two workers).
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
L=studies/yielding/logs
mkdir -p "$K"
after() {  # until LOG names FILE and no sweep of FILE is running
    until grep -q "$2" "$L/$1.log" 2>/dev/null && ! pgrep -f "$2.toml" > /dev/null; do
        sleep 30
    done
}
final() {  # the final state of a one-point sweep's run
    ls studies/yielding/runs/$1/d=*/Pe=0.0/seed=*/t_sim=*/final_state.bin
}
aged() {
    local lane_name=$1 d=$2 s=$3 tag=d$2_phi0.9_s$3
    lane "$lane_name" "stage14_age_$tag"
    cp "$(final stage14_age_phi0.9/d$d/s$s)" "$K/stage14_${tag}_aged.bin" &&
        lane "$lane_name" "stage15_aged_$tag"
}
aged_on() {
    local lane_name=$1 d=$2 s=$3 tag=d$2_phi0.9_s$3
    lane "$lane_name" "stage14c_age_$tag"
    cp "$(final stage14c_age_phi0.9/d$d/s$s)" "$K/stage14c_${tag}_aged.bin" &&
        lane "$lane_name" "stage15c_aged_$tag"
}
{ after stage14_b stage15_aged_d0.1_phi0.9_s0; aged_on stage14_e 0.1 0; } &
{ after stage14_a stage15_aged_d2.0_phi0.9_s0; aged stage14_c 2.0 1; } &
wait
