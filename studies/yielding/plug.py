"""Item 3 (plug flow) on the aged packings (docs/yielding.md, section 8.7): the droplets' and
the fluid's drive-driven u_x(y) at L = 128 (rough walls, Phi = 0.9, d = 0.5, stokes), three
placements, from the state aged at Pe = 0 to 4.5e6 after placing:

* the paper's named points at d = 0.5, Pe = 0.62, 3.14, 15.7 (stage 13), and stage 8-10's
  Pe d = 0.8 (stage 9's continuation: 2e5-6e5 after the drive started), 1.6, 3.2;
* for contrast, stage 5's flowing points (Pe d = 0.8, 3.2 over 2e5 after the 5e5 relaxation,
  before the packings aged: ``state`` = unaged);
* each profile is the point's minus its own Pe = 0 control from the same state over the same
  window (the second half of the point's run), over Pe V: 1 at the empty channel's centreline;
  droplets: the rows' summed droplet momentum over their summed droplet density
  (profiles.parquet), fluid: u_fluid;
* folded about the centreline (s = |y - L/2|, h = L/2): ``u_centre`` (s < R), ``u_wall``
  (s >= h - R, the wall layer between the asperities), ``y_plug``: the half width out to which
  u stays within PLUG_LOSS of the centre-to-wall drop, ``slip_planes``: where the local shear
  rate -du/ds peaks above twice its mean, each with the share of the drop within R/2 of it
  (>= 10 % listed), ``share_top2``: the two largest shares together (1: the whole drop on two
  planes, rigid layers sliding; a continuum plug flow spreads it over the yielded zone);
* ``yp_pred``: the plug half width a continuum yield stress predicts, h sigma_y / sigma_w =
  h Pe*d / (Pe d), with each placement's Pe*d from fss.py (alpha = 1 over 4e5 at L = 128).

    python studies/yielding/plug.py > studies/yielding/results/fixed/plug.md
        # + results/fixed/plug.parquet (the folded profiles), docs/figures/yielding_plug.png
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import fss
import matplotlib.pyplot as plt
import numpy as np
import polars as pl
import rustdrops
from aging import _read, finish
from analyse import markdown
from fss import runs_of

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
PLUG_LOSS = 0.1  # the plug ends where u has lost this share of its centre-to-wall drop


def points(runs: Path, s: int) -> list[tuple[float, Path, Path]]:
    """(Pe, point, control) for placement s; each control covers its point's window on the same
    clock (stage 9 continues stage 8 from its final state, and so does its control)."""
    out = []
    ctrl10 = runs_of(runs / "stage10_bracket_phi0.9" / f"s{s}")
    for pe, d in runs_of(runs / "stage13_named_phi0.9" / f"s{s}").items():
        if 0.0 in ctrl10:
            out.append((pe, d, ctrl10[0.0]))
    for fam, pes in (("stage9_creep_phi0.9", (1.6,)), ("stage10_bracket_phi0.9", (3.2,)),
                     ("stage8_aged_phi0.9", (6.4,))):
        by = runs_of(runs / fam / f"s{s}")
        for pe in pes:
            if pe in by and 0.0 in by:
                out.append((pe, by[pe], by[0.0]))
    return sorted(out, key=lambda p: p[0])


def unaged(runs: Path, s: int) -> list[tuple[float, Path, Path]]:
    """Stage 5's flowing points (Pe d = 0.8, 3.2, 2e5 after the 5e5 relaxation, before the
    packing aged) and their control, the same analysis for contrast."""
    by = runs_of(runs / "stage5_rough_stokes_phi0.9" / f"s{s}")
    return [(pe, by[pe], by[0.0]) for pe in (1.6, 6.4) if pe in by and 0.0 in by]


def profile(run: Path, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(y, droplet u_x, fluid u_x) averaged over lo <= t <= hi."""
    p = _read(run, "profiles", ["t", "y", "momentum", "density", "u_fluid"]).filter(
        (pl.col("t") >= lo) & (pl.col("t") <= hi)).group_by("y").agg(
        pl.col("momentum").sum(), pl.col("density").sum(), pl.col("u_fluid").mean()).sort("y")
    return (p["y"].to_numpy(), p["momentum"].to_numpy() / p["density"].to_numpy(),
            p["u_fluid"].to_numpy())


def shape(s: np.ndarray, u: np.ndarray, h: float, r: float) -> dict:
    """The plug and the slip planes of a folded profile u(s) (s ascending, one value per row)."""
    uc = float(u[s < r].mean())  # the central droplet layer
    uw = float(u[s >= h - r].mean())  # the wall layer, between the asperities
    drop = uc - uw
    out = dict(u_centre=uc, u_wall=uw)
    if not drop > 0:
        return {**out, "y_plug": math.nan, "slip_planes": "", "share_top2": math.nan}
    # the plug: out to where u has lost PLUG_LOSS of the centre-to-wall drop
    below = np.nonzero(u < uc - PLUG_LOSS * drop)[0]
    y_plug = float(s[below[0]]) if below.size else float(h)
    # slip planes: maxima of the local shear rate -du/ds (running mean over 3 rows) above twice
    # its mean, each with the share of the drop within R/2 of it
    g = -np.gradient(u, s)
    g = np.convolve(g, np.ones(3) / 3, mode="same")
    peaks = [i for i in range(1, g.size - 1)
             if g[i] >= g[i - 1] and g[i] > g[i + 1] and g[i] > 2 * g.mean()]
    planes = []
    for i in peaks:
        m = np.abs(s - s[i]) <= r / 2
        planes.append((float(s[i]), float(np.trapezoid(g[m], s[m]) / drop)))
    planes = [p for p in planes if p[1] >= 0.1]
    top2 = sum(sorted((p[1] for p in planes), reverse=True)[:2])
    return {**out, "y_plug": y_plug,
            "slip_planes": " ".join(f"{a:.0f}({b:.0%})" for a, b in planes),
            "share_top2": float(top2)}


def fold(point: Path, ctrl: Path, pe_star_d: float, **label: object
         ) -> tuple[list[dict], list[dict]]:
    """A point's drive-driven profiles over its run's second half, less its control's over the
    same window, folded about the centreline: (the shape rows of the droplets and the fluid,
    the profile rows), each row starting with ``label``; empty while the window has no
    samples. ``pe_star_d``: the placement's threshold, for the continuum plug ``yp_pred``."""
    cfg = rustdrops.Config.load(point / "config.toml")
    lo, hi = cfg.t_sim / 2, cfg.t_sim
    try:
        y, ud, uf = profile(point, lo, hi)
        yc, udc, ufc = profile(ctrl, lo, hi)
    except ValueError:
        return [], []  # no samples in the window yet
    if y.size != yc.size or y.size == 0:
        return [], []
    v = cfg.Pe * cfg.M * cfg.eps / cfg.L
    ud, uf = (ud - udc) / v, (uf - ufc) / v
    h = cfg.L / 2
    sfold = np.abs(y - h)
    order = np.argsort(sfold, kind="stable")
    # fold: the mean of the two rows at the same distance from the centreline
    sf, udf, uff = (sfold[order].reshape(-1, 2).mean(axis=1),
                    ud[order].reshape(-1, 2).mean(axis=1),
                    uf[order].reshape(-1, 2).mean(axis=1))
    ped = round(cfg.Pe * cfg.d, 4)
    pred = min(h * pe_star_d / ped, h)
    rows = [dict(**label, Pe_d=ped, profile=what, window=f"{lo:.0e}-{hi:.0e}", yp_pred=pred,
                 **shape(sf, u, h, cfg.R)) for what, u in (("droplets", udf), ("fluid", uff))]
    prof = [dict(**label, s=float(a_), u_droplets=float(b_), u_fluid=float(c_))
            for a_, b_, c_ in zip(sf, udf, uff, strict=True)]
    return rows, prof


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    a = ap.parse_args()
    runs = Path(a.runs)
    per, _ = fss.thresholds(fss.summary(fss.drive_blocks(runs), fss.v_units(runs)))
    pe_star_d = {r["placement"]: r["Pe_star_d"] for r in
                 per.filter(pl.col("L") == 128).iter_rows(named=True)}
    rows, prof = [], []
    todo = [(k, st, *p_) for k in (0, 1, 2)
            for st, f in (("aged", points), ("unaged", unaged)) for p_ in f(runs, k)]
    for s, state, pe, point, ctrl in todo:
        r, f = fold(point, ctrl, pe_star_d.get(s, math.nan), state=state, placement=s, Pe=pe)
        rows += r
        prof += f
    if not rows:
        print(f"no aged driven runs under {runs}")
        return
    t = pl.DataFrame(rows).sort(["profile", "state", "Pe", "placement"])
    p = pl.DataFrame(prof)
    Path(a.out).mkdir(parents=True, exist_ok=True)
    p.write_parquet(Path(a.out) / "plug.parquet")
    plot(p, t, DOCS / "yielding_plug.png")
    with markdown():
        print("## plug flow of the aged packings (L = 128): drive-driven u_x(s) / (Pe V), "
              f"s = |y - L/2| (h = 64, R = 8); y_plug: where u has lost {PLUG_LOSS:.0%} of "
              "u_centre - u_wall; slip planes: s (share of the drop within R/2)")
        print(t)


def plot(p: pl.DataFrame, t: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 3, figsize=(15, 4), sharey=True)
    pes = sorted(p["Pe"].unique().to_list())
    cmap = plt.get_cmap("viridis")
    p = p.filter(pl.col("state") == "aged")
    t = t.filter(pl.col("state") == "aged")
    for s in (0, 1, 2):
        for k, pe in enumerate(pes):
            g = p.filter((pl.col("placement") == s) & (pl.col("Pe") == pe)).sort("s")
            if g.is_empty():
                continue
            c = cmap(k / max(len(pes) - 1, 1))
            ax[s].plot(g["s"], g["u_droplets"], color=c, label=f"Pe d = {pe * 0.5:g}")
            ax[s].plot(g["s"], g["u_fluid"], color=c, ls=":", lw=0.8)
            f = t.filter((pl.col("placement") == s) & (pl.col("Pe") == pe)
                         & (pl.col("profile") == "droplets"))
            if not f.is_empty() and f["yp_pred"][0] < 64:
                ax[s].axvline(f["yp_pred"][0], color=c, lw=0.6, ls="--")
        ax[s].axhline(0, color="k", lw=0.5)
        ax[s].set(xlabel="s = |y - L/2| (sites)", title=f"placement {s}")
    ax[0].set_ylabel("drive-driven u_x / (Pe V)")
    finish(fig, ax, "plug flow of the aged packings (rough walls, Phi = 0.9, d = 0.5, L = 128): "
           "droplets solid, fluid dotted, a continuum yield stress's plug edge dashed", path)


if __name__ == "__main__":
    main()
