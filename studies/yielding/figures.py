"""Figures and tables of the yielding study's items 3-5 (issue 13; docs/yielding.md, section 8)
from analyse.py's points table and the runs it names:

    python studies/yielding/analyse.py && python studies/yielding/figures.py \
        > studies/yielding/results/figures.md

* item 3, plug flow (docs/figures/yielding_profiles.png, results/profiles.parquet): the fluid's
  and the droplets' drive-driven u_x(y) (point minus its Pe = 0 control over the same window,
  the second half of t_sim; droplets: each droplet's centre velocity weighted by its phi in
  each row, the frozen ones at 0, so the rows of the asperities read low) in units
  of the empty channel's centreline speed Pe V, and the plug width w: the central band where the
  fluid's |du/dy| (smoothed over 9 rows) is below 10 % of its largest value. A Newtonian
  (parabolic) profile has w = 0.1 L (0.086 L by this estimate on the rows; ``newtonian_rel``)
  and a Bingham profile with a plug of 0.3 L gives 0.35 L; a material with a yield stress
  sigma_y moves as a solid
  where G |y - L/2| < sigma_y, i.e. w = 2 sigma_y / G (``sigma_at_plug_edge_rel``: the stress
  at the band's edge over the wall stress, = w / L). Profiles and widths are of the seeds' mean
  (``plug_width_rel_seeds``: each seed's own).
* item 4, stick-slip (docs/figures/yielding_stick_slip.png): at the smallest drive of each
  family, V_par(t) of the point and of its control (running means over 2000 time units) and
  their difference, one mobile droplet's x(t) (the one nearest the centreline at the start of
  the window, unwrapped) and the overlap potential U_O(x) of the point (overlap_potential.parquet);
  the table: the fraction of the window's 2000-unit running means of the drive-driven V_par
  below 10 % of its mean (``slow_fraction``: long arrests would raise it), the droplet's
  displacement, and U_O's contrast (max - min) / mean.
* item 5, lanes (docs/figures/yielding_lanes.png): Psi_L and Psi' against Pe d per family
  (seed mean and standard error), beside the dry model's (studies/phase_diagram/results.parquet,
  smooth walls, Phi = 0.67, d = 0.5).
"""

from __future__ import annotations

import argparse
import functools
import math
from pathlib import Path

import numpy as np
import polars as pl

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
FIG = ROOT / "docs" / "figures"


@functools.lru_cache(maxsize=64)  # a control is read once per point it serves
def _window_profiles(run: Path, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(y, fluid u_x(y), droplets' u_x(y)) averaged over lo <= t <= hi."""
    p = pl.read_parquet(run / "profiles.parquet").filter(pl.col("t").is_between(lo, hi))
    g = p.group_by("y").agg(pl.col("u_fluid").mean(), pl.col("momentum").sum(),
                            pl.col("density").sum()).sort("y")
    from rustdrops.observers import PHI0

    dens = g["density"].to_numpy()  # sum_i sum_x phi_i; momentum: phi0 sum_i v_ix sum_x phi_i
    ud = np.where(dens > 1e-9, g["momentum"].to_numpy() / (PHI0 * np.maximum(dens, 1e-300)),
                  np.nan)
    return g["y"].to_numpy(), g["u_fluid"].to_numpy(), ud


def plug_width(y: np.ndarray, u: np.ndarray, frac: float = 0.1, smooth: int = 9) -> float:
    """Width of the central band where |du/dy| < frac max |du/dy| (the band containing the
    channel's middle), in lattice units."""
    k = np.ones(smooth) / smooth
    du = np.abs(np.convolve(np.gradient(u, y), k, mode="same"))
    edge = smooth // 2
    inner = du[edge:len(du) - edge]
    thr = frac * inner.max()
    mid = int(np.argmin(np.abs(y - 0.5 * (y[0] + y[-1]))))
    lo = mid
    while lo > edge and du[lo - 1] < thr:
        lo -= 1
    hi = mid
    while hi < len(du) - edge - 1 and du[hi + 1] < thr:
        hi += 1
    return float(y[hi] - y[lo]) if du[mid] < thr else 0.0


def profiles(pts: pl.DataFrame, pe_pick: dict[str, list[float]]) -> pl.DataFrame:
    import rustdrops

    rows = []
    for r in pts.iter_rows(named=True):
        if not r["control"] or r["Pe"] not in pe_pick.get(r["family"], []):
            continue
        cfg = rustdrops.Config.load(Path(r["path"]) / "config.toml")
        T = r["t_sim"]
        y, uf, ud = _window_profiles(Path(r["path"]), T / 2, T)
        _, cf, cd = _window_profiles(Path(r["control"]), T / 2, T)
        v0 = float(pl.read_parquet(Path(r["path"]) / "observables.parquet",
                                   columns=["V_unit"])["V_unit"][0]) * r["Pe"]
        rows.append(dict(family=r["family"], seed=r["seed"], d=r["d"], Pe=r["Pe"],
                         Pe_d=r["Pe_d"], L=cfg.L, sigma_w=r["sigma_w"], y=y,
                         u_fluid=(uf - cf) / v0, u_droplets=(ud - cd) / v0))
    # the seeds' mean profile per (family, Pe), and its plug width
    groups: dict[tuple[str, float], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["family"], row["Pe"]), []).append(row)
    out = []
    for (fam, pe), rs in sorted(groups.items()):
        y = rs[0]["y"]
        duf = np.mean([r["u_fluid"] for r in rs], axis=0)
        dud = np.nanmean([r["u_droplets"] for r in rs], axis=0)
        widths = [plug_width(y, r["u_fluid"]) for r in rs]
        w = plug_width(y, duf)
        L = rs[0]["L"]
        out.append(dict(family=fam, seeds=len(rs), d=rs[0]["d"], Pe=pe, Pe_d=rs[0]["Pe_d"],
                        L=L, plug_width=w, plug_width_rel=w / L,
                        plug_width_rel_seeds=", ".join(f"{x / L:.2f}" for x in widths),
                        newtonian_rel=plug_width(y, y * (L - y)) / L,
                        sigma_at_plug_edge_rel=w / L,
                        u_fluid_centre=float(duf[len(y) // 2]), y=y.tolist(),
                        u_fluid=duf.tolist(), u_droplets=dud.tolist()))
    return pl.DataFrame(out)


def plot_profiles(prof: pl.DataFrame, path: Path) -> None:
    import matplotlib.pyplot as plt

    fams = sorted(set(prof["family"]))
    nc = min(3, len(fams))
    nr = -(-len(fams) // nc)
    fig, axes = plt.subplots(nr, nc, figsize=(5 * nc, 4 * nr), squeeze=False)
    for ax in axes.flat[len(fams):]:
        ax.set_visible(False)
    for ax, fam in zip(axes.flat, fams, strict=False):
        sub = prof.filter(pl.col("family") == fam).sort("Pe")
        for k, r in enumerate(sub.iter_rows(named=True)):
            col = f"C{k}"
            y = np.array(r["y"])
            ax.plot(y, r["u_fluid"], color=col,
                    label=f"Pe d = {r['Pe_d']:g} ({r['seeds']} seed(s)), "
                    f"w/L = {r['plug_width_rel']:.2f}")
            ax.plot(y, r["u_droplets"], "--", color=col)
        yy = np.linspace(0, sub["L"][0], 100)
        ax.plot(yy, 4 * yy * (sub["L"][0] - yy) / sub["L"][0] ** 2, ":", color="gray",
                label="empty channel")
        ax.set(title=fam, xlabel="y", ylabel="drive-driven u_x / (Pe V)")
        ax.legend(fontsize=7)
    fig.suptitle("solid: fluid, dashed: droplets (point minus its Pe = 0 control)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _running(t: np.ndarray, v: np.ndarray, span: float) -> np.ndarray:
    n = max(1, int(round(span / (t[1] - t[0])))) if len(t) > 1 else 1
    return np.convolve(v, np.ones(n) / n, mode="same")


def plot_stick_slip(pts: pl.DataFrame, path: Path) -> list[dict]:
    import matplotlib.pyplot as plt
    import rustdrops

    picks = []
    for _fam, g in pts.filter(pl.col("control") != "").group_by("family", maintain_order=True):
        picks.append(g.sort(["Pe", "seed"]).row(0, named=True))
    fig, axes = plt.subplots(len(picks), 3, figsize=(14, 3.2 * len(picks)), squeeze=False)
    out = []
    for ax, r in zip(axes, picks, strict=True):
        run, ctrl = Path(r["path"]), Path(r["control"])
        cfg = rustdrops.Config.load(run / "config.toml")
        T = r["t_sim"]
        a = pl.read_parquet(run / "timeseries.parquet", columns=["t", "V_par"])
        c = pl.read_parquet(ctrl / "timeseries.parquet", columns=["t", "V_par"]).filter(
            pl.col("t") <= T)
        t = a["t"].to_numpy()
        va, vc = a["V_par"].to_numpy(), c["V_par"].to_numpy()[:len(t)]
        ax[0].plot(t, _running(t, va, 2000) / r["Pe"], lw=0.8, label="point")
        ax[0].plot(t, _running(t, vc, 2000) / r["Pe"], lw=0.8, label="control (Pe = 0)")
        ax[0].plot(t, _running(t, va - vc, 2000) / r["Pe"], lw=0.8, label="difference")
        ax[0].axvline(T / 2, color="gray", lw=0.5)
        ax[0].set(title=f"{r['family']} s{r['seed']}, Pe d = {r['Pe_d']:g}",
                  xlabel="t", ylabel="V_par / Pe (2000-unit running mean)")
        ax[0].legend(fontsize=7)
        tr = pl.read_parquet(run / "trajectory.parquet", columns=["t", "droplet", "x", "y"])
        tr = tr.filter(~pl.col("droplet").is_in(list(cfg.frozen or ())))
        first = tr.filter(pl.col("t") == tr.filter(pl.col("t") >= T / 2)["t"].min())
        k = first.with_columns((pl.col("y") - cfg.L / 2).abs().alias("dy")).sort("dy")[
            "droplet"][0]
        one = tr.filter(pl.col("droplet") == k).sort("t")
        x = np.unwrap(one["x"].to_numpy(), period=cfg.Lx_)
        ax[1].plot(one["t"].to_numpy(), x - x[0], lw=0.8)
        ax[1].set(title=f"droplet {k} (nearest the centreline at t = T/2)", xlabel="t",
                  ylabel="x(t) - x(0), unwrapped")
        uo = pl.read_parquet(run / "overlap_potential.parquet")
        ax[2].plot(uo["x"].to_numpy(), uo["U_O"].to_numpy(), lw=0.8)
        ax[2].set(title="overlap potential U_O(x)", xlabel="x", ylabel="U_O")
        # how intermittent: the fraction of the window's 2000-unit means below 10 % of the mean
        m = t >= T / 2
        dv = _running(t, va - vc, 2000)[m]
        u = uo["U_O"].to_numpy()
        out.append(dict(family=r["family"], seed=r["seed"], Pe_d=r["Pe_d"],
                        droplet=int(k), slow_fraction=float(np.mean(dv < 0.1 * dv.mean()))
                        if dv.mean() > 0 else math.nan,
                        droplet_dx=float(x[-1] - x[0]),
                        U_O_contrast=float((u.max() - u.min()) / u.mean()),
                        gamma2=r["gamma2"], gamma2_h1=r["gamma2_h1"], gamma2_h2=r["gamma2_h2"]))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return out


def plot_lanes(summary: pl.DataFrame, path: Path) -> pl.DataFrame:
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    rows = []
    for fam, g in summary.group_by("family", maintain_order=True):
        g = g.sort("Pe_d")
        for ax, col in ((a1, "Psi_L"), (a2, "Psi_prime")):
            ax.errorbar(g["Pe_d"].to_numpy(), g[col].to_numpy(),
                        yerr=g[f"{col}_err"].fill_null(0.0).fill_nan(0.0).to_numpy(),
                        marker="o", label=str(fam[0] if isinstance(fam, tuple) else fam))
        rows += g.select("family", "Pe_d", "seeds", "Psi_L", "Psi_L_err", "Psi_prime",
                         "Psi_prime_err").to_dicts()
    dry = ROOT / "studies" / "phase_diagram" / "results.parquet"
    if dry.is_file():
        t = pl.read_parquet(dry).filter(pl.col("d") == 0.5).with_columns(
            (pl.col("Pe") * pl.col("d")).alias("Pe_d")).group_by("Pe_d").agg(
            pl.col("Psi_L").mean(), pl.col("Psi_prime").mean(), pl.len().alias("seeds")).sort(
            "Pe_d")
        for ax, col in ((a1, "Psi_L"), (a2, "Psi_prime")):
            ax.plot(t["Pe_d"].to_numpy(), t[col].to_numpy(), "k--", marker="x",
                    label="dry model (paper's), smooth, Phi = 0.67")
        rows += [dict(family="dry_smooth_phi0.67 (phase_diagram)", Pe_d=r["Pe_d"],
                      seeds=r["seeds"], Psi_L=r["Psi_L"], Psi_L_err=math.nan,
                      Psi_prime=r["Psi_prime"], Psi_prime_err=math.nan)
                 for r in t.iter_rows(named=True)]
    for ax, lab in ((a1, "Psi_L (lane order)"), (a2, "Psi' (neighbour persistence)")):
        ax.set(xscale="log", xlabel="Pe d", ylabel=lab)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return pl.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default=str(HERE / "results"))
    ap.add_argument("--figure-suffix", default="",
                    help="appended to the figures' names (e.g. _fixed for results/fixed)")
    a = ap.parse_args()
    sfx = a.figure_suffix
    import matplotlib

    matplotlib.use("Agg")
    res = Path(a.results)
    pts = pl.read_parquet(res / "points.parquet")
    summary = pl.read_parquet(res / "summary.parquet")
    FIG.mkdir(parents=True, exist_ok=True)
    # the paper's named points at d = 0.5 where run, else the family's Pe nearest to them
    pick: dict[str, list[float]] = {}
    for fam, g in pts.group_by("family"):
        have = sorted(set(g["Pe"].to_list()))
        pick[str(fam[0])] = sorted({min(have, key=lambda p, w=w: abs(math.log(p / w)))
                                    for w in (0.62, 3.14, 15.7)})
    prof = profiles(pts, pick)
    fmt = dict(tbl_rows=100, tbl_cols=20, tbl_width_chars=220, float_precision=4,
               tbl_formatting="MARKDOWN", tbl_hide_dataframe_shape=True,
               tbl_hide_column_data_types=True)
    with pl.Config(**fmt):
        if not prof.is_empty():
            prof.write_parquet(res / "profiles.parquet")
            plot_profiles(prof, FIG / f"yielding_profiles{sfx}.png")
            print("## plug width (item 3): |du/dy| < 10 % of its largest value; Newtonian: "
                  "newtonian_rel")
            print(prof.drop("y", "u_fluid", "u_droplets"))
        ss = plot_stick_slip(pts, FIG / f"yielding_stick_slip{sfx}.png")
        print("\n## stick-slip (item 4), the smallest drive of each family")
        print(pl.DataFrame(ss))
        lanes = plot_lanes(summary, FIG / f"yielding_lanes{sfx}.png")
        print("\n## lanes (item 5)")
        print(lanes)


if __name__ == "__main__":
    main()
