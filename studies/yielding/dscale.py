"""The yield stress against the deformability d with the aged protocol (docs/yielding.md,
section 8.8): rough walls, Phi = 0.9, stokes (eta = 680), L = 128, placements 0-2, at d = 0.1
and 2 beside d = 0.5 (sections 8.5-8.6: the same placements).

Two clocks. alpha = eps / d and kappa = alpha xi^2 / 2, so F / alpha depends on d only through
the overlap's weight d; the drive's speed Pe M eps / L over M alpha is Pe d / L; and the
droplets' flow is alpha / eta times a d-free solve. On the interface clock M alpha t the model
therefore depends on the drive only through Pe d, and on d only through the overlap
(``tests/test_stokes_coupling.py::test_the_interface_clock_maps_one_deformability_onto_another``:
step for step without an overlap). The overlap's own clock is M eps t, the lattice time at every
d. A time of the d = 0.5 protocol is k times as long on the interface clock, k = d / 0.5, and
the same on the lattice clock (k = 1). Which clock the packing's aging and creep follow is
measured here, so every table is on both (``clock``), over the same runs:

* d = 2: stages 14, 15: aged 1.8e7 after placing (4.5e6 x 4) and driven over 1.6e6 and 8e5
  (Pe d = 3.2), which hold d = 0.5's windows on both clocks (4e5 lattice, 1.6e6 interface);
* d = 0.1: stage 14's 9e5 (4.5e6 x 0.2) left the packing creeping at 0.03-0.12 V, so stages 14c,
  15c age it on to 4.5e6 in lattice time and drive it over 4e5 and 2e5, which hold both clocks'
  windows (8e4 and 4e4 interface); stage 15, driven from the 9e5 state over 8e4, is shown apart
  (``young``);
* d = 0.5: fss.py's L = 128 blocks (both clocks are the same there).

Per clock:

* ``rest``: each aged state's last 5e5 k at Pe = 0, V_par in units of V k (the velocity unit
  of the clock) and at rest if |V_par| < 2.5e-3 in those units (fss.py's rule; on the lattice
  clock the paper's own units of V);
* ``drives``: fss.py's analysis (creep.py's blocks of 2.5e4 k; the window 4e5 k, 2e5 k at
  Pe d >= 3.2) per (d, placement, Pe d): the drive-driven mobility against its control from the
  same state, ``alpha`` (the local creep exponent over the window's second half), the
  displacement in sites and ``nonlinear`` (its departure from proportionality against Pe d =
  0.2);
* ``thresholds``: Pe*d per (d, placement) where alpha falls through 1 and where nonlinear rises
  through 1.1, over the drives Pe d = 0.2, 0.8, 1.6, 3.2 that every d has (the named points are
  left out of the crossing: the same bracket at every d), the per-d median and geometric mean,
  sigma_y = 0.1 Pe*d sigma/R (the same factor at every d: sigma_w R / sigma = 6 eta M R Pe d /
  (L^2 xi)), and per placement the ratio to d = 0.5's;
* ``named``: the paper's d = 0.1 points (Pe = 9.44, 47.1: its stick-slip and flowing examples)
  from the aged d = 0.1 states: the run's own gamma2 (second half), Psi', Psi_L, Q/Q0, the plug
  (plug.py's fold against the control over the same window) and the intermittency of the
  advance (stickslip.py's blocks of 1e4 and 2e3).

    python studies/yielding/dscale.py > /tmp/dscale.md && \\
        mv /tmp/dscale.md studies/yielding/results/fixed/dscale.md  # (it reads the old one)
        # + results/fixed/dscale.parquet, dscale_points.parquet, docs/figures/yielding_d.png
    rustdrops phase-diagram studies/yielding/results/fixed/dscale_points.parquet \\
        --yield-observable alpha --yield-threshold 1 --select clock=lattice \\
        --select at_rest=true --out /tmp/pd_d

Reads finished runs and the parts/ of runs still going. What the runs on this checkout do not
cover is taken from the tables written before (kept.py): the blocks from dscale.parquet, and the
aged states, the young state and the named points' tables from dscale.md (to its 4 decimals),
so that a placement added on a fresh checkout joins the earlier ones.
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
import plug
import polars as pl
import rustdrops
import stickslip
from aging import finish
from analyse import markdown
from creep import BLOCK, velocity
from fss import runs_of
from kept import md_table, merge

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
DS = (0.1, 0.5, 2.0)
PLACEMENTS = (0, 1, 2)
COMMON = (0.2, 0.8, 1.6, 3.2)  # Pe d run at every d: the crossings use these only
NAMED = (9.44, 47.1)  # the paper's d = 0.1 points
CLOCKS = ("lattice", "interface")
# per d: the aging runs (one after another) and the driven family
AGING = {0.1: ("stage14_age_phi0.9", "stage14c_age_phi0.9"), 2.0: ("stage14_age_phi0.9",)}
DRIVEN = {0.1: "stage15c_aged_phi0.9", 2.0: "stage15_aged_phi0.9"}
YOUNG = ("stage14_age_phi0.9", "stage15_aged_phi0.9")  # d = 0.1 from its 9e5 state
# dscale.md's tables that kept.md_table reads back: (heading, table, keys)
REST_HEAD = "## the aged states"
YOUNG_HEAD = "## d = 0.1 from its young state"
NAMED_HEADS = {"obs": ("## the paper's d = 0.1 points", ["state", "placement", "Pe"]),
               "shapes": ("## their plug", ["state", "profile", "Pe", "placement"]),
               "inter": ("## their advance", ["state", "block", "Pe", "placement"])}


def k_of(d: float, clock: str) -> float:
    return d / 0.5 if clock == "interface" else 1.0


def window(ped: float) -> float:
    """The d = 0.5 window of a drive (fss.py's: 2e5 at Pe d >= 3.2)."""
    return fss.SHORT[3.2] if ped >= 3.2 else fss.WINDOW


def aging_velocity(runs: Path, d: float, s: int, fams: tuple[str, ...]
                   ) -> tuple[np.ndarray, np.ndarray, float] | None:
    """(t since placing, mobile V_par in units of V, t_relax) of the aging runs, joined."""
    ts, vs, t0, relax = [], [], 0.0, 0.0
    for i, fam in enumerate(fams):
        r = runs_of(runs / fam / f"d{d}" / f"s{s}").get(0.0)
        if r is None:
            return None
        try:
            t, v = velocity(r)
        except ValueError:
            return None
        cfg = rustdrops.Config.load(r / "config.toml")
        if i == 0:
            relax = t0 = float(cfg.t_relax)
        ts.append(t + t0)
        vs.append(v)
        t0 += float(cfg.t_sim) + (1.0 if i else 0.0)
    return np.concatenate(ts), np.concatenate(vs), relax


def rest(runs: Path, clock: str, aging: dict = AGING) -> pl.DataFrame:
    rows = []
    for d, fams in aging.items():
        k = k_of(d, clock)
        for s in PLACEMENTS:
            got = aging_velocity(runs, d, s, fams)
            if got is None:
                continue
            t, v, _ = got
            late = t >= t[-1] - fss.REST * k
            rows.append(dict(d=d, placement=s, age_end=float(t[-1]) / k,
                             V_last=float(v[late].mean()) / k))
    r05 = fss.rest(runs)
    if not r05.is_empty():
        rows += [dict(d=0.5, placement=r["placement"], age_end=r["age_end"],
                      V_last=r["V_last_5e5"]) for r in r05.filter(
            (pl.col("L") == 128) & pl.col("placement").is_in(PLACEMENTS)).iter_rows(named=True)]
    if not rows:
        return pl.DataFrame()
    return pl.DataFrame(rows).with_columns(
        clock=pl.lit(clock), at_rest=pl.col("V_last").abs() < fss.STUCK).sort(["d", "placement"])


def drive_blocks(runs: Path, clock: str, driven: dict = DRIVEN) -> pl.DataFrame:
    rows = []
    for d, fam in driven.items():
        k = k_of(d, clock)
        for s in PLACEMENTS:
            rows += fss.point_blocks(runs_of(runs / fam / f"d{d}" / f"s{s}"), BLOCK * k, d,
                                     d=d, placement=s)
    rows = [{**r, "win": window(r["Pe_d"]) * r["block"] / BLOCK} for r in rows]
    cols = ["d", "placement", "Pe", "Pe_d", "block", "win", "t_lo", "t_mid", "dV", "mob"]
    parts = [pl.DataFrame(rows).select(cols)] if rows else []
    b05 = fss.drive_blocks(runs) if driven is DRIVEN else pl.DataFrame()
    if not b05.is_empty():
        b05 = b05.filter((pl.col("L") == 128) & pl.col("placement").is_in(PLACEMENTS))
        parts.append(b05.with_columns(d=pl.lit(0.5), win=pl.col("Pe_d").map_elements(
            window, return_dtype=pl.Float64)).select(cols))
    if not parts:
        return pl.DataFrame()
    b = pl.concat(parts)
    return b.filter(pl.col("t_lo") + pl.col("block") <= pl.col("win") + 1.0).sort(
        ["d", "placement", "Pe_d", "t_lo"]).with_columns(clock=pl.lit(clock))


def with_ratio(per: pl.DataFrame) -> pl.DataFrame:
    """Each placement's Pe*d over its d = 0.5 value (a paired comparison)."""
    ref = per.filter(pl.col("d") == 0.5).select(
        "placement", ref=pl.col("Pe_star_d"), ref_n=pl.col("Pe_star_d_nonlinear"))
    return per.join(ref, on="placement", how="left").with_columns(
        ratio_to_d05=pl.col("Pe_star_d") / pl.col("ref"),
        ratio_to_d05_nonlinear=pl.col("Pe_star_d_nonlinear") / pl.col("ref_n")).drop(
        "ref", "ref_n")


def named(runs: Path, pe_star_d: dict) -> tuple[pl.DataFrame, pl.DataFrame, pl.DataFrame]:
    """The paper's d = 0.1 points from both d = 0.1 states: their observables, plug shapes and
    the intermittency of the advance."""
    obs, shapes, inter = [], [], []
    for state, fam in (("aged 4.5e6", DRIVEN[0.1]), ("young 9e5", YOUNG[1])):
        for s in PLACEMENTS:
            by = runs_of(runs / fam / "d0.1" / f"s{s}")
            for pe in NAMED:
                if pe not in by or 0.0 not in by or not (
                        by[pe] / "observables.parquet").is_file():
                    continue
                o = pl.read_parquet(by[pe] / "observables.parquet").row(0, named=True)
                cf = by[0.0] / "observables.parquet"
                c = pl.read_parquet(cf).row(0, named=True) if cf.is_file() else {}
                lab = dict(state=state, placement=s, Pe=pe)
                obs.append(dict(**lab, Pe_d=round(pe * 0.1, 4), t_sim=o["t_sim"],
                                V_par=o["V_par"], gamma2=o["gamma2"],
                                gamma2_control=c.get("gamma2", math.nan),
                                Psi_prime=o["Psi_prime"], Psi_L=o["Psi_L"], Q_rel=o["Q_rel"]))
                r, _ = plug.fold(by[pe], by[0.0], pe_star_d.get(s, math.nan), **lab)
                shapes += r
                t, x, cfg = stickslip.positions(by[pe])
                for block in stickslip.AGED_BLOCKS:
                    if block * 20 > t[-1]:
                        continue
                    inter.append(dict(**lab, **stickslip.intermittency(
                        stickslip.advance(t, x, block), cfg.M * cfg.eps / cfg.L, pe, block)))
    return pl.DataFrame(obs), pl.DataFrame(shapes), pl.DataFrame(inter)


def plot(s: pl.DataFrame, per: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    col = {0.1: "C0", 0.5: "C1", 2.0: "C2"}
    for (d, p), g in s.filter(pl.col("clock") == "lattice").group_by(
            ["d", "placement"], maintain_order=True):
        g = g.filter(pl.col("Pe_d").is_in(COMMON)).sort("Pe_d")
        ax[0].semilogx(g["Pe_d"], g["alpha"], marker="os^"[p], ls=["-", "--", ":"][p],
                       color=col[d], label=f"d = {d:g}" if p == 0 else None)
    ax[0].axhline(1.0, color="k", lw=0.6)
    ax[0].set(xlabel="Pe d (sigma_w R / sigma = 0.1 Pe d)",
              ylabel="alpha (mob ~ t^-alpha, second half)",
              title="lattice clock, windows 4e5 (2e5 at 3.2); > 1: to rest")
    for (clock, d, p), g in per.group_by(["clock", "d", "placement"], maintain_order=True):
        fill = "full" if clock == "lattice" else "none"
        ax[1].loglog([d * (1 + 0.06 * (p - 1))], g["Pe_star_d"], marker="os^"[p],
                     color=col[d], fillstyle=fill, ls="none",
                     label=f"placement {p}, {clock} clock" if d == 0.5 else None)
    ax[1].axhline(0.39, color="gray", ls=":", label="paper's Pe*d = 0.39 (every d)")
    ax[1].set(xlabel="d", ylabel="Pe* d (alpha = 1)", xticks=list(DS),
              xticklabels=[f"{d:g}" for d in DS],
              title="per placement (open: interface clock); flat: Pe* ~ 1/d")
    finish(fig, ax, "the aged protocol against d: rough walls, Phi = 0.9, stokes, L = 128", path)


def intkeys(t: pl.DataFrame) -> pl.DataFrame:
    """Placements (and counts) read back from a .md as floats, as integers again."""
    return t.with_columns(*[pl.col(c).cast(pl.Int64) for c in ("placement", "n_blocks",
                                                                "droplets_advancing")
                            if c in t.columns])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    ap.add_argument("--kept", default=str(HERE / "results" / "fixed"),
                    help="the tables written before (dscale.parquet, dscale.md), for what the "
                    "runs here do not cover")
    a = ap.parse_args()
    runs = Path(a.runs)
    out = Path(a.out)
    kdir = Path(a.kept)
    # read before anything is written (--kept may be --out)
    kb = (pl.read_parquet(kdir / "dscale.parquet") if (kdir / "dscale.parquet").is_file()
          else None)
    kmd = kdir / "dscale.md"
    krest = md_table(kmd, REST_HEAD)
    kyoung = [md_table(kmd, YOUNG_HEAD, i) for i in (0, 1)]
    knamed = {k: md_table(kmd, h) for k, (h, _) in NAMED_HEADS.items()}
    out.mkdir(parents=True, exist_ok=True)
    v = fss.v_units(runs)[128]
    v_unit = {d: v for d in DS}
    bs, ss, pers, aggs, rss = [], [], [], [], []
    for clock in CLOCKS:
        b = drive_blocks(runs, clock)
        if kb is not None:
            b = merge(b, kb.filter(pl.col("clock") == clock), ["d", "placement", "Pe_d"]).sort(
                ["d", "placement", "Pe_d", "t_lo"])
        rs = merge(rest(runs, clock), krest.filter(pl.col("clock") == clock) if
                   not krest.is_empty() else krest, ["d", "placement"])
        rs = rs.with_columns(pl.col("placement").cast(pl.Int64)).sort(["d", "placement"])
        s = fss.summary(b, v_unit, key="d").with_columns(clock=pl.lit(clock))
        per, agg = fss.thresholds(s.filter(pl.col("Pe_d").is_in(COMMON)), rs, key="d")
        bs.append(b)
        ss.append(s)
        rss.append(rs)
        pers.append(with_ratio(per).with_columns(clock=pl.lit(clock)))
        aggs.append(agg.with_columns(clock=pl.lit(clock)))
    b, s, rs, per, agg = (pl.concat(x) for x in (bs, ss, rss, pers, aggs))
    b.write_parquet(out / "dscale.parquet")
    plot(s, per, DOCS / "yielding_d.png")
    s.join(rs.select("clock", "d", "placement", "at_rest"), on=["clock", "d", "placement"],
           how="left").with_columns(
        L=pl.lit(128), Pe=pl.col("Pe_d") / pl.col("d"), seed=pl.col("placement"),
        V_drive=pl.col("mob_last") * pl.col("Pe_d") / pl.col("d"),
        gamma2=pl.lit(math.nan)).write_parquet(out / "dscale_points.parquet")
    # d = 0.1 driven from its 9e5 state (interface clock: its windows are 8e4)
    young_rs = rest(runs, "interface", {0.1: YOUNG[:1]})
    young_rs = young_rs.filter(pl.col("d") == 0.1) if not young_rs.is_empty() else young_rs
    yb = drive_blocks(runs, "interface", {0.1: YOUNG[1]})
    young = fss.summary(yb, v_unit, key="d") if not yb.is_empty() else pl.DataFrame()
    young_rs = intkeys(merge(young_rs, kyoung[0], ["d", "placement"]))
    young = intkeys(merge(young, kyoung[1], ["d", "placement", "Pe_d"]))
    got = named(runs, {r["placement"]: r["Pe_star_d"] for r in per.filter(
        (pl.col("d") == 0.1) & (pl.col("clock") == "lattice")).iter_rows(named=True)})
    obs, shapes, inter = (intkeys(merge(x, knamed[k], NAMED_HEADS[k][1]))
                          for x, k in zip(got, ("obs", "shapes", "inter"), strict=True))
    with markdown():
        print("## the aged states: the last 5e5 k at Pe = 0 (k = d / 0.5 on the interface "
              "clock, 1 on the lattice clock), V_par in units of V k; at_rest: |V_par| < "
              f"{fss.STUCK:g}; age_end: after placing, in units of k")
        print(rs.sort(["clock", "d", "placement"]))
        for clock in CLOCKS:
            print(f"\n# on the {clock} clock: blocks of {BLOCK:.1e} k, windows 4e5 k (2e5 k at "
                  "Pe d >= 3.2)")
            print("\n## driven from rest")
            print(s.filter(pl.col("clock") == clock).drop("clock"))
            print("\n## the threshold per placement (alpha = 1; nonlinear = 1.1; over Pe d = "
                  + ", ".join(f"{x:g}" for x in COMMON) + "), and its ratio to d = 0.5's")
            print(per.filter(pl.col("clock") == clock).drop("clock"))
            print("\n## per d: geometric mean of the crossings over the placements at rest, +- "
                  "one standard error (lo, hi), sigma_y = 0.1 Pe*d sigma/R; median: over all "
                  "placements at rest, those without a crossing on their side")
            print(agg.filter(pl.col("clock") == clock).drop("clock"))
        print("\n## d = 0.1 from its young state (stage 14's 9e5 after placing; interface clock)")
        print(young_rs)
        if not young.is_empty():
            print(young)
        if not obs.is_empty():
            print("\n## the paper's d = 0.1 points: the run's own observables over its second "
                  "half (gamma2_control: its Pe = 0 control's)")
            print(obs.sort(["state", "Pe", "placement"]))
        if not shapes.is_empty():
            print(f"\n## their plug (plug.py): drive-driven u_x(s) / (Pe V); y_plug where u has "
                  f"lost {plug.PLUG_LOSS:.0%} of the centre-to-wall drop; yp_pred from the "
                  "lattice clock's Pe*d")
            print(shapes.sort(["state", "profile", "Pe", "placement"]))
        if not inter.is_empty():
            print("\n## their advance (stickslip.py): blocks of 1e4 and 2e3, the second half")
            print(inter.sort(["state", "block", "Pe", "placement"],
                             descending=[False, True, False, False]))


if __name__ == "__main__":
    main()
