"""How large a subdomain a droplet needs, measured: the dense default scene (L = 128, packing
0.67, R = 8, xi = 2) with ample 48-site boxes, relaxed, then sheared; every `every` time units
the extent of every droplet is taken from its box field: the largest |x - cx|, |y - cy| (box
frame, c = body centroid) of a site with phi >= 0.25 phi0 (the engine's escape level at a box
edge) — the half-width a box must exceed. Over the grid of d and Pe * d below; writes
benchmarks/results/deformation.csv (one row per run: the maximum over droplets and samples,
and the 99th percentile over droplets of each droplet's maximum).

    python benchmarks/deformation.py 2> benchmarks/results/deformation.log
    python benchmarks/deformation.py --long 2> benchmarks/results/deformation_long.log
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
import rustdrops

PHI0 = 2.0
GRID = [(d, ped) for d in (0.1, 0.5, 1.0) for ped in (0.4, 1.6, 6.4, 12.8)]
# long windows where deformation builds up slowly (the sweep's d = 0.1, Pe = 128 point escaped
# a 32-site box at t = 20091)
LONG = [(0.1, 6.4), (0.1, 12.8), (0.5, 6.4), (0.5, 12.8)]


def extents(sim: rustdrops.Simulation) -> np.ndarray:
    """Per droplet: the half-width (in sites) of the region with phi >= 0.25 phi0 about the body
    centroid, max over x and y."""
    out = np.empty(sim.n)
    for i in range(sim.n):
        f, _ = sim.box_field(i)
        h, w = f.shape
        y, x = np.mgrid[0:h, 0:w] + 0.5
        wt = np.clip(f - 0.2, 0, None)
        cx, cy = (wt * x).sum() / wt.sum(), (wt * y).sum() / wt.sum()
        m = f >= 0.25 * PHI0
        out[i] = max(np.abs(x[m] - cx).max(), np.abs(y[m] - cy).max()) + 0.5
    return out


def main() -> None:
    long = "--long" in sys.argv
    out = Path("benchmarks/results/deformation_long.csv" if long else
               "benchmarks/results/deformation.csv")
    t_flow, every = (25000, 500) if long else (2000, 100)
    rows = []
    for d, ped in LONG if long else GRID:
        pe = ped / d
        cfg = rustdrops.Config(d=d, Pe=pe, L_sub=48, t_relax=1000, seed=1, threads=0)
        sim = rustdrops.Simulation(cfg)
        t0 = time.perf_counter()
        sim.relax()
        e_relax = extents(sim)
        per = np.zeros(sim.n)
        for _ in range(t_flow // every):
            try:
                sim.advance(every)
            except rustdrops.EscapeError as e:
                print(f"escape: {e}", file=sys.stderr)
                break
            per = np.maximum(per, extents(sim))
        row = dict(d=d, Pe=pe, Ped=ped, t_flow=sim.t, relaxed_max=float(e_relax.max()),
                   sheared_max=float(per.max()), sheared_p99=float(np.percentile(per, 99)),
                   sheared_median=float(np.median(per)), wall_s=time.perf_counter() - t0)
        rows.append(row)
        print(row, flush=True, file=sys.stderr)
    with open(out, "w", newline="") as fh:
        wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
        wr.writeheader()
        wr.writerows(rows)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
