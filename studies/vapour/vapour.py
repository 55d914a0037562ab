"""Vapour study (engine issue): body-area drift of an isolated Cahn-Hilliard droplet against the
subdomain size L_sub, the subdomain edge condition and time, for d in {0.05, 0.5, 3}.

    python studies/vapour/vapour.py            # writes studies/vapour/vapour.csv (~10 min, 1 core)

Body area = sites with phi > phi0/2; mass = sum phi / phi0 over the subdomain (vapour included).
Pe = 0 (pure Cahn-Hilliard relaxation) and Pe = 20 (the droplet rides the flow at mid-channel).
"""

from __future__ import annotations

import csv
import math
import sys
import time
from pathlib import Path

import rustdrops

OUT = Path(__file__).with_name("vapour.csv")
TIMES = [0, 100, 1000, 3000, 10000, 30000]


def one(d: float, l_sub: int, bc: str, pe: float) -> list[dict]:
    L = 128
    cfg = rustdrops.Config(L=L, Lx=L, d=d, Pe=pe, L_sub=l_sub, subdomain_bc=bc,
                           centers=[(L / 2, L / 2)], t_relax=0, t_sim=0, threads=1)
    sim = rustdrops.Simulation(cfg)
    rows = []
    t_prev = 0.0
    m0 = None
    t0 = time.time()
    for t in TIMES:
        try:
            sim.advance(t - t_prev)
        except rustdrops.SimulationError as e:
            rows.append(dict(d=d, L_sub=l_sub, bc=bc, Pe=pe, t=t, area=float("nan"),
                             mass=float("nan"), vapour=float("nan"), note=str(e)[:60]))
            break
        t_prev = t
        ob = sim.observe().to_pylist()[0]
        f, _ = sim.box_field(0)
        m0 = m0 if m0 is not None else ob["mass"]
        vap = float(f[0, f.shape[1] // 2]) if bc != "dirichlet" else float(f[f.shape[0] // 2, 2])
        rows.append(dict(d=d, L_sub=l_sub, bc=bc, Pe=pe, t=t, area=ob["area"],
                         mass=ob["mass"], area_rel=ob["area"] / (math.pi * 64),
                         mass_rel=ob["mass"] / m0, vapour=vap, note=""))
    print(f"d={d} L_sub={l_sub} bc={bc} Pe={pe}: {time.time() - t0:.1f}s "
          f"area_rel(t_end)={rows[-1].get('area_rel')}", flush=True)
    return rows


def main() -> None:
    rows: list[dict] = []
    jobs = []
    for d in (0.05, 0.5, 3.0):
        for bc in ("periodic", "noflux", "dirichlet"):
            for l_sub in (24, 32, 48, 64, 128):
                jobs.append((d, l_sub, bc, 0.0))
        for bc in ("periodic", "noflux"):
            jobs.append((d, 32, bc, 20.0))
    for j in jobs:
        rows.extend(one(*j))
        keys = sorted({k for r in rows for k in r})
        with open(OUT, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
    print("done", file=sys.stderr)


if __name__ == "__main__":
    main()
