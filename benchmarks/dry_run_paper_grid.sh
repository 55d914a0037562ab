#!/bin/bash
# `rustdrops sweep --dry-run` on the paper's grid (studies/paper_grid.toml), the old one-global-
# rate estimate beside it, and a check of the estimate on two real points at t_sim = 1e5
# (issue 12). Run from the repository root, on an otherwise quiet machine if you can:
#   bash benchmarks/dry_run_paper_grid.sh > benchmarks/results/dry_run_paper_grid.txt 2>&1
set -u
R=${RUSTDROPS:-.venv/bin/rustdrops}
PY=${PYTHON:-.venv/bin/python}
W=${TMPDIR:-/tmp}/dry_run_paper_grid
rm -rf "$W"; mkdir -p "$W"
echo "# bash benchmarks/dry_run_paper_grid.sh > benchmarks/results/dry_run_paper_grid.txt 2>&1"
echo "# $(date -u +%FT%TZ), $(nproc) cores, uptime: $(uptime)"
echo
echo "## old estimate: one global rate, measured on the first unfinished point (measure_rate)"
$PY - <<'PY'
from pathlib import Path
from rustdrops.sweep import SweepSpec, dry_run, expand, measure_rate
spec = SweepSpec.load("studies/paper_grid.toml")
p = expand(spec)[0]
r = measure_rate(p.config)
res = dry_run(spec, Path("/nonexistent"), workers=2, rate=r, log=lambda s: None)
print(f"first point {p.relpath}: {r:.3g} site-updates/s; {res['site_updates']:.3e} site-updates, "
      f"{res['core_seconds'] / 3600:.3g} core-h, total / 2 = {res['core_seconds'] / 7200:.3g} h "
      f"on 2 cores (old summary); longest-first packing {res['wall_seconds'] / 3600:.3g} h")
r = 4.4e8
res = dry_run(spec, Path("/nonexistent"), workers=2, rate=r, log=lambda s: None)
print(f"issue 12's rate 4.4e8 site-updates/s per core: {res['core_seconds'] / 3600:.3g} core-h, "
      f"{res['core_seconds'] / 7200:.3g} h on 2 cores")
PY
echo
echo "## new estimate: $R sweep studies/paper_grid.toml --out $W/runs --dry-run --workers 2"
echo "# uptime: $(uptime)"
$R sweep studies/paper_grid.toml --out "$W/runs" --dry-run --workers 2
echo "# uptime: $(uptime)"
echo
echo "## check on real points: two points of the grid at t_sim = 1e5 (sweep file below)"
cat > "$W/val.toml" <<'TOML'
[base]
L = 128
packing_fraction = 0.67
dynamics = "cahn-hilliard"
t_relax = 10000
t_sim = 100000
sample_every = 100
[grid]
seed = [0]
[sweep]
layout = ["d", "Pe", "seed"]
[[points]]
d = 0.5
Pe = 2.0
[[points]]
d = 3.0
Pe = 0.333
TOML
echo "# estimate just before: uptime: $(uptime)"
$R sweep "$W/val.toml" --out "$W/val" --dry-run --workers 1
for spec in "0.5 2.0" "3.0 0.333"; do
  set -- $spec
  echo "# run d=$1 Pe=$2 (the same config as the sweep point: threads 1, checkpoint_every 10000)"
  echo "#   uptime: $(uptime)"
  /usr/bin/time -f "#   wall %e s, user %U s, sys %S s" $R run --set L=128 \
    --set packing_fraction=0.67 --set dynamics=cahn-hilliard --set t_relax=10000 \
    --set t_sim=100000 --set sample_every=100 --set d=$1 --set Pe=$2 --set seed=0 \
    --set threads=1 --set checkpoint_every=10000 --out "$W/d$1"
done
echo "# estimate just after: uptime: $(uptime)"
$R sweep "$W/val.toml" --out "$W/val" --dry-run --workers 1
echo "# end: uptime: $(uptime)"
