"""The yield stress against the deformability d with the aged protocol (docs/yielding.md,
section 8.8): rough walls, Phi = 0.9, stokes (eta = 680), L = 128, placements 0-2, at d = 0.1
and 2 (stages 14, 15) beside d = 0.5 (sections 8.5-8.6: the same placements).

The clock. alpha = eps / d and kappa = alpha xi^2 / 2, so F / alpha depends on d only through
the overlap's weight d; the drive's speed Pe M eps / L over M alpha is Pe d / L; and the
droplets' flow is alpha / eta times a d-free solve. On the interface clock M alpha t the model
therefore depends on the drive only through Pe d, and on d only through the overlap
(``tests/test_stokes_coupling.py::test_the_interface_clock_maps_one_deformability_onto_another``:
step for step without an overlap). Stages 14, 15 run every time of the d = 0.5 protocol
(relaxation 5e5, age 4.5e6 after placing, windows 4e5 and 2e5, blocks, sampling) x k = d / 0.5,
so Pe*d comparing d at the same Pe d and the same M alpha t measures the overlap's effect
alone. The paper's Pe* ~ 1/d is Pe*d independent of d.

* ``rest``: each aged state's last 5e5 k at Pe = 0, V_par in units of V = M eps / L and on the
  d = 0.5 clock (V_par / k: the same creep on the interface clock reads k times faster in
  lattice time); at rest if |V_par / k| < 2.5e-3 (fss.py's rule);
* ``drives``: fss.py's analysis (creep.py's blocks, here of 2.5e4 k; the window 4e5 k, 2e5 k
  at Pe d >= 3.2) per (d, placement, Pe d): the drive-driven mobility against its control
  from the same state, ``alpha`` (the local creep exponent over the window's second half),
  the displacement in sites and ``nonlinear`` (its departure from proportionality against Pe d
  = 0.2); mobility, alpha, sites and nonlinear do not change under the clock;
* ``thresholds``: Pe*d per (d, placement) where alpha falls through 1 and where nonlinear rises
  through 1.1, over the drives Pe d = 0.2, 0.8, 1.6, 3.2 that every d has (the named points at
  d = 0.1 are left out of the crossing, so the bracket is the same at every d), the per-d
  median and geometric mean, sigma_y = 0.1 Pe*d sigma/R (the same factor at every d:
  sigma_w R / sigma = 6 eta M R Pe d / (L^2 xi)), and per placement the ratio to d = 0.5's;
* ``named``: the paper's d = 0.1 points (Pe = 9.44, 47.1; its stick-slip and flowing
  examples) from the aged d = 0.1 states: the run's own gamma2 (second half), Psi', Psi_L, Q/Q0,
  the plug (plug.py's fold against the control over the same window) and the intermittency of
  the advance (stickslip.py's, blocks of 1e4 k and 2e3 k).

    python studies/yielding/dscale.py > studies/yielding/results/fixed/dscale.md
        # + results/fixed/dscale.parquet, dscale_points.parquet, docs/figures/yielding_d.png
    rustdrops phase-diagram studies/yielding/results/fixed/dscale_points.parquet \\
        --yield-observable alpha --yield-threshold 1 --select at_rest=true --out /tmp/pd_d

Reads finished runs and the parts/ of runs still going.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import fss
import matplotlib.pyplot as plt
import plug
import polars as pl
import rustdrops
import stickslip
from aging import finish
from analyse import markdown
from creep import BLOCK, blocks, velocity
from fss import runs_of

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
DS = (0.1, 0.5, 2.0)
NEW_DS = (0.1, 2.0)  # stages 14, 15; d = 0.5 is sections 8.5-8.6's
PLACEMENTS = (0, 1, 2)
COMMON = (0.2, 0.8, 1.6, 3.2)  # Pe d run at every d: the crossings use these only
NAMED = (9.44, 47.1)  # the paper's d = 0.1 points


def k_of(d: float) -> float:
    return d / 0.5


def window(ped: float) -> float:
    """The d = 0.5 window of a drive (fss.py's: 2e5 at Pe d >= 3.2)."""
    return fss.SHORT[3.2] if ped >= 3.2 else fss.WINDOW


def rest(runs: Path) -> pl.DataFrame:
    rows = []
    for d in NEW_DS:
        k = k_of(d)
        for s in PLACEMENTS:
            r = runs_of(runs / "stage14_age_phi0.9" / f"d{d}" / f"s{s}").get(0.0)
            if r is None:
                continue
            try:
                t, v = velocity(r)
            except ValueError:
                continue
            cfg = rustdrops.Config.load(r / "config.toml")
            late = t >= t[-1] - fss.REST * k
            vl = float(v[late].mean())
            rows.append(dict(d=d, placement=s, age_end=(cfg.t_relax + float(t[-1])) / k,
                             V_last=vl, V_last_d05_clock=vl / k))
    r05 = fss.rest(runs).filter((pl.col("L") == 128) & pl.col("placement").is_in(PLACEMENTS))
    rows += [dict(d=0.5, placement=r["placement"], age_end=r["age_end"], V_last=r["V_last_5e5"],
                  V_last_d05_clock=r["V_last_5e5"]) for r in r05.iter_rows(named=True)]
    return pl.DataFrame(rows).with_columns(
        at_rest=pl.col("V_last_d05_clock").abs() < fss.STUCK).sort(["d", "placement"])


def drive_blocks(runs: Path) -> pl.DataFrame:
    rows = []
    for d in NEW_DS:
        k = k_of(d)
        for s in PLACEMENTS:
            by_pe = runs_of(runs / "stage15_aged_phi0.9" / f"d{d}" / f"s{s}")
            if 0.0 not in by_pe:
                continue
            for pe, r in by_pe.items():
                if pe == 0.0:
                    continue
                try:
                    b = blocks(r, by_pe[0.0], 0.0, BLOCK * k)
                except (ValueError, FileNotFoundError):
                    continue  # no samples yet
                ped = round(pe * d, 4)
                rows += [dict(d=d, placement=s, Pe=pe, Pe_d=ped, block=BLOCK * k,
                              win=window(ped) * k, **x) for x in b]
    b05 = fss.drive_blocks(runs).filter((pl.col("L") == 128)
                                        & pl.col("placement").is_in(PLACEMENTS))
    b05 = b05.drop("L").with_columns(d=pl.lit(0.5), win=pl.col("Pe_d").map_elements(
        window, return_dtype=pl.Float64))
    b = pl.concat([pl.DataFrame(rows), b05.select(pl.DataFrame(rows).columns)]) if rows else \
        b05.select(["d", "placement", "Pe", "Pe_d", "block", "win", "t_lo", "t_mid", "dV",
                    "mob"])
    return b.filter(pl.col("t_lo") + pl.col("block") <= pl.col("win") + 1.0).sort(
        ["d", "placement", "Pe_d", "t_lo"])


def named(runs: Path, pe_star_d: dict) -> tuple[pl.DataFrame, pl.DataFrame, pl.DataFrame]:
    """The paper's d = 0.1 points: their observables, plug shapes (and profiles), and the
    intermittency of the advance."""
    obs, shapes, profs, inter = [], [], [], []
    k = k_of(0.1)
    for s in PLACEMENTS:
        by = runs_of(runs / "stage15_aged_phi0.9" / "d0.1" / f"s{s}")
        for pe in NAMED:
            if pe not in by or 0.0 not in by or not (by[pe] / "observables.parquet").is_file():
                continue
            o = pl.read_parquet(by[pe] / "observables.parquet").row(0, named=True)
            c = pl.read_parquet(by[0.0] / "observables.parquet").row(0, named=True) if (
                by[0.0] / "observables.parquet").is_file() else {}
            obs.append(dict(placement=s, Pe=pe, Pe_d=round(pe * 0.1, 4), t_sim=o["t_sim"],
                            V_par=o["V_par"], gamma2=o["gamma2"],
                            gamma2_control=c.get("gamma2", math.nan),
                            Psi_prime=o["Psi_prime"], Psi_L=o["Psi_L"], Q_rel=o["Q_rel"]))
            r, p = plug.fold(by[pe], by[0.0], pe_star_d.get(s, math.nan), placement=s, Pe=pe)
            shapes += r
            profs += p
            t, x, cfg = stickslip.positions(by[pe])
            for block in stickslip.AGED_BLOCKS:
                inter.append(dict(placement=s, Pe=pe, block=block * k, **{
                    key: v for key, v in stickslip.intermittency(
                        stickslip.advance(t, x, block * k), cfg.M * cfg.eps / cfg.L, pe,
                        block * k).items() if key != "block"}))
    return pl.DataFrame(obs), pl.DataFrame(shapes), pl.DataFrame(inter)


def plot(s: pl.DataFrame, per: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    col = {0.1: "C0", 0.5: "C1", 2.0: "C2"}
    for (d, p), g in s.group_by(["d", "placement"], maintain_order=True):
        g = g.filter(pl.col("Pe_d").is_in(COMMON)).sort("Pe_d")
        ax[0].semilogx(g["Pe_d"], g["alpha"], marker="os^"[p], ls=["-", "--", ":"][p],
                       color=col[d], label=f"d = {d:g}" if p == 0 else None)
    ax[0].axhline(1.0, color="k", lw=0.6)
    ax[0].set(xlabel="Pe d (sigma_w R / sigma = 0.1 Pe d)",
              ylabel="alpha (mob ~ t^-alpha, second half)",
              title="windows 4e5 d/0.5 (2e5 d/0.5 at Pe d = 3.2); > 1: creeps to rest")
    for (d, p), g in per.group_by(["d", "placement"], maintain_order=True):
        for key, fill in (("Pe_star_d", "full"), ("Pe_star_d_nonlinear", "none")):
            ax[1].loglog([d * (1 + 0.06 * (p - 1))], g[key], marker="os^"[p], color=col[d],
                         fillstyle=fill, ls="none",
                         label=(f"placement {p}" + (", displacement" if fill == "none" else ""))
                         if d == 0.5 else None)
    ax[1].axhline(0.39, color="gray", ls=":", label="paper's Pe*d = 0.39 (every d)")
    ax[1].set(xlabel="d", ylabel="Pe* d (full: alpha = 1; open: nonlinear = 1.1)",
              xticks=list(DS), xticklabels=[f"{d:g}" for d in DS],
              title="threshold per placement; constant = the paper's Pe* ~ 1/d")
    finish(fig, ax, "the aged protocol against d: rough walls, Phi = 0.9, stokes, L = 128, "
           "times x d/0.5", path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    a = ap.parse_args()
    runs = Path(a.runs)
    b = drive_blocks(runs)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    b.write_parquet(out / "dscale.parquet")
    v_unit = {d: fss.v_units(runs)[128] for d in DS}
    s = fss.summary(b, v_unit, key="d")
    rs = rest(runs)
    per, agg = fss.thresholds(s.filter(pl.col("Pe_d").is_in(COMMON)), rs, key="d")
    ref = {r["placement"]: r for r in per.filter(pl.col("d") == 0.5).iter_rows(named=True)}
    per = per.with_columns(
        ratio_to_d05=pl.struct("placement", "Pe_star_d").map_elements(
            lambda r: r["Pe_star_d"] / ref[r["placement"]]["Pe_star_d"]
            if r["placement"] in ref else math.nan, return_dtype=pl.Float64),
        ratio_to_d05_nonlinear=pl.struct("placement", "Pe_star_d_nonlinear").map_elements(
            lambda r: r["Pe_star_d_nonlinear"] / ref[r["placement"]]["Pe_star_d_nonlinear"]
            if r["placement"] in ref else math.nan, return_dtype=pl.Float64))
    plot(s, per, DOCS / "yielding_d.png")
    pts = s.join(rs.select("d", "placement", "at_rest"), on=["d", "placement"], how="left")
    pts.with_columns(L=pl.lit(128), Pe=pl.col("Pe_d") / pl.col("d"), seed=pl.col("placement"),
                     V_drive=pl.col("mob_last") * pl.col("Pe_d") / pl.col("d"),
                     gamma2=pl.lit(math.nan)).write_parquet(out / "dscale_points.parquet")
    obs, shapes, inter = named(runs, {r["placement"]: r["Pe_star_d"] for r in
                                      per.filter(pl.col("d") == 0.1).iter_rows(named=True)})
    with markdown():
        print("## the aged states at rest: the last 5e5 d/0.5 at Pe = 0 (V_par in units of V, "
              f"and / (d/0.5): on the d = 0.5 clock; at_rest: |that| < {fss.STUCK:g}); age_end "
              "on the d = 0.5 clock")
        print(rs)
        print(f"\n## driven from rest (blocks of {BLOCK:.1e} d/0.5; windows 4e5 d/0.5, 2e5 d/0.5 "
              "at Pe d >= 3.2)")
        print(s)
        print("\n## the threshold per placement (alpha = 1; nonlinear = 1.1; over Pe d = "
              + ", ".join(f"{x:g}" for x in COMMON) + "), and its ratio to d = 0.5's")
        print(per)
        print("\n## per d: geometric mean of the crossings over the placements at rest, +- one "
              "standard error (lo, hi), sigma_y = 0.1 Pe*d sigma/R; median: over all placements "
              "at rest, those without a crossing on their side")
        print(agg)
        if not obs.is_empty():
            print("\n## the paper's d = 0.1 points from the aged d = 0.1 states: the run's own "
                  "observables over its second half (gamma2_control: its Pe = 0 control's)")
            print(obs)
        if not shapes.is_empty():
            print(f"\n## their plug (plug.py): drive-driven u_x(s) / (Pe V); y_plug where u has "
                  f"lost {plug.PLUG_LOSS:.0%} of the centre-to-wall drop")
            print(shapes.sort(["profile", "Pe", "placement"]))
        if not inter.is_empty():
            print("\n## their advance (stickslip.py): blocks of 1e4 d/0.5 and 2e3 d/0.5, the "
                  "second half")
            print(inter.sort(["block", "Pe", "placement"], descending=[True, False, False]))


if __name__ == "__main__":
    main()
