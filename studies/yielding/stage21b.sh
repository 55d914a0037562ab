#!/usr/bin/env bash
# Stage 21b (docs/yielding.md, section 8.11): Phi = 0.8, placement 2, the aged protocol (stage 17:
# relaxed 5e5, aged to 4.5e6 after placing; stage 18: Pe d = 0.2-3.2 and the control; stage 18b:
# 6.4, 12.8 in 48-site boxes), started beside stage21.sh at a lower priority (nice 10 against its
# 5), the drives on two workers once the aging is done. About 63 core-min (--dry-run):
#   RUSTDROPS=.venv/bin/rustdrops nohup nice -n 10 bash studies/yielding/stage21b.sh > /dev/null 2>&1 &
#       # logs/stage21_phi08.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
K=studies/yielding/runs/_kept
LOG=studies/yielding/logs/stage21_phi08.log
mkdir -p "$K" studies/yielding/logs
final() {  # the final state of a one-point sweep's run
    ls studies/yielding/runs/$1/d=*/Pe=0.0/seed=*/t_sim=*/final_state.bin
}
lane stage21_phi08 stage17_age_phi0.8_s2
cp "$(final stage17_age_phi0.8/s2)" "$K/stage17_phi0.8_s2_aged.bin" || exit 1
for f in stage18_aged_phi0.8_s2 stage18b_aged_high_phi0.8_s2; do
    echo "## $(date -u +%FT%TZ) $f -> $(out_of $f) (2 workers)" >> "$LOG"
    "$RD" sweep "studies/yielding/$f.toml" --out "$(out_of $f)" --workers 2 >> "$LOG" 2>&1 ||
        echo "## $f: exit $?" >> "$LOG"
done
