#!/usr/bin/env bash
# Stage 3b of the yielding study (docs/yielding.md, section 8.1): Pe d = 0.8 to t_sim = 1e6
# (strain ~0.45 if it flows on), past the strain at which stage 3's Pe d = 0.2 arrested, from
# stage 2's relaxed state (copied into its --out's _relaxed/, so the sweep does not relax
# again); its control is stage 3's (the same family). ~15 min per placement on one core:
#   RUSTDROPS=.venv/bin/rustdrops nohup bash studies/yielding/stage3b.sh &
#   # log: studies/yielding/logs/stage3b.log
set -uo pipefail
cd "$(dirname "$0")/../.."
. studies/yielding/lanes.sh
prepare() {  # stage 2's relaxed state into stage 3b's --out
    local out src
    out=$(out_of "$1")
    src=${out/stage3_/stage2_}
    mkdir -p "$out/_relaxed"
    cp -n "${src%_long}"/_relaxed/*.bin "$out/_relaxed/" 2>/dev/null || true
}
for f in studies/yielding/stage3b_*.toml; do prepare "$(basename "$f" .toml)"; done
lane stage3b stage3b_rough_stokes_phi0.9_s0 stage3b_rough_stokes_phi0.9_s1 \
    stage3b_rough_stokes_phi0.9_s2 stage3b_rough_stokes_phi0.8_s0 \
    stage3b_rough_stokes_phi0.8_s1 stage3b_rough_stokes_phi0.8_s2
