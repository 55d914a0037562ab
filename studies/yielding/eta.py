"""The aged packings under a fluid 10x more viscous (docs/yielding.md, section 8.9): the three
aged d = 0.5 states at L = 128 (rough walls, Phi = 0.9; aged at eta = 680, at rest, so their
fluid is still whatever eta) driven with eta = 6800 (stokes10, stage 16) at Pe d = 0.2, 0.8,
1.6 (4e5) and 3.2 (2e5), and (stage 16b) at Pe d = 0.02, 0.05, 0.1 (4e5), beside their own
Pe = 0 control, against the drives at eta = 680 (stages 8-10, fss.py's L = 128 blocks: Pe d =
0.05-3.2).

At a given Pe the drive's speed is the same at both eta (the empty channel's centreline), the
wall stress 10x larger (sigma_w R / sigma = 0.1 Pe d at eta = 680, 1.0 Pe d at 6800); as
eta -> infinity the droplets' own flow (alpha / eta) vanishes and the model becomes the dry one,
which cannot stop (docs/reproduction.md, section 1). Two clocks: the flow time (the same
windows) and the viscous time t / eta (eta = 6800's window of 4e5 against eta = 680's first
4e4, blocks of 2.5e3 there).

* ``drives``: fss.py's analysis per (eta, placement, Pe d): mobility against the control,
  alpha, displacement in sites, nonlinear;
* ``thresholds``: Pe*d (alpha = 1; nonlinear = 1.1) per (eta, placement), and the wall stress
  at it, sigma_y R / sigma = (eta / 6800) Pe*d;
* ``same stress``: on the viscous clock, the two eta at the same wall stress (eta = 680 at
  Pe d = 0.2, 0.8 against eta = 6800 at 0.02, 0.08 ... where both were run): at u = 0 the Stokes
  equation holds no eta, so an arrested state at a given stress is the same at every eta; the
  creep towards it is what eta sets;
* ``long``: stages 16c and 16d (placement 0 at sigma_w = 0.02, 0.05, 0.1 sigma/R) and 16e
  (placement 1 at 0.05, 0.1; placement 2 at 0.16, 0.32) for 4e6 at eta = 6800 (blocks of
  2.5e5) against eta = 680's Pe d = 0.2, 0.8, 1.6 (sigma_w = 0.02, 0.08, 0.16) over 4e5
  (blocks of 2.5e4): the same t/eta,
  and the stresses that bracket eta = 680's thresholds (alpha = 1 between 0.02 and 0.19);
  finished points only; per (eta, placement) the wall stress where alpha falls through 1
  (fss.crossing, log-linear between the bracketing stresses), and over the placements;
* ``lanes``: each run's own Psi' and Psi_L over its second half (its observables), per (eta,
  Pe d), mean +- standard error over the placements.

    python studies/yielding/eta.py > /tmp/eta.md && \\
        mv /tmp/eta.md studies/yielding/results/fixed/eta.md  # (it reads the old one)
        # + results/fixed/eta.parquet (the blocks), eta_long.parquet (the long blocks at eta =
        #   6800), eta_long_points.parquet (one row per long point), docs/figures/yielding_eta.png
    rustdrops phase-diagram studies/yielding/results/fixed/eta_long_points.parquet \
        --yield-observable alpha --yield-threshold 1 --select eta=6800 --out /tmp/pd_eta
        # Pe*d there is sigma_y R / sigma (eta = 6800: sigma_w R / sigma = 1.0 Pe d)

Reads finished runs only (those with their observables.parquet). What the runs on this checkout
do not cover is taken from the tables written before (kept.py): the blocks from eta.parquet and
eta_long.parquet, and where even those are missing (placement 0's long runs, whose blocks were
not kept) the summary rows of the long table and the lanes table from eta.md, to its 4
decimals (``source`` says which).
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
from aging import finish
from analyse import markdown
from creep import BLOCK
from fss import runs_of
from kept import md_table, merge

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
PLACEMENTS = (0, 1, 2)
ETAS = (680.0, 6800.0)
CLOCKS = ("flow", "viscous")
FAM = "stage16_aged_stokes10_phi0.9"
PES = (0.04, 0.1, 0.2, 0.4, 1.6, 3.2, 6.4)  # Pe d = 0.02-3.2 (stage 8's 0.8 is stage 9's too)
LONG = {0: "stage16c_aged_stokes10_phi0.9", 1: "stage16e_aged_stokes10_phi0.9",
        2: "stage16e_aged_stokes10_phi0.9"}  # the 4e6 runs at eta = 6800, per placement
LONG_HEAD = "## the same t/eta"
LANES_HEAD = "## lanes"
BKEYS = ["eta", "placement", "Pe_d"]


def blocks680(runs: Path) -> pl.DataFrame:
    """fss.py's L = 128 blocks of placements 0-2 (eta = 680), empty without stages 8-12's runs."""
    b = fss.drive_blocks(runs)
    return b if b.is_empty() else b.filter(
        (pl.col("L") == 128) & pl.col("placement").is_in(PLACEMENTS))


def k_of(eta: float, clock: str) -> float:
    return eta / 6800.0 if clock == "viscous" else 1.0


def drive_blocks(runs: Path, clock: str) -> pl.DataFrame:
    rows = []
    for eta in ETAS:
        k = k_of(eta, clock)
        if eta == 680.0 and clock == "flow":
            continue  # fss.py's L = 128 blocks (stage 8's 0.8 continued by stage 9), below
        for s in PLACEMENTS:
            # eta = 680 on the viscous clock: the first 4e4 of stage 8's and 10's runs (all
            # from the aged state, each beside its own sweep's control)
            fams = [FAM] if eta == 6800.0 else ["stage8_aged_phi0.9", "stage10_bracket_phi0.9"]
            for fam in fams:
                # finished runs only: stage 16's placement 2 was stopped in its last two points
                by_pe = {pe: r for pe, r in runs_of(runs / fam / f"s{s}").items()
                         if (r / "observables.parquet").is_file()}
                rows += fss.point_blocks(by_pe, BLOCK * k, 0.5, PES, eta=eta, placement=s)
    rows = [{**r, "win": (fss.SHORT[3.2] if r["Pe_d"] >= 3.2 else fss.WINDOW)
             * r["block"] / BLOCK} for r in rows]
    cols = ["eta", "placement", "Pe", "Pe_d", "block", "win", "t_lo", "t_mid", "dV", "mob"]
    parts = [pl.DataFrame(rows).select(cols)] if rows else []
    b05 = blocks680(runs)
    if clock == "flow" and not b05.is_empty():
        parts.append(b05.filter(pl.col("Pe_d") >= 0.05).with_columns(
            eta=pl.lit(680.0), win=pl.lit(0.0)).select(cols))
    if not parts:
        return pl.DataFrame()
    b = pl.concat(parts)
    # fss.py's blocks are already cut to its windows (win = 0 marks them)
    return b.filter((pl.col("win") == 0.0)
                    | (pl.col("t_lo") + pl.col("block") <= pl.col("win") + 1.0)).sort(
        ["eta", "placement", "Pe_d", "t_lo"]).with_columns(clock=pl.lit(clock))


LCOLS = ["eta", "placement", "Pe", "Pe_d", "block", "t_lo", "t_mid", "dV", "mob"]


def long_blocks(runs: Path, kept: pl.DataFrame | None) -> pl.DataFrame:
    """The 4e6 runs at eta = 6800 (blocks of 2.5e5) per placement, finished points only, and
    the kept blocks of the (eta, placement, Pe d) not run on this checkout."""
    rows = []
    for s, fam in LONG.items():
        done = {pe: r for pe, r in runs_of(runs / fam / f"s{s}").items()
                if (r / "final_state.bin").is_file()}
        rows += fss.point_blocks(done, BLOCK * 10, 0.5, eta=6800.0, placement=s)
    new = pl.DataFrame(rows).select(LCOLS) if rows else pl.DataFrame()
    return merge(new, kept, BKEYS)


def long(b6800: pl.DataFrame, flow: pl.DataFrame, v_unit: dict, old: pl.DataFrame
         ) -> pl.DataFrame:
    """The long table: eta = 6800's 4e6 blocks against eta = 680's 4e5 (``flow``: the flow
    clock's blocks) at sigma_w = 0.02, 0.08, 0.16, per placement; ``old``: the long table of a
    previous eta.md, whose rows stand in for points without blocks here (placement 0 there)."""
    b680 = flow.filter((pl.col("eta") == 680.0) & pl.col("Pe_d").is_in([0.2, 0.8, 1.6]))
    parts = [x.select(LCOLS) for x in (b6800, b680) if not x.is_empty()]
    if not parts:
        return pl.DataFrame()
    # fss.summary's nonlinear needs Pe d = 0.2 on both sides: not run here
    s = fss.summary(pl.concat(parts), v_unit, key="eta").drop("nonlinear").with_columns(
        source=pl.lit("blocks"))
    if not old.is_empty() and "placement" not in old.columns:
        old = old.with_columns(placement=pl.lit(0))
    s = merge(s, old.with_columns(source=pl.lit("eta.md")) if not old.is_empty() else old,
              BKEYS)
    return s.with_columns(
        sigma_w=pl.col("Pe_d") * pl.col("eta") / 6800.0,
        t_end_visc=pl.col("t_end") * 680.0 / pl.col("eta")).sort(["eta", "Pe_d", "placement"])


def long_thresholds(lg: pl.DataFrame) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Per (eta, placement): the wall stress where alpha falls through 1 over the long windows;
    per eta: median and geometric mean +- standard error over the placements with a crossing."""
    per = []
    for (eta, s), g in lg.group_by(["eta", "placement"], maintain_order=True):
        sig, br = fss.crossing(g["sigma_w"].to_numpy(), g["alpha"].to_numpy())
        per.append(dict(eta=eta, placement=s, sigma_y=sig, bracket=br,
                        stresses=", ".join(f"{x:g}" for x in sorted(g["sigma_w"]))))
    per = pl.DataFrame(per).sort(["eta", "placement"])
    agg = []
    for (eta,), g in per.group_by(["eta"], maintain_order=True):
        x = np.log(g["sigma_y"].drop_nans().to_numpy())
        se = float(x.std(ddof=1) / np.sqrt(len(x))) if len(x) > 1 else math.nan
        m = float(np.exp(x.mean())) if len(x) else math.nan
        agg.append(dict(eta=eta, n=len(x), sigma_y=m, lo=m * math.exp(-se), hi=m * math.exp(se),
                        median=fss.censored_median(g["sigma_y"].to_numpy(),
                                                   g["bracket"].to_list())))
    per = per.with_columns(bracket=pl.col("bracket").str.replace_all("Pe*d", "sigma_w",
                                                                     literal=True))
    return per, pl.DataFrame(agg).sort("eta")


def long_points(lg: pl.DataFrame, runs: Path) -> pl.DataFrame:
    """One row per long point for ``rustdrops phase-diagram`` (seed = placement; V_drive: the
    drive-driven V_par of the last block, units of V; gamma2: the run's own, where it is here)."""
    g2 = []
    for s, fam in LONG.items():
        for pe, r in runs_of(runs / fam / f"s{s}").items():
            f = r / "observables.parquet"
            if pe and f.is_file():
                o = pl.read_parquet(f, columns=["gamma2", "Psi_prime", "Psi_L", "Q_rel"])
                g2.append(dict(eta=6800.0, placement=s, Pe_d=round(pe * 0.5, 4),
                               **o.row(0, named=True)))
    p = lg.with_columns(d=pl.lit(0.5), L=pl.lit(128), seed=pl.col("placement"),
                        Pe=pl.col("Pe_d") / 0.5, V_drive=pl.col("mob_last") * pl.col("Pe_d") / 0.5)
    if g2:
        return p.join(pl.DataFrame(g2), on=BKEYS, how="left")
    return p.with_columns(*[pl.lit(math.nan).alias(c) for c in
                            ("gamma2", "Psi_prime", "Psi_L", "Q_rel")])


def lanes(runs: Path) -> pl.DataFrame:
    rows = []
    for s in PLACEMENTS:
        srcs = [(6800.0, runs_of(runs / FAM / f"s{s}"))]
        srcs += [(680.0, runs_of(runs / f / f"s{s}")) for f in (
            "stage8_aged_phi0.9", "stage10_bracket_phi0.9")]
        for eta, by in srcs:
            for pe, r in by.items():
                f = r / "observables.parquet"
                if pe == 0.0 or pe not in PES or not f.is_file():
                    continue
                o = pl.read_parquet(f).row(0, named=True)
                rows.append(dict(eta=eta, placement=s, Pe_d=round(pe * 0.5, 4),
                                 Psi_prime=o["Psi_prime"], Psi_L=o["Psi_L"], Q_rel=o["Q_rel"]))
    if not rows:
        return pl.DataFrame()
    t = pl.DataFrame(rows)
    n = pl.len().alias("n")
    return t.group_by(["eta", "Pe_d"]).agg(
        n, *[pl.col(c).mean().alias(c) for c in ("Psi_prime", "Psi_L", "Q_rel")],
        *[(pl.col(c).std() / pl.len().sqrt()).alias(f"{c}_se") for c in ("Psi_prime", "Psi_L")]
    ).sort(["eta", "Pe_d"])


def plot(s: pl.DataFrame, lg: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 3, figsize=(15, 4), sharey=True)
    for i, clock in enumerate(CLOCKS):
        for (eta, p), g in s.filter(pl.col("clock") == clock).group_by(
                ["eta", "placement"], maintain_order=True):
            g = g.sort("Pe_d")
            ax[i].semilogx(g["sigma_w"], g["alpha"], marker="os^"[p], ls=["-", "--", ":"][p],
                           color="C0" if eta == 680.0 else "C3",
                           label=f"eta = {eta:g}" if p == 0 else None)
        ax[i].axhline(1.0, color="k", lw=0.6)
        ax[i].set(xlabel="wall stress sigma_w R / sigma = (eta / 6800) Pe d",
                  title=f"{clock} clock" + (": windows 4e5 eta/6800" if clock == "viscous"
                                            else ": windows 4e5 (2e5 at 3.2)"))
    for (eta, p), g in lg.group_by(["eta", "placement"], maintain_order=True):
        g = g.sort("sigma_w")
        ax[2].semilogx(g["sigma_w"], g["alpha"], marker="os^"[p], ls=["-", "--", ":"][p],
                       color="C0" if eta == 680.0 else "C3",
                       label=f"placement {p}" if eta == 6800.0 else None)
    ax[2].axhline(1.0, color="k", lw=0.6)
    ax[2].set(xlabel="wall stress sigma_w R / sigma",
              title="the same t/eta: 4e6 at eta = 6800 (red), 4e5 at 680 (blue)")
    ax[0].set_ylabel("alpha (mob ~ t^-alpha, second half); > 1: creeps to rest")
    finish(fig, ax, "aged packings (d = 0.5, Phi = 0.9, L = 128) driven at eta = 680 and 6800",
           path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    ap.add_argument("--kept", default=str(HERE / "results" / "fixed"),
                    help="the tables written before (eta.parquet, eta_long.parquet, eta.md), "
                    "for what the runs here do not cover")
    a = ap.parse_args()
    runs = Path(a.runs)
    out = Path(a.out)
    kdir = Path(a.kept)
    # read before anything is written (--kept may be --out)
    kb = pl.read_parquet(kdir / "eta.parquet") if (kdir / "eta.parquet").is_file() else None
    klb = (pl.read_parquet(kdir / "eta_long.parquet") if (kdir / "eta_long.parquet").is_file()
           else None)
    klong = md_table(kdir / "eta.md", LONG_HEAD)
    klanes = md_table(kdir / "eta.md", LANES_HEAD)
    v = fss.v_units(runs)[128]
    v_unit = {eta: v for eta in ETAS}
    bs, ss, pers, aggs = [], [], [], []
    for clock in CLOCKS:
        b = drive_blocks(runs, clock)
        if kb is not None:
            b = merge(b, kb.filter(pl.col("clock") == clock), BKEYS).sort(
                ["eta", "placement", "Pe_d", "t_lo"])
        if b.is_empty():
            continue
        s = fss.summary(b, v_unit, key="eta").with_columns(
            clock=pl.lit(clock), sigma_w=pl.col("Pe_d") * pl.col("eta") / 6800.0)
        per, agg = fss.thresholds(s, None, key="eta")
        bs.append(b)
        ss.append(s)
        pers.append(per.with_columns(clock=pl.lit(clock), sigma_y_R_over_sigma=pl.col(
            "Pe_star_d") * pl.col("eta") / 6800.0))
        # sigma_w R / sigma = (eta / 6800) Pe d: fss.py's 0.1 Pe d holds at eta = 680 only
        aggs.append(agg.with_columns(clock=pl.lit(clock),
                                     sigma_y=pl.col("Pe_star_d") * pl.col("eta") / 6800.0))
    if not ss:
        print(f"no stage 16 runs under {runs}")
        return
    out.mkdir(parents=True, exist_ok=True)
    b, s, per, agg = (pl.concat(x) for x in (bs, ss, pers, aggs))
    b.write_parquet(out / "eta.parquet")
    lb = long_blocks(runs, klb)
    lg = long(lb, b.filter(pl.col("clock") == "flow"), v_unit, klong)
    if not lb.is_empty():
        lb.write_parquet(out / "eta_long.parquet")
    if not lg.is_empty():
        long_points(lg, runs).write_parquet(out / "eta_long_points.parquet")
    plot(s, lg, DOCS / "yielding_eta.png")
    ln = lanes(runs)
    if ln.is_empty() and not klanes.is_empty():
        ln = klanes.with_columns(pl.col("n").cast(pl.Int64), source=pl.lit("eta.md"))
    with markdown():
        for clock in CLOCKS:
            print(f"# on the {clock} clock: blocks of {BLOCK:.1e} k, windows 4e5 k (2e5 k at "
                  "Pe d = 3.2), k = " + ("eta / 6800" if clock == "viscous" else "1"))
            print("\n## driven from rest (sigma_w: the wall stress in units of sigma / R)")
            print(s.filter(pl.col("clock") == clock).drop("clock"))
            print("\n## the threshold per placement (alpha = 1; nonlinear = 1.1), and the wall "
                  "stress there, sigma_y R / sigma = (eta / 6800) Pe*d")
            print(per.filter(pl.col("clock") == clock).drop("clock"))
            print("\n## per eta: geometric mean of the crossings, +- one standard error (lo, hi), "
                  "sigma_y = (eta / 6800) Pe*d sigma/R; median")
            print(agg.filter(pl.col("clock") == clock).drop("clock"))
            print()
        v = s.filter(pl.col("clock") == "viscous")
        cols = ["placement", "sigma_w", "t_end", "mob_first", "mob_last", "alpha", "dx_sites"]
        same = v.filter(pl.col("eta") == 680.0).select(cols).join(
            v.filter(pl.col("eta") == 6800.0).select(cols), on=["placement", "sigma_w"],
            suffix="_6800")
        if not same.is_empty():
            print("## the same wall stress on the viscous clock: eta = 680 (left) against eta = "
                  "6800 (_6800)")
            print(same.sort(["sigma_w", "placement"]))
            print()
        if not lg.is_empty():
            print(LONG_HEAD + ", eta = 680's whole window: eta = 6800 over 4e6 (stages 16c, 16d "
                  "on placement 0, 16e on 1 and 2; blocks of 2.5e5) against eta = 680 over 4e5 "
                  "(blocks of 2.5e4); t_end_visc = t_end x 680 / eta; source: blocks (the runs "
                  "here, or the kept eta.parquet, eta_long.parquet), or eta.md (its summary rows, "
                  "4 decimals)")
            print(lg)
            lper, lagg = long_thresholds(lg)
            print("\n## over those windows: the wall stress sigma_y R / sigma where alpha falls "
                  "through 1, per placement")
            print(lper)
            print("\n## per eta: geometric mean of the crossings, +- one standard error (lo, hi); "
                  "median over all placements (those without a crossing on their side)")
            print(lagg)
            print()
        if not ln.is_empty():
            print(LANES_HEAD + ": each run's Psi', Psi_L and Q/Q0 over its second half, mean "
                  "and standard error over the placements")
            print(ln)


if __name__ == "__main__":
    main()
