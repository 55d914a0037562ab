"""Subdomain size: work saved against error. For L_sub in a list, relax and then shear (a) an
isolated droplet (L = 128, centre y = 40, Pe = 40) and (b) the dense default scene (L = 128,
packing 0.67, Pe = 2), and record the mean centroid velocity <v_x> over the window, the body
area A = sum phi^2 / phi0^2 and the sites with phi > phi0/2 at the end, the wall time and the
site count per step.

    python benchmarks/lsub.py --out benchmarks/results
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path
from typing import Any

import numpy as np
import rustdrops

PHI0 = 2.0


def measure(cfg: rustdrops.Config, relax: float, window: float, every: int) -> dict[str, Any]:
    sim = rustdrops.Simulation(cfg)
    t0 = time.perf_counter()
    sim.relax(relax)
    t_relax = time.perf_counter() - t0
    count = int(round(window / every))
    t0 = time.perf_counter()
    tab = sim.sample(count=count, every=every)
    wall = time.perf_counter() - t0
    n = sim.n
    vx = np.asarray(tab["vx"]).reshape(count, n)
    area_sites = np.asarray(tab["area"]).reshape(count, n)
    body = np.array([float((sim.box_field(i)[0] ** 2).sum()) / PHI0**2 for i in range(n)])
    bh, bw = sim.box_shape
    return dict(
        L_sub=cfg.L_sub_, droplets=n, sites_per_step=n * bh * bw,
        vpar=float(vx.mean()), vpar_over_vmax=float(vx.mean() / cfg.vmax),
        body_area=float(body.mean()), body_area_over_piR2=float(body.mean() / (np.pi * cfg.R**2)),
        area_sites=float(area_sites[-1].mean()),
        wall_relax_s=t_relax, wall_window_s=wall,
        s_per_unit=wall / (count * every),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    plan = [
        ("isolated", dict(L=128, centers=[(64.0, 40.0)], Pe=40.0, t_relax=0.0), 2000.0, 2000.0,
         20, [32, 48, 64, 128]),
        ("dense", dict(L=128, packing_fraction=0.67, Pe=2.0, t_relax=0.0, seed=0), 2000.0,
         400.0, 10, [32, 48, 64]),
    ]
    for name, base, relax, window, every, sizes in plan:
        for ls in sizes:
            cfg = rustdrops.Config(**base, L_sub=ls, threads=args.threads)
            row = dict(scene=name, **measure(cfg, relax, window, every))
            rows.append(row)
            print(", ".join(f"{k}={v:.5g}" if isinstance(v, float) else f"{k}={v}"
                            for k, v in row.items()), flush=True)
    path = args.out / "lsub.csv"
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
