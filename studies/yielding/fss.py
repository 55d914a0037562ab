"""Finite size of the aged protocol (docs/yielding.md, section 8.6): the yield threshold of the
aged packings (rough walls, Phi = 0.9, d = 0.5, stokes) at L = 64, 96 (stages 11, 12) and 128
(placements 0-2: stages 4, 7, 7b at rest, stages 8-10 driven; 3, 4: stages 11, 12), three
placements at L = 64, 96 and five at 128, over the same window of
every drive: WINDOW (2e5 at Pe d = 3.2, the longest run there at every L), on two clocks:
the flow time, and the viscous time t / eta (windows and blocks x (L/128)^2 at L < 128: eta =
680 (L/128)^2 keeps Ca and sigma_w at a given Pe d, so a creep set by the fluid runs (128/L)^2
faster at the smaller L).

* ``rest``: each aged state's last 5e5 at Pe = 0 (mean mobile V_par in units of V, its largest
  block of 5e4): the aged states must be at rest before they are driven (|V_par| < 2.5e-3, the
  paper's stuck threshold; ``at_rest``): a placement that is not is shown but left out of the
  per-L thresholds;
* ``drives``: per (L, placement, Pe d), the drive-driven mobility (point minus its own Pe = 0
  control from the same state, over Pe; creep.py's blocks of 2.5e4), its first and last block,
  ``alpha``, the local exponent of mob ~ t^-alpha over the second half of the window, and the
  drive-driven displacement in sites. The displacement stays bounded if alpha > 1 (the packing
  creeps to rest) and grows without bound if alpha < 1 (it flows): alpha = 1 is the threshold.
  ``nonlinear``: the displacement per unit drive over the window, over the same at Pe d = 0.2
  (REF_PED) on the same state and window: 1 while the response is linear in the drive (a creep
  compliance), above 1 where the drive yields the packing more than in proportion;
* ``thresholds``: per (L, placement), Pe*d where alpha crosses 1, interpolated linearly in
  log Pe d between the two drives that bracket it (and, the second criterion, where
  ``nonlinear`` crosses NONLINEAR = 1.1, a choice: 10 % beyond proportional); per L, the mean
  and standard error of log10 Pe*d over the placements, with sigma_y = 0.1 Pe*d sigma/R
  (sigma_w R/sigma = 0.1 Pe d at every L: eta = 680 (L/128)^2). The first drive that flows
  sets it; a larger drive whose alpha is again > 1 is flagged "rest again at"
  (``alpha_last_quarter``, the exponent over the window's last quarter, shows whether a creep
  event inside the window made it so).

    python studies/yielding/fss.py > studies/yielding/results/fixed/fss.md
        # + results/fixed/fss.parquet (the blocks), docs/figures/yielding_fss.png
    rustdrops phase-diagram studies/yielding/results/fixed/fss_points.parquet \
        --yield-observable alpha --yield-threshold 1 --select clock=flow --select L=64 \
        --select at_rest=true \
        --out /tmp/pd64          # (and L=96, 128; --yield-observable V_drive: the paper's rule)

Reads finished runs and the parts/ of runs still going.
"""

from __future__ import annotations

import argparse
import functools
import math
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import polars as pl
import rustdrops
from aging import finish, rest_histories
from analyse import markdown
from creep import BLOCK, blocks, local_exponent, velocity
from creep import series as series128

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
WINDOW = 4e5
SHORT = {3.2: 2e5}  # Pe d: a shorter window
REST = 5e5  # the last part of the aging that must be at rest
STUCK = 2.5e-3  # ... |V_par| below the paper's stuck threshold (units of V)
RELAX = 5e5  # stage 11's relaxation before its t = 0
LS = (64, 96, 128)
NONLINEAR = 1.1  # the second criterion: 10 % more displacement than in proportion
REF_PED = 0.2  # the reference drive of ``nonlinear`` (at rest on every placement at L = 128)
PLACEMENTS = (0, 1, 2, 3, 4)  # 3, 4 at L = 128 only (stage11b.sh)


def runs_of(root: Path) -> dict[float, Path]:
    """{Pe: run directory} of a sweep's --out, whatever its layout; a run the engine stopped
    (error.txt: e.g. a droplet at its box's edge) is left out."""
    return {rustdrops.Config.load(c).Pe: c.parent
            for c in sorted(root.glob("*/Pe=*/seed=*/t_sim=*/config.toml"))
            if not (c.parent / "error.txt").exists()}


def v_units(runs: Path) -> dict[int, float]:
    """The velocity unit V = M eps / L at each L (M, eps from a stage-8 run: the same at all L;
    on a checkout without that run, from stage 8's sweep file, the defaults where it sets none)."""
    f = next(runs.glob("stage8_aged_phi0.9/s0/d=*/Pe=*/seed=*/t_sim=*/config.toml"), None)
    if f is not None:
        cfg = rustdrops.Config.load(f)
        m, eps = cfg.M, cfg.eps
    else:
        base = tomllib.loads((HERE / "stage8_aged_phi0.9_s0.toml").read_text())["base"]
        dflt = rustdrops.Config()
        m, eps = base.get("M", dflt.M), base.get("eps", dflt.eps)
    return {L: m * eps / L for L in LS}


@functools.cache  # dscale.py and eta.py read it once per clock
def rest(runs: Path) -> pl.DataFrame:
    rows = []
    for L in LS:
        for s in PLACEMENTS:
            r = runs_of(runs / "stage11_age_fss_phi0.9" / f"L{L}" / f"s{s}").get(0.0)
            if r is None:
                continue
            try:
                t, v = velocity(r)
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
    if not rows:  # a checkout without stage 11's and the aging runs
        return pl.DataFrame()
    b = pl.DataFrame(rows)
    late = b.filter(pl.col("age") >= pl.col("age").max().over(["L", "placement"]) - REST + 5e4)
    return late.group_by(["L", "placement"]).agg(
        (pl.col("age").max() + 5e4).alias("age_end"), pl.col("V").mean().alias("V_last_5e5"),
        pl.col("V").abs().max().alias("max_abs_block")).with_columns(
        at_rest=pl.col("V_last_5e5").abs() < STUCK).sort(["L", "placement"])


def scale(L: int, clock: str) -> float:
    """The factor on blocks and windows: 1 on the flow clock; eta / 680 = (L/128)^2 on the
    viscous clock (times in units of eta R / sigma: the same Ca, the same sigma_w, so a linear
    creep's curve of t / eta is the same at every L if the viscous time sets it)."""
    return 1.0 if clock == "flow" else (L / 128) ** 2


def point_blocks(by_pe: dict[float, Path], block: float, deformability: float,
                 pes: tuple[float, ...] | None = None, **label: object) -> list[dict]:
    """creep.py's blocks of every driven point of one sweep (``pes``: these Pe only) against
    that sweep's own Pe = 0 control, each row starting with ``label``, Pe, Pe d and the block;
    none without a control, a point without samples yet left out."""
    if 0.0 not in by_pe:
        return []
    rows = []
    for pe, r in by_pe.items():
        if pe == 0.0 or (pes is not None and pe not in pes):
            continue
        try:
            b = blocks(r, by_pe[0.0], 0.0, block)
        except (ValueError, FileNotFoundError):
            continue  # no samples yet
        rows += [dict(**label, Pe=pe, Pe_d=round(pe * deformability, 4), block=block, **x)
                 for x in b]
    return rows


@functools.cache  # dscale.py and eta.py read it once per clock
def drive_blocks(runs: Path, clock: str = "flow") -> pl.DataFrame:
    rows = []
    for L in LS:
        k = scale(L, clock)
        for s in PLACEMENTS:
            rows += point_blocks(runs_of(runs / "stage12_aged_fss_phi0.9" / f"L{L}" / f"s{s}"),
                                 BLOCK * k, 0.5, L=L, placement=s)
    b128 = series128(runs)
    if not b128.is_empty():
        rows += [dict(L=128, placement=r.pop("placement"), Pe=r.pop("Pe"), Pe_d=r.pop("Pe_d"),
                      block=BLOCK, **r) for r in b128.iter_rows(named=True)]
    if not rows:  # a checkout without stages 8-12's runs
        return pl.DataFrame()
    b = pl.DataFrame(rows)
    k = pl.col("L").cast(pl.Float64).replace_strict({L: scale(L, clock) for L in LS})
    win = pl.col("Pe_d").replace_strict(SHORT, default=WINDOW, return_dtype=pl.Float64) * k
    return b.filter(pl.col("t_lo") + pl.col("block") <= win + 1.0).sort(
        ["L", "placement", "Pe_d", "t_lo"])


def summary(b: pl.DataFrame, v_unit: dict, key: str = "L") -> pl.DataFrame:
    """Per (key, placement, Pe d): key is the family column (L here; d in dscale.py), v_unit
    the velocity unit V = M eps / L of each key's value."""
    rows = []
    for (k, s, ped), g in b.group_by([key, "placement", "Pe_d"], maintain_order=True):
        mob, t = g["mob"].to_numpy(), g["t_mid"].to_numpy()
        blk = float(g["block"][0])
        rows.append({key: k, "placement": s, "Pe_d": ped, "t_end": float(g["t_lo"][-1] + blk),
                     "mob_first": float(mob[0]), "mob_last": float(mob[-1]),
                     "alpha": local_exponent(t, mob, 0.5),
                     "alpha_last_quarter": local_exponent(t, mob, 0.75),
                     "dx_sites": float(g["dV"].sum() * blk * v_unit[k])})
    out = pl.DataFrame(rows).sort([key, "Pe_d", "placement"])
    return out.with_columns(nonlinear=pl.Series([nonlinearity(b, r, v_unit, key)
                                                 for r in out.iter_rows(named=True)]))


def nonlinearity(b: pl.DataFrame, r: dict, v_unit: dict, key: str = "L") -> float:
    """A point's displacement per unit drive over its window (``dx_sites``), over the same at
    the reference drive REF_PED on the same state, summed over the same window: 1 in the linear
    (creep-compliance) response, above 1 once the drive yields the packing more than in
    proportion."""
    g = b.filter((pl.col(key) == r[key]) & (pl.col("placement") == r["placement"])
                 & (pl.col("Pe_d") == REF_PED)
                 & (pl.col("t_lo") + pl.col("block") <= r["t_end"] + 1.0))
    if g.is_empty() or float(g["t_lo"].max() + g["block"][0]) < r["t_end"] - 1.0:
        return math.nan
    ref = float((g["dV"] * g["block"]).sum() * v_unit[r[key]]) / REF_PED
    return r["dx_sites"] / r["Pe_d"] / ref


def crossing(peds: np.ndarray, alpha: np.ndarray) -> tuple[float, str]:
    """Pe*d where alpha falls through 1 (log-linear between the bracketing drives), and the
    bracket as text; nan where no drive brackets it (all at rest, or all flowing)."""
    o = np.argsort(peds)
    p, a = peds[o], alpha[o]
    for i in range(len(p) - 1):
        if a[i] >= 1.0 > a[i + 1]:
            f = (a[i] - 1.0) / (a[i] - a[i + 1])
            # the first drive that flows sets it; a larger one read as at rest is flagged
            again = "; rest again at " + ", ".join(
                f"{x:g}" for x, y in zip(p[i + 1:], a[i + 1:], strict=True) if y >= 1.0)
            return float(10 ** (math.log10(p[i]) + f * math.log10(p[i + 1] / p[i]))), \
                f"{p[i]:g} < Pe*d <= {p[i + 1]:g}" + (again if (a[i + 1:] >= 1.0).any() else "")
    if len(a) and (a >= 1.0).all():
        return math.nan, f"Pe*d > {p[-1]:g}"
    if len(a) and (a < 1.0).all():
        return math.nan, f"Pe*d <= {p[0]:g}"
    return math.nan, "not monotone"


def censored_median(x: np.ndarray, brackets: list[str]) -> float:
    """The median over placements, those with no crossing counted on their side of the drives
    run ("Pe*d <= a": below every crossing; "Pe*d > b": above); nan if the middle one is such a
    bound (the geometric mean and its error use the crossings only)."""
    v = [(-math.inf if b.startswith("Pe*d <=") else math.inf) if math.isnan(a) else a
         for a, b in zip(x, brackets, strict=True)]
    m = float(np.median(v)) if v else math.nan
    return m if math.isfinite(m) else math.nan


def thresholds(s: pl.DataFrame, at_rest: pl.DataFrame | None = None, key: str = "L"
               ) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Per placement, and per L (key) over the placements whose aged state was at rest (all,
    without ``at_rest``)."""
    per = []
    for (L, pl_), g in s.group_by([key, "placement"], maintain_order=True):
        g = g.filter(pl.col("alpha").is_not_nan())
        x, txt = crossing(g["Pe_d"].to_numpy(), g["alpha"].to_numpy())
        # the same crossing for the displacement's departure from proportionality (nonlinear
        # rising through NONLINEAR, written as a quantity falling through 1)
        xn, txtn = crossing(g["Pe_d"].to_numpy(), 1.0 + NONLINEAR - g["nonlinear"].to_numpy())
        per.append({key: L, "placement": pl_, "Pe_star_d": x, "bracket": txt,
                    "Pe_star_d_nonlinear": xn, "bracket_nonlinear": txtn})
    per_df = pl.DataFrame(per).sort([key, "placement"])
    if at_rest is not None:
        per_df = per_df.join(at_rest.select(key, "placement", "at_rest"), on=[key, "placement"],
                             how="left").with_columns(pl.col("at_rest").fill_null(False))
    else:
        per_df = per_df.with_columns(at_rest=pl.lit(True))
    rows = []
    for (L,), g in per_df.filter(pl.col("at_rest")).group_by([key], maintain_order=True):
        med = {k: censored_median(g[k].to_numpy(), g[b].to_list())
               for k, b in (("Pe_star_d", "bracket"), ("Pe_star_d_nonlinear", "bracket_nonlinear"))}
        x = np.log10(g["Pe_star_d"].drop_nans().to_numpy())
        n = len(x)
        m = float(x.mean()) if n else math.nan
        se = float(x.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
        xn = np.log10(g["Pe_star_d_nonlinear"].drop_nans().to_numpy())
        rows.append({key: L, "n": n, "Pe_star_d": 10 ** m, "lo": 10 ** (m - se),
                     "hi": 10 ** (m + se), "sigma_y": 0.1 * 10 ** m,
                     "spread": float(x.max() - x.min()) if n else math.nan,
                     "n_nonlinear": len(xn),
                     "Pe_star_d_nonlinear": 10 ** float(xn.mean()) if len(xn) else math.nan,
                     "median": med["Pe_star_d"], "median_nonlinear": med["Pe_star_d_nonlinear"]})
    return per_df, pl.DataFrame(rows).sort(key)


def plot(s: pl.DataFrame, per: pl.DataFrame, perv: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    col = {64: "C0", 96: "C1", 128: "C2"}
    for (L, p), g in s.group_by(["L", "placement"], maintain_order=True):
        g = g.sort("Pe_d")
        ax[0].semilogx(g["Pe_d"], g["alpha"], marker="os^Dv"[p], ls=["-", "--", ":", "-.", "-"][p],
                       color=col[L], label=f"L = {L}" if p == 0 else None)
    ax[0].axhline(1.0, color="k", lw=0.6)
    ax[0].set(xlabel="Pe d (sigma_w R / sigma = 0.1 Pe d)",
              ylabel="alpha (mob ~ t^-alpha, second half)",
              title=f"flow clock: window {WINDOW:.0e} (2e5 at Pe d = 3.2); > 1: creeps to rest")
    for tab, fill, lab in ((per, "full", "flow clock"), (perv, "none", "viscous clock")):
        for (L, p), g in tab.group_by(["L", "placement"], maintain_order=True):
            ax[1].semilogy([L + 3 * (p - 2)], g["Pe_star_d"], marker="os^Dv"[p], color=col[L],
                           fillstyle=fill, ls="none",
                           label=f"placement {p}, {lab}" if L == 128 else None)
    ax[1].axhline(0.39, color="gray", ls=":", label="paper's Pe*d = 0.39")
    ax[1].set(xlabel="L (channel width; Lx = 128)", ylabel="Pe* d (alpha = 1)",
              xticks=list(LS), title="threshold per placement (open: viscous clock)")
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
    v_unit = v_units(runs)
    s = summary(b, v_unit)
    rs = rest(runs)
    per, agg = thresholds(s, rs)
    sv = summary(drive_blocks(runs, "viscous"), v_unit)
    perv, aggv = thresholds(sv, rs)
    plot(s, per, perv, DOCS / "yielding_fss.png")
    # one row per (clock, L, placement, drive) for `rustdrops phase-diagram` (the seeds are the
    # placements; V_drive: the drive-driven V_par of the window's last block, units of V; gamma2
    # is not measured on these windows)
    pts = pl.concat([t.with_columns(clock=pl.lit(c)) for c, t in (("flow", s), ("viscous", sv))])
    pts = pts.join(rs.select("L", "placement", "at_rest"), on=["L", "placement"], how="left")
    pts.with_columns(d=pl.lit(0.5), Pe=pl.col("Pe_d") / 0.5, seed=pl.col("placement"),
                     V_drive=pl.col("mob_last") * pl.col("Pe_d") / 0.5,
                     gamma2=pl.lit(math.nan)).write_parquet(Path(a.out) / "fss_points.parquet")
    with markdown():
        print("## the aged states at rest: the last 5e5 at Pe = 0 (V_par in units of V; at_rest: "
              f"|V_par| < {STUCK:g})")
        print(rs)
        for clock, tab, p_, g_ in (("flow", s, per, agg), ("viscous", sv, perv, aggv)):
            print(f"\n# on the {clock} clock: window {WINDOW:.0e} (2e5 at Pe d = 3.2), blocks of "
                  f"{BLOCK:.1e}" + (", both x (L/128)^2 (eta / 680)" if clock == "viscous"
                                    else ""))
            print("\n## driven from rest")
            print(tab)
            print("\n## the threshold per placement (alpha = 1, log-linear between drives)")
            print(p_)
            print("\n## per L: geometric mean of the crossings over the placements at rest, +- one "
                  "standard error (lo, hi), sigma_y = 0.1 Pe*d sigma/R, spread = max - min of "
                  "log10 Pe*d; median: over all placements at rest, those without a crossing on "
                  "their side")
            print(g_)


if __name__ == "__main__":
    main()
