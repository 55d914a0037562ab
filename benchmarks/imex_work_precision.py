"""Work-precision of the semi-implicit integrators ("imex", "imex2") against explicit Euler:
error against a time-converged explicit reference (Euler, dt = 1/64) vs wall time and vs step
count (one RHS evaluation and transform solve per imex step, two per imex2 step).

Scenes (every run of a scene starts from one shared relaxed state via ``load_fields``):

* ``iso05``, ``iso005``: one droplet at y = 20 of an L = 64 channel, d = 0.5 / 0.05, Pe = 40,
  window 2048 time units (it moves about 5 sites), sampled every 64;
* ``dense``: the default scene (L = 128, packing 0.67, 55 droplets, d = 0.5, Pe = 2), relaxed
  1000 time units, window 512, sampled every 64 (a multiple of every dt).

Errors: ``traj_err`` max over samples of the RMS over droplets of |r - r_ref| (sites);
``vpar_err`` relative error of <V_par> = mean over droplets of the x displacement over the
window / window (from positions, so it means the same at every dt); ``area_err`` RMS relative
error of the body area A = sum phi^2 / phi0^2 at the end. Wall time: median of ``--repeat``
runs, 1 thread.

    python benchmarks/imex_work_precision.py --out benchmarks/results
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import rustdrops
from rustdrops.errors import SimulationError

PHI0 = 2.0
DT_REF = 1 / 64


def scenes() -> dict[str, dict[str, Any]]:
    iso = dict(L=64, centers=[(32.0, 20.0)], Pe=40.0, t_relax=0.0)
    return {
        "iso05": dict(cfg=dict(iso, d=0.5), relax=1000.0, window=2048, every=64, paper_dt=0.5,
                      euler=[1.0, 0.5, 0.25, 0.125],
                      imex=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0],
                      imex2=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0]),
        "iso005": dict(cfg=dict(iso, d=0.05), relax=1000.0, window=2048, every=64,
                       paper_dt=0.125, euler=[0.125, 0.0625, 1 / 32],
                       imex=[0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0],
                       imex2=[0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0]),
        "dense": dict(cfg=dict(L=128, packing_fraction=0.67, d=0.5, Pe=2.0, t_relax=0.0, seed=0),
                      relax=1000.0, window=512, every=64, paper_dt=0.5,
                      euler=[1.0, 0.5, 0.25, 0.125],
                      imex=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0],
                      imex2=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]),
    }


def run_one(base: dict[str, Any], state: bytes, integ: str, dt: float, window: int, every: int,
            repeat: int) -> dict[str, Any] | None:
    walls = []
    out: dict[str, Any] = {}
    for _ in range(repeat):
        cfg = rustdrops.Config(**base, dt=dt, integrator=integ, threads=1)
        sim = rustdrops.Simulation(cfg)
        sim.load_fields(state)
        count = window // every + 1   # samples at 0, every, ..., window
        t0 = time.perf_counter()
        try:
            tab = sim.sample(count=count, every=every)
        except SimulationError as e:
            print(f"  {integ} dt={dt}: failed: {e}", flush=True)
            return None
        walls.append(time.perf_counter() - t0)
        n = sim.n
        out = dict(x=np.asarray(tab["x"]).reshape(count, n),
                   y=np.asarray(tab["y"]).reshape(count, n),
                   steps=sim.step_count, n=n)
        # the state is one sample interval past the last sample: not used
        out["area"] = np.array([float((sim.box_field(i)[0] ** 2).sum()) / PHI0**2
                                for i in range(n)])
    out["wall"] = float(np.median(walls))
    out["walls"] = walls
    return out


def compare(r: dict[str, Any], ref: dict[str, Any], window: int) -> dict[str, float]:
    d2 = (r["x"] - ref["x"]) ** 2 + (r["y"] - ref["y"]) ** 2
    traj = float(np.sqrt(d2.mean(axis=1)).max())
    area = float(np.sqrt((((r["area"] - ref["area"]) / ref["area"]) ** 2).mean()))
    v = float((r["x"][-1] - r["x"][0]).mean()) / window
    vref = float((ref["x"][-1] - ref["x"][0]).mean()) / window
    return dict(traj_err=traj, vpar_err=abs(v - vref) / abs(vref), area_err=area, vpar=v)


def cost_at(rows: list[dict[str, Any]], err_key: str, target: float) -> float | None:
    """Wall time at which the runs reach error `target` (log-log interpolation between the two
    runs that bracket it; the cheapest run below it if none brackets)."""
    pts = sorted(((r["wall_s"], r[err_key]) for r in rows), key=lambda p: p[0])
    best = None
    for (w0, e0), (w1, e1) in zip(pts, pts[1:], strict=False):
        if e0 > target >= e1 and e1 > 0:
            f = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            best = math.exp(math.log(w0) + f * (math.log(w1) - math.log(w0)))
            break
    if best is None:
        ok = [w for w, e in pts if e <= target]
        best = min(ok) if ok else None
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--scenes", nargs="+", default=list(scenes()))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, Any] = {}
    for name in args.scenes:
        sc = scenes()[name]
        base = sc["cfg"]
        s0 = rustdrops.Simulation(rustdrops.Config(**base, threads=1))
        s0.relax(sc["relax"])
        state = s0.state_bytes()
        ref = run_one(base, state, "euler", DT_REF, sc["window"], sc["every"], 1)
        assert ref is not None
        bound = float(s0.derived()["dt_bound"])
        rows: list[dict[str, Any]] = []
        for integ in ("euler", "imex", "imex2"):
            for dt in sc[integ]:
                assert float(sc["every"] / dt).is_integer(), (name, dt)
                r = run_one(base, state, integ, dt, sc["window"], sc["every"], args.repeat)
                if r is None:
                    rows.append(dict(scene=name, integrator=integ, dt=dt, dt_over_bound=dt / bound,
                                     steps=-1, wall_s=math.nan, s_per_step=math.nan,
                                     traj_err=math.nan, vpar_err=math.nan, area_err=math.nan,
                                     vpar=math.nan))
                    continue
                row = dict(scene=name, integrator=integ, dt=dt, dt_over_bound=dt / bound,
                           steps=r["steps"], wall_s=r["wall"], s_per_step=r["wall"] / r["steps"],
                           **compare(r, ref, sc["window"]))
                rows.append(row)
                print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                for k, v in row.items()), flush=True)
        with (args.out / f"imex_wp_{name}.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        # time-to-solution at the error explicit Euler has at the paper's dt
        ok = [r for r in rows if r["steps"] > 0]
        paper = next(r for r in ok if r["integrator"] == "euler" and r["dt"] == sc["paper_dt"])
        gains: dict[str, Any] = {"dt_bound": bound, "paper_dt": sc["paper_dt"],
                                 "ref_wall_s": ref["wall"]}
        for key in ("traj_err", "vpar_err", "area_err"):
            target = paper[key]
            g: dict[str, Any] = {"target": target, "paper_wall_s": paper["wall_s"]}
            for integ in ("euler", "imex", "imex2"):
                mine = [r for r in ok if r["integrator"] == integ]
                c = cost_at(mine, key, target)
                g[integ] = c
                if integ == "euler":
                    continue
                g[f"gain_{integ}_over_paper_euler"] = paper["wall_s"] / c if c else None
                # where no run reaches the target: extrapolate the measured order
                # (err = C dt^p fitted on the two smallest dt) at the measured cost per step
                a, b = sorted(mine, key=lambda r: r["dt"])[:2]
                p = math.log(b[key] / a[key]) / math.log(b["dt"] / a["dt"])
                dt_eq = a["dt"] * (target / a[key]) ** (1 / p)
                wall_eq = a["s_per_step"] * a["steps"] * a["dt"] / dt_eq
                g[f"{integ}_order"] = p
                g[f"{integ}_dt_at_target"] = dt_eq
                g[f"{integ}_wall_at_target_extrapolated"] = wall_eq
                g[f"{integ}_gain_extrapolated"] = paper["wall_s"] / wall_eq
            gains[key] = g
        summary[name] = gains
        print(name, json.dumps(gains, indent=1), flush=True)
    (args.out / "imex_wp_summary.json").write_text(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
