#!/usr/bin/env bash
# Keeps the latest checkpoint of the running stage-3c points in runs/_kept/ (a finished run
# deletes its checkpoint; these runs started before keep_final_state existed), for continuing
# the arrested states (run(start=), docs/yielding.md section 8.1):
#   nohup bash studies/yielding/keep_checkpoints.sh &
cd "$(dirname "$0")" || exit 1
while pgrep -f "bash studies/yielding/stage3c.sh" >/dev/null; do
  for c in runs/stage3_rough_stokes_phi0.9/s[12]/d=0.5/Pe=*/seed=*/t_sim=*/checkpoint.bin; do
    [ -f "$c" ] || continue
    s=$(echo "$c" | sed 's#.*/\(s[12]\)/d=0.5/Pe=\([^/]*\)/.*#\1_Pe\2#')
    cmp -s "$c" "runs/_kept/stage3_phi0.9_$s.bin" || cp "$c" "runs/_kept/stage3_phi0.9_$s.bin"
  done
  sleep 30
done
