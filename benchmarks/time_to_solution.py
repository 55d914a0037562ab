"""Issue 12: the paper's whole grid, time to solution with ``numerics = "paper"`` and ``"fast"``.

``grid``: ``rustdrops sweep --dry-run`` estimates of the paper's grid (``studies/paper_grid.toml``
and ``studies/paper_grid_fast.toml``: L = 128, packing 0.67, 6 d x 10 Pe x 5 seeds, t_sim = 1e7)
on 2 workers, per d and in total, measured in the same process (classes interleaved).

``sample``: one full point per d (``studies/time_to_solution/sample.toml``: Pe d = 4.64,
t_sim = 1e5, both numerics) estimated by the dry run, then run to the end by the sweep on one
worker, and each point's measured wall time against its estimate; and the points' observables
(``V_par``, gamma2, Psi', Psi_L) side by side. One seed per point over 1e5 units: the
two numerics' trajectories decorrelate (dense scenes are chaotic), so their difference here is
of the size of the seed scatter, not the numerics' error (that is lever 3's same-state
comparison, benchmarks/lever3_9pt.py).

    python benchmarks/time_to_solution.py grid > benchmarks/results/time_to_solution_grid.log 2>&1
    python benchmarks/time_to_solution.py sample --out runs/tts_sample \
        > benchmarks/results/time_to_solution_sample.log 2>&1
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import polars as pl
from rustdrops.sweep import (
    SweepSpec,
    dry_run,
    expand,
    pack_longest_first,
    run_sweep,
    site_updates,
)

RESULTS = Path("benchmarks/results")


def load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def grid(args: argparse.Namespace) -> None:
    # one dry run over both numerics, so that every cost class of both is measured in the same
    # interleaved rounds (a change of load hits both alike); studies/paper_grid_fast.toml is
    # the same grid with numerics = "fast" in its [base]
    spec = SweepSpec.load("studies/paper_grid.toml")
    spec.grid = {"numerics": ["paper", "fast"], **spec.grid}
    spec.sweep = {**spec.sweep, "layout": ["numerics", *spec.sweep.get("layout", [])]}
    print(f"## rustdrops sweep --dry-run of studies/paper_grid.toml with numerics = paper and "
          f"fast, on 2 workers ({load()})", flush=True)
    res = dry_run(spec, Path("/nonexistent"), workers=2, seconds=args.seconds,
                  log=lambda s: None if s.startswith("  numerics=") else print(s, flush=True))
    print(f"({load()})")
    rows = []
    for numerics in ("paper", "fast"):
        pts = [p for p in expand(spec) if p.config.numerics == numerics]
        est = [res["estimates"][p.relpath] for p in pts]
        per_d: dict[float, float] = defaultdict(float)
        for p, e in zip(pts, est, strict=True):
            per_d[float(p.config.d)] += e
        rows.append(dict(numerics=numerics, core_h=sum(est) / 3600,
                         wall_h_2=max(pack_longest_first(est, 2)) / 3600,
                         site_updates=sum(site_updates(p.config) for p in pts),
                         **{f"core_h_d{d:g}": s / 3600 for d, s in sorted(per_d.items())}))
    paper, fast = rows
    print()
    print("| numerics | site-updates | core-h | wall on 2 workers (h) | "
          + " | ".join(f"d = {k[8:]} core-h" for k in paper if k.startswith("core_h_d")) + " |")
    print("|---" * (4 + sum(k.startswith("core_h_d") for k in paper)) + "|")
    for r in rows:
        print(f"| {r['numerics']} | {r['site_updates']:.3e} | {r['core_h']:.1f} | "
              f"{r['wall_h_2']:.1f} | "
              + " | ".join(f"{v:.1f}" for k, v in r.items() if k.startswith("core_h_d")) + " |")
    print(f"| paper / fast | {paper['site_updates'] / fast['site_updates']:.2f} | "
          f"{paper['core_h'] / fast['core_h']:.2f} | {paper['wall_h_2'] / fast['wall_h_2']:.2f} | "
          + " | ".join(f"{paper[k] / fast[k]:.2f}" for k in paper if k.startswith("core_h_d"))
          + " |")
    print(f"\n24 h on 2 workers needs {paper['wall_h_2'] / 24:.2f}x over paper; fast gives "
          f"{paper['wall_h_2'] / fast['wall_h_2']:.2f}x, leaving {fast['wall_h_2'] / 24:.2f}x "
          f"({load()})")
    (RESULTS / "time_to_solution_grid.json").write_text(json.dumps(rows, indent=1))


def sample(args: argparse.Namespace) -> None:
    spec = SweepSpec.load("studies/time_to_solution/sample.toml")
    out = Path(args.out)
    print(f"## estimate: rustdrops sweep studies/time_to_solution/sample.toml --out {out} "
          f"--dry-run --workers 1 ({load()})", flush=True)
    est = dry_run(spec, out, workers=1, seconds=args.seconds, log=lambda s: print(s, flush=True))
    print(f"\n## run: rustdrops sweep ... --workers 1 ({load()})", flush=True)
    t0 = time.perf_counter()
    run_sweep(spec, out, workers=1, log=lambda s: print(s, flush=True))
    wall = time.perf_counter() - t0
    print(f"# sweep wall {wall:.0f} s ({load()})", flush=True)
    # the same estimate again now (an empty directory: every point to run), so that a change
    # of load during the run shows as a change between the two estimates
    print(f"\n## estimate again after the run ({load()})", flush=True)
    after = dry_run(spec, Path("/nonexistent"), workers=1, seconds=args.seconds,
                    log=lambda s: print(s, flush=True) if not s.startswith("  ") else None)
    status = pl.read_parquet(out / "sweep_status.parquet")
    def rel(p: str) -> str:  # the status rows name the point's path relative to the sweep
        q = Path(p)
        for base in (out.resolve(), out):
            if q.is_relative_to(base):
                return q.relative_to(base).as_posix()
        return q.as_posix()

    seconds = {rel(p): s for p, s in zip(status["path"], status["seconds"], strict=True)}
    rows: list[dict[str, Any]] = []
    for p in expand(spec):
        obs_path = out / p.relpath / "observables.parquet"
        obs = pl.read_parquet(obs_path).to_dicts()[0] if obs_path.is_file() else {}
        e = est["estimates"].get(p.relpath, math.nan)
        m = seconds.get(p.relpath, math.nan)
        rows.append(dict(point=p.relpath, numerics=p.config.numerics, d=p.config.d,
                         Pe=p.config.Pe, dt=p.config.dt_, laplacian=p.config.laplacian_,
                         estimate_s=e, measured_s=m, measured_over_estimate=m / e,
                         estimate_after_s=after["estimates"].get(p.relpath, math.nan),
                         **{k: obs.get(k) for k in ("V_par", "gamma2", "Psi_prime", "Psi_L")
                            if k in obs}))
    pl.DataFrame(rows).write_csv(RESULTS / "time_to_solution_sample.csv")
    print("\n| point | dt | stencil | estimate before (s) | measured (s) | measured / estimate "
          "| estimate after (s) |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['point']} | {r['dt']:g} | {r['laplacian']} | {r['estimate_s']:.0f} | "
              f"{r['measured_s']:.0f} | {r['measured_over_estimate']:.2f} | "
              f"{r['estimate_after_s']:.0f} |")
    tot_e = sum(r["estimate_s"] for r in rows)
    tot_m = sum(r["measured_s"] for r in rows)
    print(f"\ntotal: estimate {tot_e:.0f} s, measured {tot_m:.0f} s, measured / estimate "
          f"{tot_m / tot_e:.2f}; estimate after {after['core_seconds']:.0f} s")
    by = defaultdict(dict)
    for r in rows:
        by[r["d"]][r["numerics"]] = r
    print("\n| d | paper (s) | fast (s) | paper / fast |")
    print("|---|---|---|---|")
    for d, v in sorted(by.items()):
        if "paper" in v and "fast" in v:
            print(f"| {d:g} | {v['paper']['measured_s']:.0f} | {v['fast']['measured_s']:.0f} | "
                  f"{v['paper']['measured_s'] / v['fast']['measured_s']:.2f} |")
    print(f"\n({load()})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("grid")
    g.add_argument("--seconds", type=float, default=0.4, help="dry-run measuring per class")
    s = sub.add_parser("sample")
    s.add_argument("--out", default="runs/tts_sample")
    s.add_argument("--seconds", type=float, default=0.4)
    args = ap.parse_args()
    {"grid": grid, "sample": sample}[args.cmd](args)


if __name__ == "__main__":
    main()
