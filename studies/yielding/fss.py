"""Finite size of the aged protocol (docs/yielding.md, section 8.6): the yield threshold of the
aged packings (rough walls, Phi = 0.9, d = 0.5, stokes) at L = 64, 96 (stages 11, 12) and 128
(stages 4, 7, 7b at rest; stages 8-10 driven), three placements each, over the same window of
every drive: WINDOW (2e5 at Pe d = 3.2, the longest run there at every L).

* ``rest``: each aged state's last 5e5 at Pe = 0 (mean mobile V_par in units of V, its largest
  block of 5e4): the aged states must be at rest before they are driven (|V_par| < 2.5e-3, the
  paper's stuck threshold);
* ``drives``: per (L, placement, Pe d), the drive-driven mobility (point minus its own Pe = 0
  control from the same state, over Pe; creep.py's blocks of 2.5e4), its first and last block,
  ``alpha``, the local exponent of mob ~ t^-alpha over the second half of the window, and the
  drive-driven displacement in sites. The displacement stays bounded if alpha > 1 (the packing
  creeps to rest) and grows without bound if alpha < 1 (it flows): alpha = 1 is the threshold;
* ``thresholds``: per (L, placement), Pe*d where alpha crosses 1, interpolated linearly in
  log Pe d between the two drives that bracket it, and per L the mean and standard error of
  log10 Pe*d over the placements, with sigma_y = 0.1 Pe*d sigma/R (sigma_w R/sigma = 0.1 Pe d at
  every L: eta = 680 (L/128)^2).

    python studies/yielding/fss.py > studies/yielding/results/fixed/fss.md
        # + results/fixed/fss.parquet (the blocks), docs/figures/yielding_fss.png

Reads finished runs and the parts/ of runs still going.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import polars as pl
import rustdrops
from aging import _read, finish, rest_histories
from analyse import markdown
from creep import BLOCK, blocks
from creep import series as series128

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
WINDOW = 4e5
SHORT = {3.2: 2e5}  # Pe d: a shorter window
REST = 5e5  # the last part of the aging that must be at rest
RELAX = 5e5  # stage 11's relaxation before its t = 0
LS = (64, 96, 128)
PLACEMENTS = (0, 1, 2)


def runs_of(root: Path) -> dict[float, Path]:
    """{Pe: run directory} of a sweep's --out, whatever its layout."""
    return {rustdrops.Config.load(c).Pe: c.parent
            for c in sorted(root.glob("*/Pe=*/seed=*/t_sim=*/config.toml"))}


def mean_v(run: Path) -> tuple[np.ndarray, np.ndarray]:
    cfg = rustdrops.Config.load(run / "config.toml")
    tr = _read(run, "trajectory", ["t", "droplet", "vx"]).filter(
        ~pl.col("droplet").is_in(list(cfg.frozen or ())))
    g = tr.group_by("t").agg(pl.col("vx").mean()).sort("t")
    return g["t"].to_numpy(), g["vx"].to_numpy() / (cfg.M * cfg.eps / cfg.L)


def rest(runs: Path) -> pl.DataFrame:
    rows = []
    for L in LS[:-1]:
        for s in PLACEMENTS:
            r = runs_of(runs / "stage11_age_fss_phi0.9" / f"L{L}" / f"s{s}").get(0.0)
            if r is None:
                continue
            try:
                t, v = mean_v(r)
            except ValueError:
                continue
            for lo in np.arange(0.0, t[-1], 5e4):
                m = (t >= lo) & (t < lo + 5e4)
                rows.append(dict(L=L, placement=s, age=RELAX + float(lo),
                                 V=float(v[m].mean())))
    h = rest_histories(runs)
    if not h.is_empty():
        rows += [dict(L=128, placement=r["placement"], age=r["age"], V=r["V"])
                 for r in h.iter_rows(named=True)]
    b = pl.DataFrame(rows)
    late = b.filter(pl.col("age") >= pl.col("age").max().over(["L", "placement"]) - REST + 5e4)
    return late.group_by(["L", "placement"]).agg(
        (pl.col("age").max() + 5e4).alias("age_end"), pl.col("V").mean().alias("V_last_5e5"),
        pl.col("V").abs().max().alias("max_abs_block")).sort(["L", "placement"])


def drive_blocks(runs: Path) -> pl.DataFrame:
    rows = []
    for L in LS[:-1]:
        for s in PLACEMENTS:
            by_pe = runs_of(runs / "stage12_aged_fss_phi0.9" / f"L{L}" / f"s{s}")
            if 0.0 not in by_pe:
                continue
            for pe, d in by_pe.items():
                if pe == 0.0:
                    continue
                try:
                    b = blocks(d, by_pe[0.0], 0.0)
                except (ValueError, FileNotFoundError):
                    continue  # no samples yet
                rows += [dict(L=L, placement=s, Pe=pe, Pe_d=round(pe * 0.5, 4), **r) for r in b]
    b128 = series128(runs)
    if not b128.is_empty():
        rows += [dict(L=128, **r) for r in b128.iter_rows(named=True)]
    b = pl.DataFrame(rows)
    win = pl.col("Pe_d").replace_strict(SHORT, default=WINDOW, return_dtype=pl.Float64)
    return b.filter(pl.col("t_lo") + BLOCK <= win + 1.0).sort(["L", "placement", "Pe_d", "t_lo"])


def summary(b: pl.DataFrame, v_unit: dict[int, float]) -> pl.DataFrame:
    rows = []
    for (L, s, ped), g in b.group_by(["L", "placement", "Pe_d"], maintain_order=True):
        mob, t = g["mob"].to_numpy(), g["t_mid"].to_numpy()
        h = len(mob) // 2
        ok = (mob[h:] > 0).all() and len(mob) - h >= 2
        alpha = -np.polyfit(np.log(t[h:]), np.log(mob[h:]), 1)[0] if ok else math.nan
        rows.append(dict(L=L, placement=s, Pe_d=ped, t_end=float(g["t_lo"][-1] + BLOCK),
                         mob_first=float(mob[0]), mob_last=float(mob[-1]), alpha=float(alpha),
                         dx_sites=float(g["dV"].sum() * BLOCK * v_unit[L])))
    return pl.DataFrame(rows).sort(["L", "Pe_d", "placement"])


def crossing(peds: np.ndarray, alpha: np.ndarray) -> tuple[float, str]:
    """Pe*d where alpha falls through 1 (log-linear between the bracketing drives), and the
    bracket as text; nan where no drive brackets it (all at rest, or all flowing)."""
    o = np.argsort(peds)
    p, a = peds[o], alpha[o]
    for i in range(len(p) - 1):
        if a[i] >= 1.0 > a[i + 1]:
            f = (a[i] - 1.0) / (a[i] - a[i + 1])
            return float(10 ** (math.log10(p[i]) + f * math.log10(p[i + 1] / p[i]))), \
                f"{p[i]:g} < Pe*d <= {p[i + 1]:g}"
    if len(a) and (a >= 1.0).all():
        return math.nan, f"Pe*d > {p[-1]:g}"
    if len(a) and (a < 1.0).all():
        return math.nan, f"Pe*d <= {p[0]:g}"
    return math.nan, "not monotone"


def thresholds(s: pl.DataFrame) -> tuple[pl.DataFrame, pl.DataFrame]:
    per = []
    for (L, pl_), g in s.group_by(["L", "placement"], maintain_order=True):
        g = g.filter(pl.col("alpha").is_not_nan())
        x, txt = crossing(g["Pe_d"].to_numpy(), g["alpha"].to_numpy())
        per.append(dict(L=L, placement=pl_, Pe_star_d=x, bracket=txt))
    per_df = pl.DataFrame(per).sort(["L", "placement"])
    rows = []
    for (L,), g in per_df.group_by(["L"], maintain_order=True):
        x = np.log10(g["Pe_star_d"].drop_nans().to_numpy())
        n = len(x)
        m = float(x.mean()) if n else math.nan
        se = float(x.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
        rows.append(dict(L=L, n=n, Pe_star_d=10 ** m, lo=10 ** (m - se), hi=10 ** (m + se),
                         sigma_y=0.1 * 10 ** m, spread=float(x.max() - x.min()) if n else math.nan))
    return per_df, pl.DataFrame(rows).sort("L")


def plot(s: pl.DataFrame, per: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    col = {64: "C0", 96: "C1", 128: "C2"}
    for (L, p), g in s.group_by(["L", "placement"], maintain_order=True):
        g = g.sort("Pe_d")
        ax[0].semilogx(g["Pe_d"], g["alpha"], marker="os^"[p], ls=["-", "--", ":"][p],
                       color=col[L], label=f"L = {L}" if p == 0 else None)
    ax[0].axhline(1.0, color="k", lw=0.6)
    ax[0].set(xlabel="Pe d (sigma_w R / sigma = 0.1 Pe d)",
              ylabel="alpha (mob ~ t^-alpha, second half)",
              title=f"window {WINDOW:.0e} (2e5 at Pe d = 3.2); > 1: creeps to rest")
    for (L, p), g in per.group_by(["L", "placement"], maintain_order=True):
        ax[1].semilogy([L + 3 * (p - 1)], g["Pe_star_d"], marker="os^"[p], color=col[L],
                       ls="none", label=f"placement {p}" if L == 128 else None)
    ax[1].axhline(0.39, color="gray", ls=":", label="paper's Pe*d = 0.39")
    ax[1].set(xlabel="L (channel width; Lx = 128)", ylabel="Pe* d (alpha = 1)",
              xticks=list(LS), title="threshold per placement")
    finish(fig, ax, "finite size of the aged protocol: rough walls, Phi = 0.9, d = 0.5, stokes",
           path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    a = ap.parse_args()
    runs = Path(a.runs)
    b = drive_blocks(runs)
    if b.is_empty():
        print(f"no driven aged runs under {runs}")
        return
    Path(a.out).mkdir(parents=True, exist_ok=True)
    b.write_parquet(Path(a.out) / "fss.parquet")
    cfg = rustdrops.Config.load(next(runs.glob(
        "stage8_aged_phi0.9/s0/d=*/Pe=*/seed=*/t_sim=*/config.toml")))
    v_unit = {L: cfg.M * cfg.eps / L for L in LS}
    s = summary(b, v_unit)
    per, agg = thresholds(s)
    plot(s, per, DOCS / "yielding_fss.png")
    with markdown():
        print("## the aged states at rest: the last 5e5 at Pe = 0 (V_par in units of V)")
        print(rest(runs))
        print(f"\n## driven from rest, over {WINDOW:.0e} (2e5 at Pe d = 3.2): blocks of "
              f"{BLOCK:.1e}")
        print(s)
        print("\n## the threshold per placement (alpha = 1, log-linear between drives)")
        print(per)
        print("\n## per L: geometric mean of Pe*d over placements, +- one standard error "
              "(lo, hi), sigma_y = 0.1 Pe*d sigma/R, spread = max - min of log10 Pe*d")
        print(agg)


if __name__ == "__main__":
    main()
