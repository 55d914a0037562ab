"""Flow curves of the yielding study (issue 13, item 1) from analyse.py's tables: the wall
stress of the drive sigma_w = G L / 2 against the drive-driven flux dQ / Q0_rough (fluid, point
minus its Pe = 0 control) and against the droplets' drive-driven mobility dV / Pe, per family
and d, with the seed errors; a Herschel-Bulkley fit sigma = sigma_y + K gamma_w^n (gamma_w = 6
dQ / L^2, the Newtonian-equivalent wall shear rate) where a family has at least four points
with dQ > 0, and sigma_y = 0 otherwise noted as "not fitted".

    python studies/yielding/analyse.py && python studies/yielding/flow_curves.py
    # -> docs/figures/yielding_flow_curves.png, studies/yielding/results/hb_fits.csv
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
    """sigma = sigma_y + K gamma^n by least squares in sigma (scipy), sigma_y >= 0, n in
    (0.1, 2]; NaNs if it does not converge."""
    from scipy.optimize import curve_fit

    def f(g: np.ndarray, sy: float, k: float, n: float) -> np.ndarray:
        return sy + k * g**n

    try:
        p, cov = curve_fit(f, gamma, sigma, p0=(0.1 * sigma.min(), sigma.max() / gamma.max(), 1.0),
                           bounds=([0.0, 0.0, 0.1], [np.inf, np.inf, 2.0]), maxfev=20000)
        err = np.sqrt(np.diag(cov))
        return dict(sigma_y=p[0], sigma_y_err=err[0], K=p[1], n=p[2], n_err=err[2])
    except (RuntimeError, ValueError):
        nan = math.nan
        return dict(sigma_y=nan, sigma_y_err=nan, K=nan, n=nan, n_err=nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default=str(HERE / "results"))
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
            pl.col("gamma_w").mean().alias("gw")).sort("Pe")
        lab = f"{family}, d = {d:g}"
        a1.errorbar(s["q"].to_numpy(), s["sigma_w"].to_numpy(),
                    xerr=s["q_err"].fill_null(0.0).to_numpy(), marker="o", label=lab)
        a2.errorbar(s["Pe_d"].to_numpy(), s["m"].to_numpy(),
                    yerr=s["m_err"].fill_null(0.0).to_numpy(), marker="o", label=lab)
        ok = s.filter(pl.col("gw") > 0)
        row = dict(family=family, d=d, points=s.height, seeds_max=int(s["n"].max()))
        if ok.height >= 4:
            row.update(hb_fit(ok["gw"].to_numpy(), ok["sigma_w"].to_numpy()))
        fits.append(row)
    a1.set(xlabel="drive-driven flux dQ / Q0 (rough empty channel)",
           ylabel="wall stress of the drive  G L / 2", yscale="log")
    a1.axvline(0.0, color="k", lw=0.5)
    a2.set(xlabel="Pe d", ylabel="drive-driven mobility (V_par - V_ctrl) / Pe", xscale="log")
    a2.axhline(0.0, color="k", lw=0.5)
    for a in (a1, a2):
        a.legend(fontsize=7)
    fig.tight_layout()
    FIG.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG / "yielding_flow_curves.png", dpi=120)
    out = pl.DataFrame(fits)
    out.write_csv(Path(args.results) / "hb_fits.csv")
    with pl.Config(tbl_formatting="MARKDOWN", tbl_hide_dataframe_shape=True,
                   tbl_hide_column_data_types=True, float_precision=4):
        print(out)


if __name__ == "__main__":
    main()
