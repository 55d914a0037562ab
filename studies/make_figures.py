"""Figures and tables of docs/reproduction.md from the study sweeps. Rerun (after the sweeps):

    python3 studies/make_figures.py

Writes docs/figures/*.png, studies/phase_diagram/results.parquet (one row per point, the
observables), studies/phase_diagram/phase_boundaries.parquet, studies/rough_walls/results.parquet
and prints the numbers quoted in the document.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402
from rustdrops.phase import (  # noqa: E402
    phase_table,
    plot_pe_star,
    plot_phase_diagram,
    write_boundaries,
)
from rustdrops.sweep import load_results  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FIG = ROOT / "docs" / "figures"
MAIN = ROOT / "studies" / "phase_diagram"
WALLS = ROOT / "studies" / "rough_walls"
FSS = ROOT / "studies" / "fss"
SCALARS = ["d", "Pe", "seed", "dynamics", "area_constraint", "L", "t_relax", "t_sim", "t_eq",
           "n_droplets", "V_par", "V_par_std", "V", "gamma2", "gamma2_vx", "gamma2_stderr",
           "MSD_final", "dy_rms_final", "Psi_L", "Psi_6", "Psi_prime", "chi_final", "P_max",
           "U_O_rough", "axis_ratio"]


def results(runs: Path) -> pl.DataFrame:
    df = load_results(runs)
    return df.select([c for c in SCALARS if c in df.columns]).sort("d", "Pe")


def flow_weighted(run_dir: Path, L: int, t_eq: float) -> float:
    """<v_x>/v_max weighted by the steady droplet density profile (sum_i phi_i over x): what
    the Cahn-Hilliard identity predicts for V_par / Pe when all droplets have equal mass."""
    p = pl.read_parquet(run_dir / "profiles.parquet").filter(pl.col("t") >= t_eq)
    prof = p.group_by("y").agg(pl.col("density").mean()).sort("y")
    y = prof["y"].to_numpy()
    rho = prof["density"].to_numpy()
    return float(np.sum(rho * 4 * y * (L - y) / L**2) / np.sum(rho))


def gamma2_halves(run_dir: Path, t_eq: float) -> tuple[float, float, float]:
    """gamma2 of |v| over the two halves of the steady window (a run-length check), and the
    smallest instantaneous V_par(t)/Pe seen after t_eq (does the suspension ever stop?)."""
    from scipy.stats import kurtosis

    cfg = tomllib.loads((run_dir / "config.toml").read_text())
    V = cfg["M"] * cfg["eps"] / cfg["L"]
    t = pl.read_parquet(run_dir / "trajectory.parquet", columns=["t", "vx", "vy"])
    t = t.filter(pl.col("t") >= t_eq)
    mid = 0.5 * (t_eq + t["t"].max())
    out = []
    for part in (t.filter(pl.col("t") < mid), t.filter(pl.col("t") >= mid)):
        out.append(float(kurtosis(np.hypot(part["vx"], part["vy"]).to_numpy())))
    vpar_t = t.group_by("t").agg(pl.col("vx").mean())["vx"].to_numpy() / V / cfg["Pe"]
    return out[0], out[1], float(vpar_t.min())


def main() -> None:
    FIG.mkdir(parents=True, exist_ok=True)
    df = results(MAIN / "runs")
    pred = []
    for r in df.iter_rows(named=True):
        rd = MAIN / "runs" / f"d={r['d']!r}" / f"Pe={r['Pe']!r}" / f"seed={r['seed']}"
        pred.append(flow_weighted(rd, r["L"], r["t_eq"]))
    halves = [gamma2_halves(MAIN / "runs" / f"d={r['d']!r}" / f"Pe={r['Pe']!r}" /
                            f"seed={r['seed']}", r["t_eq"]) for r in df.iter_rows(named=True)]
    df = df.with_columns(pl.Series("gamma2_1st_half", [h[0] for h in halves]),
                         pl.Series("gamma2_2nd_half", [h[1] for h in halves]),
                         pl.Series("V_par_min_over_Pe", [h[2] for h in halves]))
    df = df.with_columns(pl.Series("V_par_pred_over_Pe", pred),
                         (pl.col("V_par") / pl.col("Pe")).alias("V_par_over_Pe"),
                         (pl.col("Pe") * pl.col("d")).alias("Pe_d"))
    df.write_parquet(MAIN / "results.parquet")
    runs_df = df
    # the curves show the mean over seeds at each (d, Pe)
    num = [c for c, t in df.schema.items() if t.is_numeric() and c not in ("d", "Pe", "seed")]
    df = df.group_by("d", "Pe").agg([pl.col(c).mean() for c in num]).sort("d", "Pe")
    ds = sorted(df["d"].unique().to_list())
    cmap = plt.get_cmap("viridis")
    colours = {d: cmap(i / max(len(ds) - 1, 1)) for i, d in enumerate(ds)}

    # --- V_par / Pe: no stuck regime
    fig, ax = plt.subplots(figsize=(4.6, 3.4), dpi=150)
    for d in ds:
        s = df.filter(pl.col("d") == d)
        ax.plot(s["Pe_d"], s["V_par_over_Pe"], "o-", ms=3, color=colours[d], label=f"d = {d:g}")
        ax.plot(s["Pe_d"], s["V_par_pred_over_Pe"], "x", ms=4, color=colours[d])
    ax.axhline(2 / 3, color="gray", ls="--", lw=0.8, label="2/3 (uniform density)")
    ax.axvline(0.39, color="tab:blue", ls=":", lw=0.8, label="paper: stuck below Pe d = 0.39")
    ax.set_xscale("log")
    ax.set_ylim(0, 1)
    ax.set_xlabel("Pe d")
    ax.set_ylabel(r"$\langle V_\parallel\rangle$ / Pe")
    ax.set_title("o: measured; x: density-weighted flow (CH identity)", fontsize=7)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(FIG / "vpar_over_pe.png")
    plt.close(fig)

    # --- gamma2 and the structural / relative-motion observables
    fig, axs = plt.subplots(2, 2, figsize=(7.2, 5.4), dpi=150, sharex=True)
    for ax, col, lab in zip(axs.flat, ["gamma2", "dy_rms_final", "Psi_L", "Psi_prime"],
                            [r"$\gamma_2$ of |v|", "transverse rms displacement (final)",
                             r"$\Psi_L$", r"$\Psi'$"], strict=True):
        for d in ds:
            s = df.filter(pl.col("d") == d)
            if col in s.columns:
                ax.plot(s["Pe_d"], s[col], "o-", ms=3, color=colours[d], label=f"d = {d:g}")
        ax.set_xscale("log")
        ax.set_ylabel(lab)
        ax.axvline(0.39, color="tab:blue", ls=":", lw=0.8)
        ax.axvline(3.55, color="tab:red", ls=":", lw=0.8)
    axs[0, 0].axhline(1.0, color="k", lw=0.6, ls="--")
    axs[0, 0].plot([9.44 * 0.1, 47.1 * 0.1], [6.1, 0.6], "*", color="tab:red", ms=9,
                   label="paper, d = 0.1")
    axs[0, 0].legend(fontsize=6, ncol=2)
    for ax in axs[1]:
        ax.set_xlabel("Pe d")
    fig.tight_layout()
    fig.savefig(FIG / "gamma2_and_structure.png")
    plt.close(fig)

    # --- P(y) at the paper's three d = 0.5 points
    fig, ax = plt.subplots(figsize=(4.2, 3.2), dpi=150)
    for pe, col in ((0.62, "tab:blue"), (3.14, "tab:orange"), (15.7, "tab:red")):
        f = MAIN / "runs" / "d=0.5" / f"Pe={pe!r}" / "seed=0" / "momentum_profile.parquet"
        if f.is_file():
            m = pl.read_parquet(f)
            ax.plot(m["y"] / 128, m["P"] / m["P"].max(), color=col, label=f"Pe = {pe}")
    yy = np.linspace(0, 1, 100)
    ax.plot(yy, 4 * yy * (1 - yy), "k--", lw=0.8, label="parabola")
    ax.set_xlabel("y / L")
    ax.set_ylabel("P(y) / max")
    ax.set_title("d = 0.5, L = 128 (paper Fig. 2f points)", fontsize=7)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(FIG / "momentum_profiles.png")
    plt.close(fig)

    # --- the phase diagram as the paper builds it, and with gamma2 only
    res = phase_table(MAIN / "runs")
    write_boundaries(res, MAIN / "phase_boundaries.parquet")
    plot_phase_diagram(res, FIG / "phase_diagram.png",
                       title="this model (CH), L = 128, 1-2 seeds per point: paper's thresholds")
    plot_pe_star(res, FIG / "pe_star.png")
    with pl.Config(tbl_rows=-1, tbl_cols=-1, tbl_width_chars=200):
        print(df.select("d", "Pe", "Pe_d", "V_par_over_Pe", "V_par_pred_over_Pe",
                        "V_par_min_over_Pe", "gamma2", "gamma2_1st_half", "gamma2_2nd_half",
                        "gamma2_vx", "Psi_L", "Psi_prime", "Psi_6", "dy_rms_final",
                        "chi_final", "P_max"))
    for name in ("yield", "string"):
        r = res[name]
        for b in r["boundaries"]:
            print(f"{name} d={b.d:g}: Pe*={b.Pe:.4g} +- {b.Pe_err:.2g}  Pe*d={b.Pe * b.d:.3g}")
        print(f"{name}: mean Pe*d = {r['Pe_d']}, power law (A, b) = {r['power_law']}")

    walls()
    fss(runs_df)


def fss(main_df: pl.DataFrame) -> None:
    """Psi'(Pe) at d = 0.5 for L = 64, 96 (studies/fss) and 128 (main study), and the fitted
    collapse Psi' = L^zeta f((Pe/Pe* - 1) L^nu). Neutral starting points (not the paper's)."""
    runs = FSS / "runs"
    if not runs.is_dir() or not list(runs.glob("**/observables.parquet")):
        return
    small = load_results(runs).select("L", "Pe", "Psi_prime")
    big = main_df.filter(pl.col("d") == 0.5).select("L", "Pe", "Psi_prime")
    data = (pl.concat([small, big], how="vertical_relaxed").drop_nulls()
            .group_by("L", "Pe").agg(pl.col("Psi_prime").mean()).sort("L", "Pe"))
    data.write_parquet(FSS / "results.parquet")
    if data["L"].n_unique() < 2:
        return
    from rustdrops.phase import fss_fit, fss_residual

    L, pe, psi = (data[c].cast(float).to_numpy() for c in ("L", "Pe", "Psi_prime"))
    best = None
    for nu0 in (-1.5, -0.5, 0.5, 1.5):
        f = fss_fit(L, pe, psi, x0=(1.0, nu0, 0.0), n_boot=30)
        print(f"FSS start nu0={nu0}: {f}")
        if best is None or f.residual < best.residual:
            best = f
    assert best is not None
    sets = [(Lv, pe[L == Lv], psi[L == Lv]) for Lv in np.unique(L)]
    r_flat = fss_residual((best.Pe_star, 0.0, 0.0), sets)  # no rescaling at all
    print(f"FSS best: {best}; residual without rescaling (nu = zeta = 0): {r_flat:.4g}")
    fig, axs = plt.subplots(1, 2, figsize=(7.0, 3.0), dpi=150)
    for Lv in np.unique(L):
        m = L == Lv
        axs[0].plot(pe[m], psi[m], "o-", ms=3, label=f"L = {Lv:g}")
        x = (pe[m] / best.Pe_star - 1) * Lv**best.nu
        axs[1].plot(x, psi[m] * Lv ** (-best.zeta), "o", ms=3, label=f"L = {Lv:g}")
    axs[0].set_xscale("log")
    axs[0].set_xlabel("Pe")
    axs[0].set_ylabel(r"$\Psi'$")
    axs[0].legend(fontsize=6)
    axs[1].set_xlabel(r"$(Pe/Pe^* - 1) L^{\nu}$")
    axs[1].set_ylabel(r"$\Psi' L^{-\zeta}$")
    axs[1].set_title(f"Pe* = {best.Pe_star:.3g}({best.Pe_star_err:.2g}), nu = {best.nu:.3g}"
                     f"({best.nu_err:.2g}), zeta = {best.zeta:.3g}({best.zeta_err:.2g})",
                     fontsize=6)
    fig.tight_layout()
    fig.savefig(FIG / "fss.png")
    plt.close(fig)


def walls() -> None:
    """Mobile droplets' V_par(t)/Pe with rough walls (runs: t_sim = 1e5; runs_long: 3e5)."""
    sets = [(name, sorted(f for n in names if (WALLS / n).is_dir()
                          for f in (WALLS / n).glob("**/trajectory.parquet")))
            for name, names in (("t_sim = 1e5", ("runs", "runs_control")),
                                ("t_sim = 3e5", ("runs_long",)))]
    sets = [(n, f) for n, f in sets if f]
    if not sets:
        return
    fig, axs = plt.subplots(1, len(sets), figsize=(5.0 * len(sets), 3.6), dpi=150,
                            squeeze=False)
    rows = []
    for ax, (name, files) in zip(axs[0], sets, strict=True):
        for f in files:
            rd = f.parent
            if (rd / "error.txt").is_file() or (rd / "parts").is_dir():
                continue  # failed or unfinished
            cfg = tomllib.loads((rd / "config.toml").read_text())
            frozen = set(cfg.get("frozen", []))
            V = cfg.get("M", 0.1) * cfg.get("eps", 0.05) / cfg["L"]
            t = pl.read_parquet(f, columns=["t", "droplet", "vx"])
            mob = t.filter(~pl.col("droplet").is_in(list(frozen)))
            ts = mob.group_by("t").agg(pl.col("vx").mean()).sort("t")
            # running mean over 2000 time units, so that the trend shows through the noise
            w = max(1, int(2000 / cfg["sample_every"]))
            v = ts["vx"].to_numpy() / V / cfg["Pe"]
            tt = ts["t"].to_numpy()
            vs = np.convolve(v, np.ones(w) / w, mode="valid")
            dyn = cfg["dynamics"]
            lab = (f"{'AC-' + cfg['area_constraint'][:3] if dyn == 'allen-cahn' else 'CH'}"
                   f" Pe={cfg['Pe']:g}{' walls' if frozen else ' no walls'}")
            ax.plot(tt[w - 1:], vs, lw=1, ls="-" if frozen else "--", label=lab)
            T = cfg["t_sim"]
            rows.append({"set": name, "dynamics": dyn, "area_constraint": cfg["area_constraint"],
                         "Pe": float(cfg["Pe"]), "Pe_d": float(cfg["Pe"]) * cfg["d"],
                         "walls": bool(frozen), "t_sim": float(T),
                         "Vpar_over_Pe_first_10pct": float(v[tt <= 0.1 * T].mean()),
                         "Vpar_over_Pe_2nd_half": float(v[tt >= 0.5 * T].mean()),
                         "Vpar_over_Pe_last_10pct": float(v[tt >= 0.9 * T].mean())})
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("t")
        ax.set_ylabel(r"mobile droplets' $V_\parallel$ / Pe (running mean)")
        ax.legend(fontsize=5, ncol=2)
        ax.set_title(f"extension: rough walls of frozen droplets (d = 0.5, L = 128), {name}",
                     fontsize=7)
    fig.tight_layout()
    fig.savefig(FIG / "rough_walls.png")
    plt.close(fig)
    tab = pl.DataFrame(rows).sort("set", "walls", "dynamics", "area_constraint", "Pe")
    tab.write_parquet(WALLS / "results.parquet")
    with pl.Config(tbl_cols=-1, tbl_width_chars=200, tbl_rows=-1):
        print(tab)


if __name__ == "__main__":
    main()
