#!/usr/bin/env bash
# Stage 21c (docs/yielding.md, section 8.11): stage 16e's placement 2 was started (stage21.sh)
# at Pe d = 0.05, 0.1, the stresses that bracket placements 0 and 1; placement 2's eta = 680
# threshold lies at 0.16 < sigma_y <= 0.32, so its file now drives 0.16 and 0.32. This waits for
# the control (the same run in both files) to finish under stage21.sh, stops that lane before
# it gets far into its next point (the old Pe d = 0.05), and runs the new file into the same
# --out (the finished control is kept):
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 5 bash studies/yielding/stage21c.sh > /dev/null 2>&1 &
#       # logs/stage21_s2.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
OUT=studies/yielding/runs/stage16e_aged_stokes10_phi0.9/s2
LOG=studies/yielding/logs/stage21_s2.log
until [ -f "$OUT/d=0.5/Pe=0.0/seed=2/t_sim=4000000.0/final_state.bin" ]; do sleep 10; done
sw=$(pgrep -f "sweep studies/yielding/stage16e_aged_stokes10_phi0.9_s2.toml")
if [ -n "$sw" ]; then
    kill "$(ps -o ppid= -p "$sw" | tr -d ' ')"  # the lane's subshell: nothing after it
    pkill -P "$sw"
    kill "$sw"
    sleep 5
    echo "## $(date -u +%FT%TZ) stage21c.sh: the control finished; the lane stopped in its next point (Pe d = 0.05, removed: $(ls "$OUT/d=0.5" | tr '\n' ' '))" >> "$LOG"
    rm -rf "$OUT/d=0.5/Pe=0.1"
fi
lane stage21_s2 stage16e_aged_stokes10_phi0.9_s2
