"""Work-precision plots of the time integrators (docs/performance.md section 6): error of the
centroid trajectory, <V_par> and body area against wall time, one line per integrator, for the
dense default scene and the isolated droplets at d = 0.5 and 0.05. Data: euler, etd1, etdrk2,
imex2 from benchmarks/results/etd_wp_*.csv (one session), imex from imex_wp_*.csv (an earlier
session, so its wall times are comparable only roughly).

    python benchmarks/plot_integrators.py --results benchmarks/results --out docs/figures
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SCENES = {"dense": "dense default scene (L = 128, 55 droplets, d = 0.5, Pe = 2)",
          "iso05": "isolated droplet, d = 0.5", "iso005": "isolated droplet, d = 0.05"}
ERRORS = {"traj_err": "trajectory error (sites)", "vpar_err": "<V_par> relative error",
          "area_err": "body-area relative error"}
STYLE = {"euler": ("k", "o"), "imex": ("tab:gray", "x"), "imex2": ("tab:blue", "s"),
         "etd1": ("tab:orange", "^"), "etdrk2": ("tab:red", "D")}


def load(path: Path, keep: set[str] | None = None) -> dict[str, list[dict[str, float]]]:
    out: dict[str, list[dict[str, float]]] = defaultdict(list)
    if not path.exists():
        return out
    with open(path) as fh:
        for row in csv.DictReader(fh):
            if keep is not None and row["integrator"] not in keep:
                continue
            out[row["integrator"]].append({k: float(row[k]) for k in
                                           ("dt", "wall_s", *ERRORS)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--results", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--out", type=Path, default=Path("docs/figures"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(len(SCENES), len(ERRORS), figsize=(13, 11))
    for i, (scene, title) in enumerate(SCENES.items()):
        groups = load(args.results / f"etd_wp_{scene}.csv")
        groups.update(load(args.results / f"imex_wp_{scene}.csv", keep={"imex"}))
        for j, (key, label) in enumerate(ERRORS.items()):
            ax = axes[i, j]
            for name, rows in groups.items():
                rows = sorted(rows, key=lambda r: r["wall_s"])
                c, m = STYLE.get(name, ("tab:green", "."))
                pts = [(r["wall_s"], r[key]) for r in rows if r[key] > 0]
                if pts:
                    ax.loglog(*zip(*pts, strict=True), marker=m, color=c, label=name)
            ax.set_xlabel("wall time (s, 1 thread)")
            ax.set_ylabel(label)
            if j == 0:
                ax.set_title(title, loc="left", fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    out = args.out / "work_precision_integrators.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
