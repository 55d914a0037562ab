"""The aged packings under a drive (docs/yielding.md, section 8.5): stage 8's points from the
three placements aged at Pe = 0, stage 9's continuation of each and stage 10's Pe d = 1.6, over
blocks of BLOCK of flow time since the drive started:

* ``mob``: the drive-driven velocity (the point's mean mobile-droplet v_x minus its own sweep's
  Pe = 0 control over the same block, units of V) over Pe: 1 for droplets carried at the
  centreline speed, ~0.2-0.3 for stage 5's flowing packing;
* ``dx``: the drive-driven displacement since the drive started (lattice sites, the running
  sum of the blocks).

Table per (placement, Pe d): the first and the last block's mobility, their ratio, the
displacement at the end, and ``alpha``: the local exponent of mob ~ t^-alpha over the last half
of the blocks (0: steady flow; a solid creeping to rest decays ever faster). Stage 9 continues
each point from its own final state, so its blocks follow stage 8's (the clocks restart: its t
is shifted by stage 8's t_sim + 1).

    python studies/yielding/creep.py > studies/yielding/results/fixed/creep.md
        # + results/fixed/creep.parquet, docs/figures/yielding_creep.png

Reads finished runs and the parts/ of runs still going.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import polars as pl
import rustdrops
from aging import _read, finish
from analyse import markdown

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
BLOCK = 2.5e4


def velocity(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, mean mobile v_x in units of V) of a run, finished or going."""
    cfg = rustdrops.Config.load(run / "config.toml")
    tr = _read(run, "trajectory", ["t", "droplet", "vx"]).filter(
        ~pl.col("droplet").is_in(list(cfg.frozen or ())))
    g = tr.group_by("t").agg(pl.col("vx").mean()).sort("t")
    return g["t"].to_numpy(), g["vx"].to_numpy() / (cfg.M * cfg.eps / cfg.L)


def runs_of(root: Path) -> dict[float, Path]:
    """{Pe: run directory} of a sweep's --out (layout d/Pe/seed/t_sim)."""
    out = {}
    for c in sorted(root.glob("d=*/Pe=*/seed=*/t_sim=*/config.toml")):
        out[rustdrops.Config.load(c).Pe] = c.parent
    return out


def blocks(point: Path, control: Path, t0: float, block: float = BLOCK) -> list[dict]:
    (t, v), (tc, vc) = velocity(point), velocity(control)
    pe = rustdrops.Config.load(point / "config.toml").Pe
    rows = []
    for lo in np.arange(0.0, min(t[-1], tc[-1]) - block + 1.0, block):
        m, mc = (t >= lo) & (t < lo + block), (tc >= lo) & (tc < lo + block)
        dv = float(v[m].mean() - vc[mc].mean())
        rows.append(dict(t_lo=t0 + float(lo), t_mid=t0 + float(lo) + block / 2, dV=dv,
                         mob=dv / pe))
    return rows


def series(runs: Path) -> pl.DataFrame:
    rows = []
    for s in (0, 1, 2):
        first = runs_of(runs / "stage8_aged_phi0.9" / f"s{s}")
        if 0.0 not in first:
            continue
        later = runs_of(runs / "stage9_creep_phi0.9" / f"s{s}")
        for pe, d in first.items():
            if pe == 0.0 or not (d / "config.toml").is_file():
                continue
            try:
                b = blocks(d, first[0.0], 0.0)
                if pe in later and 0.0 in later:
                    t0 = rustdrops.Config.load(d / "config.toml").t_sim + 1.0
                    b += blocks(later[pe], later[0.0], t0)
            except (ValueError, FileNotFoundError):
                continue  # a run with no samples yet
            for r in b:
                rows.append(dict(placement=s, Pe=pe, Pe_d=round(pe * 0.5, 4), **r))
        # stage 10: Pe d = 1.6 from the same aged state, beside its own control
        br = runs_of(runs / "stage10_bracket_phi0.9" / f"s{s}")
        for pe, d in br.items():
            if pe == 0.0 or 0.0 not in br:
                continue
            try:
                b = blocks(d, br[0.0], 0.0)
            except (ValueError, FileNotFoundError):
                continue
            for r in b:
                rows.append(dict(placement=s, Pe=pe, Pe_d=round(pe * 0.5, 4), **r))
    return pl.DataFrame(rows)


def local_exponent(t: np.ndarray, mob: np.ndarray, start: float) -> float:
    """alpha of mob ~ t^-alpha fitted over the blocks from the fraction `start` of the series
    on (nan unless at least two blocks there, all with positive mobility)."""
    h = int(start * len(mob))
    if len(mob) - h < 2 or not (mob[h:] > 0).all():
        return float("nan")
    return float(-np.polyfit(np.log(t[h:]), np.log(mob[h:]), 1)[0])


def summary(b: pl.DataFrame, v_unit_t: float) -> pl.DataFrame:
    rows = []
    for (s, ped), g in b.group_by(["placement", "Pe_d"], maintain_order=True):
        g = g.sort("t_lo")
        mob, t = g["mob"].to_numpy(), g["t_mid"].to_numpy()
        alpha = local_exponent(t, mob, 0.5)
        pe = g["Pe"][0]
        rows.append(dict(placement=s, Pe_d=ped, t_end=float(g["t_lo"][-1] + BLOCK),
                         mob_first=float(mob[0]), mob_last=float(mob[-1]),
                         first_over_last=float(mob[0] / mob[-1]),
                         dx_sites=float((g["dV"].to_numpy() * BLOCK).sum() * v_unit_t),
                         alpha=float(alpha), Pe=pe))
    return pl.DataFrame(rows).sort(["Pe_d", "placement"])


def plot(b: pl.DataFrame, path: Path) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    colours = {0.05: "C0", 0.2: "C1", 0.8: "C2", 1.6: "C4", 3.2: "C3"}
    for (s, ped), g in b.group_by(["placement", "Pe_d"], maintain_order=True):
        g = g.sort("t_lo")
        ls = ["-", "--", ":"][s]
        lab = f"Pe d = {ped}" if s == 0 else None
        t, mob = g["t_mid"].to_numpy(), g["mob"].to_numpy()
        ax[0].loglog(t, np.where(mob > 0, mob, np.nan), ls=ls, color=colours.get(ped, "k"),
                     label=lab)
        ax[1].plot(t / 1e6, mob, ls=ls, color=colours.get(ped, "k"), label=lab)
    ax[0].set(xlabel="flow time since the drive started", ylabel="drive-driven V_par / (Pe V)",
              title="log-log (placement 0 solid, 1 dashed, 2 dotted)")
    ax[1].axhline(0, color="k", lw=0.5)
    ax[1].set(xlabel="flow time since the drive started / 10^6", ylabel="mobility",
              title=f"blocks of {BLOCK:.1e}")
    finish(fig, ax, "aged packings (Pe = 0 to 4.5e6 after placing), rough walls, Phi = 0.9, "
           "d = 0.5: stages 8-10", path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    a = ap.parse_args()
    b = series(Path(a.runs))
    if b.is_empty():
        print(f"no stage-8 runs under {a.runs}")
        return
    Path(a.out).mkdir(parents=True, exist_ok=True)
    b.write_parquet(Path(a.out) / "creep.parquet")
    cfg = rustdrops.Config.load(next(Path(a.runs).glob(
        "stage8_aged_phi0.9/s0/d=*/Pe=*/seed=*/t_sim=*/config.toml")))
    s = summary(b, cfg.M * cfg.eps / cfg.L)
    plot(b, DOCS / "yielding_creep.png")
    with markdown():
        print(f"## aged packings under a drive: blocks of {BLOCK:.1e} (stages 8-10)")
        print(s)


if __name__ == "__main__":
    main()
