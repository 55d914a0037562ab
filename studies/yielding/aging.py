"""The aging of the stage-4 packings (docs/yielding.md, section 8.4): placement 0's Pe d = 0.2
run and its Pe = 0 control from the same relaxed state, over blocks of 5e4 of flow time:

* ``V_own``, ``V_ctrl``: the mobile droplets' mean x-velocity (units of V) of the point and of
  the control; ``mobility``: their difference over Pe (the drive-driven mobility);
* ``Q_rel``, ``Q_ctrl_rel``: the fluid flux of each over the rough empty channel's flux at the
  point's drive (analyse.py's Q0 x Q_ROUGH);
* ``aniso``, ``aniso_ctrl``: the mobile droplets' mean shape anisotropy I_xx - I_yy (second
  moments of each droplet's field, lattice units^2; 0 for an isotropic packing), and ``area``:
  their summed body area (sites with phi > phi0/2) over the area the asperities leave.

    python studies/yielding/aging.py --out studies/yielding/results/fixed \
        > studies/yielding/results/fixed/aging.md      # + docs/figures/yielding_stage4_aging.png

With ``--rest``: the Pe = 0 histories of the three placements on the aged protocol (section
8.5), the same blocks against the age since placing: placement 0 is stage 4's control (from the
5e5 relaxation on), placements 1 and 2 stage 5's control, then stage 7 and 7b (each continued
from the one before; clocks restart, so the ages are shifted by each earlier run's t_sim + 1):
``V`` (mean mobile v_x, units of V), ``aniso`` and ``area`` as above
(results/fixed/aging_rest.parquet, docs/figures/yielding_aging_rest.png):

    python studies/yielding/aging.py --rest > studies/yielding/results/fixed/aging_rest.md

Reads a finished run's trajectory.parquet and profiles.parquet, or the parts/ of a run still
going (its samples so far).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import polars as pl
import rustdrops
from analyse import markdown, q0_rough

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
BLOCK = 5e4
FREE_AREA = 128 * 128 - 2 * 104  # L Lx less the two asperities (scenes.py)


def _read(run: Path, kind: str, cols: list[str]) -> pl.DataFrame:
    f = run / f"{kind}.parquet"
    if f.is_file():
        return pl.read_parquet(f, columns=cols)
    return pl.concat([pl.read_parquet(p, columns=cols)
                      for p in sorted((run / "parts").glob(f"{kind}-*.parquet"))])


def series(run: Path) -> dict[str, np.ndarray]:
    cfg = rustdrops.Config.load(run / "config.toml")
    tr = _read(run, "trajectory", ["t", "droplet", "vx", "Ixx", "Iyy", "area"]).filter(
        ~pl.col("droplet").is_in(list(cfg.frozen or ())))
    g = tr.group_by("t").agg(pl.col("vx").mean(), (pl.col("Ixx") - pl.col("Iyy")).mean()
                             .alias("aniso"), pl.col("area").sum()).sort("t")
    q = _read(run, "profiles", ["t", "u_fluid"]).group_by("t").agg(
        pl.col("u_fluid").sum()).sort("t")
    return dict(t=g["t"].to_numpy(), vx=g["vx"].to_numpy(), aniso=g["aniso"].to_numpy(),
                area=g["area"].to_numpy() / FREE_AREA, tq=q["t"].to_numpy(),
                q=q["u_fluid"].to_numpy())


def blocks(point: Path, control: Path) -> pl.DataFrame:
    cfg = rustdrops.Config.load(point / "config.toml")
    a, c = series(point), series(control)
    v_unit = cfg.M * cfg.eps / cfg.L
    q0 = q0_rough(cfg)
    t_end = min(a["t"][-1], c["t"][-1])
    rows = []

    def mean(s: dict[str, np.ndarray], k: str, lo: float, tk: str = "t") -> float:
        m = (s[tk] >= lo) & (s[tk] < lo + BLOCK)
        return float(s[k][m].mean()) if m.any() else float("nan")

    for lo in np.arange(0.0, t_end, BLOCK):
        va, vc = mean(a, "vx", lo) / v_unit, mean(c, "vx", lo) / v_unit
        rows.append(dict(t_lo=float(lo), V_own=va, V_ctrl=vc, mobility=(va - vc) / cfg.Pe,
                         Q_rel=mean(a, "q", lo, "tq") / q0,
                         Q_ctrl_rel=mean(c, "q", lo, "tq") / q0,
                         aniso=mean(a, "aniso", lo), aniso_ctrl=mean(c, "aniso", lo),
                         area=mean(a, "area", lo)))
    return pl.DataFrame(rows)


def plot(b: pl.DataFrame, path: Path, title: str) -> None:
    t = b["t_lo"].to_numpy() / 1e6 + BLOCK / 2e6
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    ax[0].plot(t, b["V_own"], label="point's own V_par")
    ax[0].plot(t, b["V_ctrl"], label="control's V_par")
    ax[0].plot(t, b["V_own"] - b["V_ctrl"], label="drive-driven (point - control)")
    ax[0].axhline(2.5e-3, color="gray", ls=":", lw=0.8)
    ax[0].axhline(-2.5e-3, color="gray", ls=":", lw=0.8)
    ax[0].set(xlabel="flow time / 10^6", ylabel="V_par / V, blocks of 5e4")
    ax[1].plot(t, b["Q_rel"], label="point")
    ax[1].plot(t, b["Q_ctrl_rel"], label="control")
    ax[1].set(xlabel="flow time / 10^6", ylabel="fluid flux / rough empty channel's at Pe")
    ax[2].plot(t, b["aniso"], label="point")
    ax[2].plot(t, b["aniso_ctrl"], label="control")
    ax[2].set(xlabel="flow time / 10^6", ylabel="mean I_xx - I_yy of the mobile droplets")
    for a in ax:
        a.axhline(0.0, color="k", lw=0.5)
        a.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


RELAX = 5e5  # the relaxation before stage 4's and stage 5's windows


def rest_histories(runs: Path) -> pl.DataFrame:
    pt = "d=0.5/Pe=0.0/seed={s}/t_sim={t}"
    chains = {0: [("stage4_rough_stokes_phi0.9/s0", 4e6)],
              **{s: [(f"stage5_rough_stokes_phi0.9/s{s}", 4e5), (f"stage7_age_phi0.9/s{s}", 2.6e6),
                     (f"stage7b_age_phi0.9/s{s}", 1e6)] for s in (1, 2)}}
    rows = []
    for s, chain in chains.items():
        age0 = RELAX
        for fam, t_sim in chain:
            run = runs / fam / pt.format(s=s, t=t_sim)
            if not (run / "config.toml").is_file():
                break
            cfg = rustdrops.Config.load(run / "config.toml")
            try:
                a = series(run)
            except ValueError:  # no samples yet
                break
            v_unit = cfg.M * cfg.eps / cfg.L
            for lo in np.arange(0.0, a["t"][-1], BLOCK):
                m = (a["t"] >= lo) & (a["t"] < lo + BLOCK)
                rows.append(dict(placement=s, run=fam.split("/")[0], age=age0 + float(lo),
                                 V=float(a["vx"][m].mean() / v_unit),
                                 aniso=float(a["aniso"][m].mean()),
                                 area=float(a["area"][m].mean())))
            age0 += t_sim + 1.0
    return pl.DataFrame(rows)


def plot_rest(b: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
    for (s,), g in b.group_by(["placement"], maintain_order=True):
        t = g["age"].to_numpy() / 1e6 + BLOCK / 2e6
        ax[0].plot(t, g["V"], lw=0.8, label=f"placement {s}")
        ax[1].plot(t, g["aniso"], lw=0.8, label=f"placement {s}")
    ax[0].axhline(0.0, color="k", lw=0.5)
    ax[0].set(xlabel="age since placing / 10^6", ylabel="V_par / V at Pe = 0, blocks of 5e4")
    ax[1].set(xlabel="age since placing / 10^6", ylabel="mean I_xx - I_yy of the mobile droplets")
    finish(fig, ax, "the aged protocol: the three placements at Pe = 0 (rough walls, Phi = 0.9, "
           "d = 0.5)", path)


def finish(fig: plt.Figure, ax, title: str, path: Path) -> None:
    """Legends, the title, and the figure written to path."""
    for a in ax:
        a.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    ap.add_argument("--rest", action="store_true",
                    help="the three placements' Pe = 0 histories on the aged protocol")
    a = ap.parse_args()
    if a.rest:
        b = rest_histories(Path(a.runs))
        Path(a.out).mkdir(parents=True, exist_ok=True)
        b.write_parquet(Path(a.out) / "aging_rest.parquet")
        plot_rest(b, DOCS / "yielding_aging_rest.png")
        late = b.filter(pl.col("age") >= pl.col("age").max().over("placement") - 5e5 + BLOCK)
        with markdown():
            print("## the aged protocol at Pe = 0: blocks of 5e4, by placement")
            print(b.group_by("placement").agg(
                pl.col("age").max().alias("age_last"),
                pl.col("aniso").first().alias("aniso_first"),
                pl.col("aniso").last().alias("aniso_last")).sort("placement"))
            print("\n## the last 5e5 of each placement's history")
            print(late.group_by("placement").agg(pl.col("V").mean(), pl.col("V").abs().max()
                                                 .alias("max_abs_V"), pl.col("aniso").mean())
                  .sort("placement"))
            print("\n## every block")
            print(b)
        return
    root = Path(a.runs) / "stage4_rough_stokes_phi0.9" / "s0" / "d=0.5"
    point = root / "Pe=0.4/seed=0/t_sim=4000000.0"
    control = root / "Pe=0.0/seed=0/t_sim=4000000.0"
    if not (point / "config.toml").is_file() or not (control / "config.toml").is_file():
        print(f"no stage-4 placement-0 pair under {a.runs}")
        return
    b = blocks(point, control)
    Path(a.out).mkdir(parents=True, exist_ok=True)
    b.write_parquet(Path(a.out) / "stage4_aging.parquet")
    plot(b, DOCS / "yielding_stage4_aging.png",
         "stage 4, rough walls, Phi = 0.9, placement 0: Pe d = 0.2 and its Pe = 0 control "
         "(fixed engine)")
    with markdown():
        print("## stage 4, placement 0: blocks of 5e4 (Pe d = 0.2 and its control)")
        print(b)


if __name__ == "__main__":
    main()
