"""Work-precision study of the explicit integrator: error against wall time and right-hand-side
count over a range of dt, for the 5- and 9-point Laplacians and central-2/central-4 advection,
on (a) an isolated droplet in shear and (b) the dense default scene (short window).

Every run of a scene starts from the same relaxed state (relaxed once at the default numerics,
then loaded with ``load_fields`` into each run) and is sampled every ``every`` time units over
the window. Errors are against a time-converged explicit run of the same spatial scheme
(dt_ref = 1/64):

* ``traj_err``: max over samples of the RMS over droplets of |r_i(t) - r_i^ref(t)| (sites);
* ``area_err``: RMS over droplets of the relative error of the body area A_i = sum phi_i^2 /
  phi0^2 at the end of the window;
* ``vpar_err``: |<v_x> - <v_x>_ref| / |<v_x>_ref|, <v_x> the mean over droplets and samples of
  the SI centre-of-mass velocity.

Spatial-scheme differences (each scheme's reference against the 5pt/central2 reference) are
written to ``*_spatial.csv``.

    python benchmarks/work_precision.py --out benchmarks/results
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
SCHEMES = [("5pt", "central2"), ("5pt", "central4"), ("9pt", "central2"), ("9pt", "central4")]
DT_REF = 1 / 64


def scenes(quick: bool) -> dict[str, dict[str, Any]]:
    iso = dict(cfg=dict(L=128, centers=[(64.0, 40.0)], Pe=40.0, t_relax=0.0),
               relax=500.0, window=400.0 if quick else 2000.0, every=20)
    dense = dict(cfg=dict(L=128, packing_fraction=0.67, Pe=2.0, t_relax=0.0, seed=0),
                 relax=1000.0, window=100.0 if quick else 400.0, every=10)
    return {"isolated": iso, "dense": dense}


def dts_for(lap: str, quick: bool) -> list[float]:
    top = [2.0, 1.0] if lap == "9pt" else [1.0]
    rest = [0.5, 0.25, 0.125] if quick else [0.5, 0.25, 0.125, 0.0625, 1 / 32]
    return top + rest


def run_one(base: dict[str, Any], state: bytes, lap: str, adv: str, dt: float, window: float,
            every: int, threads: int) -> dict[str, Any]:
    cfg = rustdrops.Config(**base, dt=dt, laplacian=lap, advection=adv, threads=threads)
    sim = rustdrops.Simulation(cfg)
    sim.load_fields(state)
    count = int(round(window / every))
    t0 = time.perf_counter()
    tab = sim.sample(count=count, every=every)
    wall = time.perf_counter() - t0
    n = sim.n
    x = np.asarray(tab["x"]).reshape(count, n)
    y = np.asarray(tab["y"]).reshape(count, n)
    vx = np.asarray(tab["vx"]).reshape(count, n)
    area = np.array([float((sim.box_field(i)[0] ** 2).sum()) / PHI0**2 for i in range(n)])
    return dict(x=x, y=y, vx=vx, area=area, wall=wall, steps=sim.step_count, n=n)


def compare(r: dict[str, Any], ref: dict[str, Any]) -> dict[str, float]:
    d2 = (r["x"] - ref["x"]) ** 2 + (r["y"] - ref["y"]) ** 2
    traj = float(np.sqrt(d2.mean(axis=1)).max())
    area = float(np.sqrt((((r["area"] - ref["area"]) / ref["area"]) ** 2).mean()))
    vref = float(ref["vx"].mean())
    vpar = float(abs(r["vx"].mean() - vref) / abs(vref))
    return dict(traj_err=traj, area_err=area, vpar_err=vpar, vpar=float(r["vx"].mean()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--scenes", nargs="+", default=["isolated", "dense"])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="shorter windows, fewer dt")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.scenes:
        sc = scenes(args.quick)[name]
        base = sc["cfg"]
        s0 = rustdrops.Simulation(rustdrops.Config(**base, threads=args.threads))
        s0.relax(sc["relax"])
        state = s0.state_bytes()
        rows: list[dict[str, Any]] = []
        refs: dict[tuple[str, str], dict[str, Any]] = {}
        for lap, adv in SCHEMES:
            ref = run_one(base, state, lap, adv, DT_REF, sc["window"], sc["every"], args.threads)
            refs[(lap, adv)] = ref
            for dt in dts_for(lap, args.quick):
                r = run_one(base, state, lap, adv, dt, sc["window"], sc["every"], args.threads)
                row = dict(scene=name, laplacian=lap, advection=adv, dt=dt, rhs=r["steps"],
                           wall_s=r["wall"], droplets=r["n"], **compare(r, ref))
                rows.append(row)
                print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                for k, v in row.items()), flush=True)
        path = args.out / f"work_precision_{name}.csv"
        with path.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        # spatial-scheme differences at dt_ref, against 5pt/central2
        base_ref = refs[("5pt", "central2")]
        sp = []
        for (lap, adv), ref in refs.items():
            c = compare(ref, base_ref)
            sp.append(dict(scene=name, laplacian=lap, advection=adv, dt=DT_REF,
                           wall_s=ref["wall"], rhs=ref["steps"], **c))
        with (args.out / f"work_precision_{name}_spatial.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(sp[0]))
            w.writeheader()
            w.writerows(sp)
        print(f"wrote {path}", flush=True)


if __name__ == "__main__":
    main()
