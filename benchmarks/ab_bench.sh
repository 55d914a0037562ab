#!/usr/bin/env bash
# Same-run A/B of two builds of the package: `rustdrops bench` of each, interleaved ROUNDS times
# (old, new, old, new, ...), JSON rows per run in OUTDIR; then benchmarks/ab_summary.py prints the
# median site-updates/s per (L, threads) and the ratio new/old.
#   usage: benchmarks/ab_bench.sh OLD_PYTHONPATH OUTDIR [ROUNDS] [bench args...]
#   e.g.   benchmarks/ab_bench.sh /tmp/base/pkg /tmp/ab 5 --L 128 256 --threads 1 2
# OLD_PYTHONPATH holds a copy of python/ with the old tree's compiled extension; the new build is
# the installed one (.venv).
set -eu
OLD=$1; OUT=$2; ROUNDS=${3:-5}; shift 3 || true
ARGS=("$@"); [ ${#ARGS[@]} -gt 0 ] || ARGS=(--L 128 256 --threads 1 2)
PY=${PY:-.venv/bin/python}
mkdir -p "$OUT"
for i in $(seq "$ROUNDS"); do
  PYTHONPATH="$OLD" "$PY" -m rustdrops.cli bench --no-numpy "${ARGS[@]}" --json "$OUT/old-$i.json" >/dev/null
  "$PY" -m rustdrops.cli bench --no-numpy "${ARGS[@]}" --json "$OUT/new-$i.json" >/dev/null
  echo "round $i done"
done
"$PY" benchmarks/ab_summary.py "$OUT"
