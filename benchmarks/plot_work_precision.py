"""Work-precision plots from benchmarks/results/work_precision_*.csv:
error (centroid trajectory, <v_x>, body area) against RHS count and against wall time.

    python benchmarks/plot_work_precision.py --results benchmarks/results --out docs/figures
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--out", type=Path, default=Path("docs/figures"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for scene in ("isolated", "dense"):
        path = args.results / f"work_precision_{scene}.csv"
        if not path.exists():
            continue
        groups: dict[str, list[dict[str, float]]] = defaultdict(list)
        with path.open() as f:
            for row in csv.DictReader(f):
                key = f"{row['laplacian']}/{row['advection']}"
                groups[key].append({k: float(v) for k, v in row.items()
                                    if k not in ("scene", "laplacian", "advection")})
        fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
        for j, (err, label) in enumerate([("traj_err", "centroid trajectory error (sites)"),
                                          ("vpar_err", "relative error of <v_x>"),
                                          ("area_err", "relative error of body area")]):
            for i, (xkey, xlabel) in enumerate([("rhs", "RHS evaluations"),
                                                ("wall_s", "wall time (s, shared machine)")]):
                ax = axes[i, j]
                for key, rows in groups.items():
                    rows = sorted(rows, key=lambda r: r["dt"])
                    ax.loglog([r[xkey] for r in rows], [max(r[err], 1e-16) for r in rows],
                              "o-", label=key)
                ax.set_xlabel(xlabel)
                ax.set_ylabel(label)
                ax.grid(True, which="both", alpha=0.3)
        axes[0, 0].legend(title="explicit Euler")
        fig.suptitle(f"work-precision, {scene} scene (error vs a dt = 1/64 run, same scheme)")
        fig.savefig(args.out / f"work_precision_{scene}.png", dpi=90)
        print(f"wrote {args.out / f'work_precision_{scene}.png'}")


if __name__ == "__main__":
    main()
