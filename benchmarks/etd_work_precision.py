"""Work-precision of the exponential integrators ("etd1", "etdrk2") against explicit Euler, with
"imex2" rerun alongside for comparison: the scenes, error measures and equal-error gains of
``imex_work_precision.py`` (imported from it); the reference is the Richardson combination
2 E(1/64) - E(1/32) of explicit Euler runs (second order in dt), since etdrk2 on a lone droplet
is more accurate than Euler at dt = 1/64. The gains are computed on the fastest of
``--repeat`` runs (``wall_min_s``: robust to the load spikes of a shared machine on runs of a
few ms) and, under ``on_median_wall``, on the median (``wall_s``, as in the imex study).

Steps: one RHS evaluation and one forward + inverse transform per etd1 step (as imex), two of
each per etdrk2 step (as imex2). 1 thread, the sampling loop included; the load average of
the machine is recorded in the summary.

    python benchmarks/etd_work_precision.py --out benchmarks/results --repeat 3 \
        | tee benchmarks/results/etd_wp.log
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

import rustdrops

sys.path.insert(0, str(Path(__file__).resolve().parent))
from imex_work_precision import DT_REF, compare, cost_at, run_one  # noqa: E402

# error measures as in imex_work_precision.py, but against the Richardson combination of Euler
# at dt = 1/64 and 1/32 (see richardson_ref)

INTEGRATORS = ("euler", "imex2", "etd1", "etdrk2")


def scenes() -> dict[str, dict[str, Any]]:
    iso = dict(L=64, centers=[(32.0, 20.0)], Pe=40.0, t_relax=0.0)
    # etd dt stops below the integrators' linearised bounds (Params::etd_bound) and the
    # advective limit vmax dt <= 0.1 (dt < 32 for the isolated scenes)
    return {
        "iso05": dict(cfg=dict(iso, d=0.5), relax=1000.0, window=2048, every=64, paper_dt=0.5,
                      euler=[1.0, 0.5, 0.25, 0.125],
                      imex2=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0],
                      etd1=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0],
                      etdrk2=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0]),
        "iso005": dict(cfg=dict(iso, d=0.05), relax=1000.0, window=2048, every=64,
                       paper_dt=0.125, euler=[0.125, 0.0625, 1 / 32],
                       imex2=[0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0],
                       etd1=[0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0],
                       etdrk2=[0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0]),
        "dense": dict(cfg=dict(L=128, packing_fraction=0.67, d=0.5, Pe=2.0, t_relax=0.0, seed=0),
                      relax=1000.0, window=512, every=64, paper_dt=0.5,
                      euler=[1.0, 0.5, 0.25, 0.125],
                      imex2=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0],
                      etd1=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0],
                      etdrk2=[0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0]),
    }


def richardson_ref(base: dict[str, Any], state: bytes, window: int, every: int) -> dict[str, Any]:
    """Reference trajectory 2 E(dt_ref) - E(2 dt_ref) from explicit Euler at dt_ref = 1/64 and
    1/32: second order, so its own error (Euler's C dt_ref: 2.6e-6 sites, 2.1e-6 relative area
    on iso05) no longer sets a floor under the etdrk2 errors."""
    fine = run_one(base, state, "euler", DT_REF, window, every, 1)
    coarse = run_one(base, state, "euler", 2 * DT_REF, window, every, 1)
    assert fine is not None and coarse is not None
    ref = dict(fine)
    for k in ("x", "y", "area"):
        ref[k] = 2 * fine[k] - coarse[k]
    ref["wall"] = fine["wall"] + coarse["wall"]
    return ref


def gains_for(rows: list[dict[str, Any]], sc: dict[str, Any], integs: tuple[str, ...],
              bound: float, ref_wall: float, wall: str = "wall_s") -> dict[str, Any]:
    """Time-to-solution at the error explicit Euler has at the paper's dt (as in
    imex_work_precision.py: interpolated where bracketed, else extrapolated at the measured
    order and cost per step), on the wall times in column ``wall``."""
    ok = [dict(r, wall_s=r[wall], s_per_step=r[wall] / r["steps"]) for r in rows
          if r["steps"] > 0]
    paper = next(r for r in ok if r["integrator"] == "euler" and r["dt"] == sc["paper_dt"])
    gains: dict[str, Any] = {"dt_bound": bound, "paper_dt": sc["paper_dt"],
                             "ref_wall_s": ref_wall}
    for key in ("traj_err", "vpar_err", "area_err"):
        target = paper[key]
        g: dict[str, Any] = {"target": target, "paper_wall_s": paper["wall_s"]}
        for integ in integs:
            mine = [r for r in ok if r["integrator"] == integ]
            c = cost_at(mine, key, target)
            g[integ] = c
            if integ == "euler":
                continue
            g[f"gain_{integ}_over_paper_euler"] = paper["wall_s"] / c if c else None
            a, b = sorted(mine, key=lambda r: r["dt"])[:2]
            p = math.log(b[key] / a[key]) / math.log(b["dt"] / a["dt"])
            dt_eq = a["dt"] * (target / a[key]) ** (1 / p)
            wall_eq = a["s_per_step"] * a["steps"] * a["dt"] / dt_eq
            g[f"{integ}_order"] = p
            g[f"{integ}_dt_at_target"] = dt_eq
            g[f"{integ}_wall_at_target_extrapolated"] = wall_eq
            g[f"{integ}_gain_extrapolated"] = paper["wall_s"] / wall_eq
        gains[key] = g
    return gains


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--scenes", nargs="+", default=list(scenes()))
    ap.add_argument("--integrators", nargs="+", default=list(INTEGRATORS))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tag", default="etd_wp", help="prefix of the output files")
    args = ap.parse_args()
    integs = tuple(args.integrators)
    args.out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, Any] = {"load_avg_start": os.getloadavg(), "repeat": args.repeat}
    for name in args.scenes:
        sc = scenes()[name]
        base = sc["cfg"]
        s0 = rustdrops.Simulation(rustdrops.Config(**base, threads=1))
        s0.relax(sc["relax"])
        state = s0.state_bytes()
        ref = richardson_ref(base, state, sc["window"], sc["every"])
        bound = float(s0.derived()["dt_bound"])
        rows: list[dict[str, Any]] = []
        for integ in integs:
            for dt in sc[integ]:
                assert float(sc["every"] / dt).is_integer(), (name, dt)
                r = run_one(base, state, integ, dt, sc["window"], sc["every"], args.repeat)
                if r is None:
                    rows.append(dict(scene=name, integrator=integ, dt=dt, dt_over_bound=dt / bound,
                                     steps=-1, wall_s=math.nan, s_per_step=math.nan,
                                     wall_min_s=math.nan, traj_err=math.nan,
                                     vpar_err=math.nan, area_err=math.nan, vpar=math.nan))
                    continue
                row = dict(scene=name, integrator=integ, dt=dt, dt_over_bound=dt / bound,
                           steps=r["steps"], wall_s=r["wall"], s_per_step=r["wall"] / r["steps"],
                           wall_min_s=min(r["walls"]),
                           **compare(r, ref, sc["window"]))
                rows.append(row)
                print(", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                for k, v in row.items()), flush=True)
        with (args.out / f"{args.tag}_{name}.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        if "euler" in integs:
            gains = gains_for(rows, sc, integs, bound, ref["wall"], "wall_min_s")
            gains["on_median_wall"] = gains_for(rows, sc, integs, bound, ref["wall"])
            summary[name] = gains
            print(name, json.dumps(gains, indent=1), flush=True)
    summary["load_avg_end"] = os.getloadavg()
    print("load average start / end:", summary["load_avg_start"], summary["load_avg_end"])
    (args.out / f"{args.tag}_summary.json").write_text(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
