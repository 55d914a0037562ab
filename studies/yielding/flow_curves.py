"""Flow curves of the yielding study (issue 13, item 1) from analyse.py's tables: the wall
stress of the drive sigma_w = G L / 2 against the drive-driven wall shear rate gamma_w (from the
fluid flux, point minus its Pe = 0 control; a yield stress flattens the curve at small gamma_w)
and the droplets' drive-driven mobility dV / Pe against Pe d, per family and d, with the seed
errors.

    python studies/yielding/analyse.py && python studies/yielding/flow_curves.py \
        > studies/yielding/results/flow_curves.md
    # -> docs/figures/yielding_flow_curves.png, studies/yielding/results/hb_fits.csv

Per family and d (every seed's point is one datum; gamma_w = 6 dQ / L^2, the
Newtonian-equivalent wall shear rate of the drive-driven flux):

* a Herschel-Bulkley fit sigma = sigma_y + K gamma_w^n where the family has >= 4 drives with
  dQ > 0, its errors from a bootstrap over seeds (each placement's points resampled together;
  ``sigma_y_err``, ``n_err``: standard deviations of the refits), and sigma_y over the smallest
  sigma_w run (``sigma_y_rel``: < 1 means the fitted yield stress lies below every drive run);
* a power law sigma = K gamma_w^n (sigma_y = 0) for comparison (``n_pl``);
* the model-free bound: the smallest drive at which the seed-mean mobility is above zero by
  more than 2 standard errors (``Pe_d_flowing``, its sigma_w ``sigma_flowing``): a yield
  stress, if any, lies below it.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import polars as pl

HERE = Path(__file__).parent
FIG = HERE.parent.parent / "docs" / "figures"


def hb_fit(gamma: np.ndarray, sigma: np.ndarray) -> dict[str, float]:
    """sigma = sigma_y + K gamma^n by least squares in log sigma (the drives span decades),
    sigma_y >= 0, n in [0.1, 2]; NaNs if it does not converge."""
    from scipy.optimize import curve_fit

    def f(g: np.ndarray, sy: float, k: float, n: float) -> np.ndarray:
        return np.log(sy + k * g**n)

    try:
        p, _ = curve_fit(f, gamma, np.log(sigma),
                         p0=(0.1 * sigma.min(), sigma.max() / gamma.max(), 1.0),
                         bounds=([0.0, 1e-30, 0.1], [np.inf, np.inf, 2.0]), maxfev=20000)
        return dict(sigma_y=float(p[0]), K=float(p[1]), n=float(p[2]))
    except (RuntimeError, ValueError):
        return dict(sigma_y=math.nan, K=math.nan, n=math.nan)


def power_law(gamma: np.ndarray, sigma: np.ndarray) -> tuple[float, float]:
    n, lk = np.polyfit(np.log(gamma), np.log(sigma), 1)
    return float(math.exp(lk)), float(n)


def fit_family(g: pl.DataFrame, n_boot: int = 200, seed: int = 0) -> dict[str, float]:
    ok = g.filter(pl.col("gamma_w") > 0)
    out: dict[str, float] = {}
    if ok["Pe"].n_unique() < 4:
        return out
    gm, sg = ok["gamma_w"].to_numpy(), ok["sigma_w"].to_numpy()
    out.update(hb_fit(gm, sg))
    out["K_pl"], out["n_pl"] = power_law(gm, sg)
    seeds = sorted(set(ok["seed"].to_list()))
    if len(seeds) > 1:
        rng = np.random.default_rng(seed)
        sy, nn = [], []
        for _ in range(n_boot):
            pick = rng.choice(seeds, size=len(seeds), replace=True)
            b = pl.concat([ok.filter(pl.col("seed") == s) for s in pick])
            if b["Pe"].n_unique() < 4:
                continue
            r = hb_fit(b["gamma_w"].to_numpy(), b["sigma_w"].to_numpy())
            sy.append(r["sigma_y"])
            nn.append(r["n"])
        out["sigma_y_err"] = float(np.nanstd(sy)) if sy else math.nan
        out["n_err"] = float(np.nanstd(nn)) if nn else math.nan
    out["sigma_y_rel"] = out["sigma_y"] / float(sg.min())
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default=str(HERE / "results"))
    ap.add_argument("--figure-suffix", default="",
                    help="appended to the figure's name (e.g. _fixed for results/fixed)")
    args = ap.parse_args()
    pts = pl.read_parquet(Path(args.results) / "points.parquet")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    fits = []
    for (family, d), g in pts.sort("Pe").group_by(["family", "d"], maintain_order=True):
        s = g.group_by("Pe").agg(
            pl.col("sigma_w").first(), pl.col("Pe_d").first(), pl.len().alias("n"),
            pl.col("dQ_rough").mean().alias("q"),
            (pl.col("dQ_rough").std() / pl.len().sqrt()).alias("q_err"),
            pl.col("mobility").mean().alias("m"),
            (pl.col("mobility").std() / pl.len().sqrt()).alias("m_err"),
            pl.col("gamma_w").mean().alias("gw"),
            (pl.col("gamma_w").std() / pl.len().sqrt()).alias("gw_err"),
            pl.col("eta").first()).sort("Pe")
        lab = f"{family}, d = {d:g} ({int(s['n'].max())} seed(s))"
        a1.errorbar(s["gw"].to_numpy(), s["sigma_w"].to_numpy(),
                    xerr=s["gw_err"].fill_null(0.0).to_numpy(), marker="o", label=lab)
        a2.errorbar(s["Pe_d"].to_numpy(), s["m"].to_numpy(),
                    yerr=s["m_err"].fill_null(0.0).to_numpy(), marker="o", label=lab)
        row: dict[str, object] = dict(family=family, d=d, drives=s.height,
                                      seeds_max=int(s["n"].max()))
        flowing = s.filter((pl.col("n") > 1) & (pl.col("m") - 2 * pl.col("m_err") > 0))
        row["Pe_d_flowing"] = float(flowing["Pe_d"].min()) if flowing.height else math.nan
        row["sigma_flowing"] = float(flowing["sigma_w"].min()) if flowing.height else math.nan
        row.update(fit_family(g))
        fits.append(row)
    gl = np.logspace(np.log10(max(pts["gamma_w"].filter(pts["gamma_w"] > 0).min(), 1e-30)),
                     np.log10(pts["gamma_w"].max()), 20)
    eta = float(pts["eta"][0])
    a1.plot(gl, eta * gl, "k:", lw=0.8, label="the solvent alone, sigma = eta gamma")
    a1.set(xlabel="drive-driven wall shear rate  gamma_w = 6 dQ / L^2",
           ylabel="wall stress of the drive  G L / 2", xscale="log", yscale="log")
    a2.set(xlabel="Pe d", ylabel="drive-driven mobility (V_par - V_ctrl) / Pe", xscale="log")
    a2.axhline(0.0, color="k", lw=0.5)
    a2.axvline(0.39, color="gray", ls=":", lw=0.8)
    a2.text(0.39, 0.02, " paper's yielding, Pe d = 0.39", fontsize=7, color="gray")
    for a in (a1, a2):
        a.legend(fontsize=6)
    fig.tight_layout()
    FIG.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG / f"yielding_flow_curves{args.figure_suffix}.png", dpi=120)
    out = pl.DataFrame(fits)
    out.write_csv(Path(args.results) / "hb_fits.csv")
    with pl.Config(tbl_formatting="MARKDOWN", tbl_hide_dataframe_shape=True, tbl_cols=20,
                   tbl_width_chars=250, tbl_hide_column_data_types=True, float_precision=4):
        print(out)


if __name__ == "__main__":
    main()
