#!/usr/bin/env bash
# What each optimisation bought: the engine bench (crates/rustdrops-core/benches/engine.rs, public
# API only) built against the original engine (commit 7d47185), against this tree before the
# moments fusion etc. (first landing, 65abb61), and against this tree, plus this tree with the AVX2 path and the lone-box
# skip turned off by environment variables (RUSTDROPS_NO_AVX2 / RUSTDROPS_NO_ALONE: they exist up to
# commit e8bc1f5 only, so NEW_BIN must be built from that tree to reproduce those two rows);
# ROUNDS interleaved rounds per variant, 1 thread.
#   usage: benchmarks/savings.sh OLD_BIN PREFUSE_BIN NEW_BIN [ROUNDS]  > benchmarks/results/savings.txt
set -u
OLD=$1; PRE=$2; NEW=$3; ROUNDS=${4:-5}
for i in $(seq "$ROUNDS"); do
  echo "round $i"
  echo "[original 7d47185]";        BENCH_THREADS=1 "$OLD" | sed 's/^/  /'
  echo "[this tree, no AVX2]";      RUSTDROPS_NO_AVX2=1 BENCH_THREADS=1 "$NEW" | sed 's/^/  /'
  echo "[this tree, no lone skip]"; RUSTDROPS_NO_ALONE=1 BENCH_THREADS=1 "$NEW" | sed 's/^/  /'
  echo "[first landing 65abb61: before fusing moments into the step, column moments, AVX2 h bands]"; BENCH_THREADS=1 "$PRE" | sed 's/^/  /'
  echo "[this tree]";               BENCH_THREADS=1 "$NEW" | sed 's/^/  /'
done
