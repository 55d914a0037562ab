"""Item 4 (stick-slip) on the long runs of the yielding study (docs/yielding.md, section 8.5):
stage 4's placement-0 Pe d = 0.2 run and its Pe = 0 control from the same relaxed state, over
two windows of flow time, the creep (CREEP) and the arrest (ARREST) that stage 4 found:

* slips: each mobile droplet's x-displacement over blocks of SLIP_BLOCK (unwrapped centres,
  trajectory.parquet), less the mean over the mobile droplets of that block (the packing's own
  drift); a slip is a block whose relative displacement exceeds SLIP_SITES lattice sites
  (``slips_per_droplet_per_1e6``), ``max_rel_disp`` the largest such displacement, and
  ``drift`` the packing's mean displacement over the window (sites);
* the overlap potential U_O(x) of the busiest lane (overlap_kymograph.parquet: the slice the
  analysis chose, every 1e4) averaged over each window: its contrast (max - min) / mean, its
  largest slope max |dU_O/dx| (per site); whether the pattern slides or stands shows in the
  kymograph (its period, about 2R, makes a cross-correlation lag ambiguous, so none is given);
* the figure (docs/figures/yielding_stick_slip_stage4.png): V_par(t) of both (running means of
  2e4) and their difference, x(t) of the five droplets that move most (relative to the
  packing) in the driven run's arrest, U_O(x) over both windows, and the driven run's U_O
  kymograph.

    python studies/yielding/stickslip.py > studies/yielding/results/fixed/stickslip.md

With ``--aged``: the same question near the aged packings' threshold (section 8.7; L = 128,
placements 0-2, the second half of each run: Pe d = 0.8 (stage 9's continuation), 1.6 (stage
10), 3.2 (stage 8) and the paper's points (stage 13)). Each mobile droplet's x advance over
blocks (its own, not relative to the packing: the packing flows in layers, so a
relative displacement is the layers' shear):

* ``top10_share``: the median over droplets (those advancing > 1 site) of the share of the
  droplet's advance made in its 10 % fastest blocks: 0.1 for a steady advance, near 1 when it
  advances in rare slips (over blocks of 1e4 and of 2e3, AGED_BLOCKS; ``sites_per_block``: the
  mean advance per block);
* ``stuck_share``: the share of droplet-blocks with an advance below 10 % of that droplet's
  mean advance per block (sticks);
* ``cv_V``: the packing's mean velocity over the blocks, standard deviation over mean (a
  stick-slip of the whole packing);
* the figure (docs/figures/yielding_stick_slip_aged.png): x(t) of five droplets of each
  placement at Pe d = 0.8, and the packing's V_par per block at each drive.

    python studies/yielding/stickslip.py --aged > studies/yielding/results/fixed/stickslip_aged.md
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
from analyse import markdown
from fss import runs_of

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
CREEP = (5e5, 2.0e6)
ARREST = (2.5e6, 4.0e6)
SLIP_BLOCK = 1e4
SLIP_SITES = 1.0
AGED_BLOCKS = (1e4, 2e3)  # --aged: blocks of 2e3 (ten samples) resolve slips of ~0.1 site


def positions(run: Path) -> tuple[np.ndarray, np.ndarray, rustdrops.Config]:
    """(t, x[t, droplet]) of the mobile droplets (unwrapped lattice units) and the config."""
    cfg = rustdrops.Config.load(run / "config.toml")
    tr = pl.read_parquet(run / "trajectory.parquet", columns=["t", "droplet", "x"]).filter(
        ~pl.col("droplet").is_in(list(cfg.frozen or ()))).sort(["t", "droplet"])
    t = np.unique(tr["t"].to_numpy())
    return t, tr["x"].to_numpy().reshape(t.size, -1), cfg


def kymograph(run: Path) -> tuple[np.ndarray, np.ndarray]:
    k = pl.read_parquet(run / "overlap_kymograph.parquet")
    return k["t"].to_numpy(), np.stack(k["O"].to_numpy()).astype(float)


def window(t: np.ndarray, x: np.ndarray, tk: np.ndarray, ok: np.ndarray,
           lo: float, hi: float) -> dict:
    m = (t >= lo) & (t <= hi)
    tt, xx = t[m], x[m]
    edges = np.arange(lo, hi + 0.5 * SLIP_BLOCK, SLIP_BLOCK)
    idx = np.searchsorted(tt, edges)
    idx = idx[idx < tt.size]
    d = np.diff(xx[idx], axis=0)
    rel = d - d.mean(axis=1, keepdims=True)
    n_slip = int((np.abs(rel) > SLIP_SITES).sum())
    span = (tt[idx[-1]] - tt[idx[0]]) / 1e6
    mk = (tk >= lo) & (tk <= hi)
    u = ok[mk].mean(axis=0)
    return dict(slips_per_droplet_per_1e6=n_slip / xx.shape[1] / span,
                max_rel_disp=float(np.abs(rel).max()),
                drift=float((xx[-1] - xx[0]).mean()),
                U_O_contrast=float((u.max() - u.min()) / u.mean()),
                U_O_max_slope=float(np.abs(np.diff(np.append(u, u[0]))).max()))


def running(t: np.ndarray, v: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    n = max(int(round(width / (t[1] - t[0]))), 1)
    k = np.ones(n) / n
    return t[n - 1:], np.convolve(v, k, mode="valid")


def aged_runs(runs: Path, s: int) -> list[tuple[float, Path]]:
    """(Pe, run) of placement s's aged, driven runs at L = 128 (finished only; fss.runs_of
    leaves out the runs the engine stopped)."""
    out = []
    for fam, pes in (("stage9_creep_phi0.9", (1.6,)), ("stage10_bracket_phi0.9", (3.2,)),
                     ("stage8_aged_phi0.9", (6.4,)), ("stage13_named_phi0.9", None)):
        out += [(pe, d) for pe, d in runs_of(runs / fam / f"s{s}").items()
                if pe > 0 and (pes is None or pe in pes)
                and (d / "trajectory.parquet").is_file()]
    return sorted(out)


def advance(t: np.ndarray, x: np.ndarray, block: float) -> np.ndarray:
    """Per-block x advance [block, droplet] over the second half of a run."""
    m = t >= t[-1] / 2
    tt, xx = t[m], x[m]
    idx = np.searchsorted(tt, np.arange(tt[0], tt[-1] + 1.0, block))
    idx = idx[idx < tt.size]
    return np.diff(xx[idx], axis=0)


def intermittency(dx: np.ndarray, v_unit: float, pe: float, block: float) -> dict:
    tot = dx.sum(axis=0)
    ok = tot > 1.0
    k = max(int(round(0.1 * dx.shape[0])), 1)
    top = np.sort(dx[:, ok], axis=0)[-k:].sum(axis=0) / tot[ok]
    mean = tot[ok] / dx.shape[0]
    v = dx.mean(axis=1) / block / v_unit
    return dict(block=block, n_blocks=dx.shape[0], sites_per_block=float(dx.mean()),
                droplets_advancing=int(ok.sum()),
                top10_share=float(np.median(top)) if ok.any() else float("nan"),
                stuck_share=float((dx[:, ok] < 0.1 * mean).mean()) if ok.any() else float("nan"),
                mean_V_over_PeV=float(v.mean() / pe), cv_V=float(v.std() / v.mean()))


def aged_main(runs: Path) -> None:
    rows = []
    fig, ax = plt.subplots(1, 4, figsize=(17, 3.8))
    for s in (0, 1, 2):
        for pe, run in aged_runs(runs, s):
            t, x, cfg = positions(run)
            v_unit = cfg.M * cfg.eps / cfg.L
            for block in AGED_BLOCKS:
                rows.append(dict(placement=s, Pe=pe, Pe_d=round(pe * cfg.d, 4),
                                 window=f"{t[-1] / 2:.0e}-{t[-1]:.0e}",
                                 **intermittency(advance(t, x, block), v_unit, pe, block)))
            dx = advance(t, x, SLIP_BLOCK)
            tb = np.arange(dx.shape[0]) * SLIP_BLOCK + t[-1] / 2
            ax[3].plot(tb / 1e6, dx.mean(axis=1) / SLIP_BLOCK / v_unit / pe, lw=0.7,
                       ls=["-", "--", ":"][s], label=f"{s}: Pe d = {pe * cfg.d:g}")
            if pe == 1.6:
                m = t >= t[-1] / 2
                top = np.argsort(x[-1] - x[m][0])[-5:]
                for i in top:
                    ax[s].plot(t[m] / 1e6, x[m][:, i] - x[m][0, i], lw=0.7)
                ax[s].set(xlabel="flow time / 10^6 (stage 9's clock)",
                          ylabel="x(t) - x (sites)",
                          title=f"placement {s}, Pe d = 0.8: the 5 fastest droplets")
    ax[3].set(xlabel="flow time / 10^6", ylabel=f"packing V_par / (Pe V), blocks of "
              f"{SLIP_BLOCK:.0e}", yscale="log")
    ax[3].legend(fontsize=5, ncol=2)
    fig.suptitle("near the aged packings' threshold: rough walls, Phi = 0.9, d = 0.5, L = 128",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(DOCS / "yielding_stick_slip_aged.png", dpi=120)
    plt.close(fig)
    with markdown():
        print("## the aged packings near their threshold: advances over blocks of "
              + " and ".join(f"{b:.0e}" for b in AGED_BLOCKS) + ", the second half of each run")
        print(pl.DataFrame(rows).sort(["block", "Pe", "placement"], descending=[True, False,
                                                                                 False]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--aged", action="store_true",
                    help="the aged packings near their threshold (section 8.7)")
    a = ap.parse_args()
    if a.aged:
        aged_main(Path(a.runs))
        return
    root = Path(a.runs) / "stage4_rough_stokes_phi0.9" / "s0" / "d=0.5"
    runs = {"Pe d = 0.2": root / "Pe=0.4/seed=0/t_sim=4000000.0",
            "Pe = 0 control": root / "Pe=0.0/seed=0/t_sim=4000000.0"}
    if not all((r / "trajectory.parquet").is_file() for r in runs.values()):
        print(f"no finished stage-4 placement-0 pair under {a.runs}")
        return
    rows, data = [], {}
    for name, run in runs.items():
        t, x, cfg = positions(run)
        tk, ok = kymograph(run)
        data[name] = (t, x, cfg, tk, ok)
        for wname, (lo, hi) in (("creep", CREEP), ("arrest", ARREST)):
            rows.append(dict(run=name, window=f"{wname} [{lo:.1e}, {hi:.1e}]",
                             **window(t, x, tk, ok, lo, hi)))
    table = pl.DataFrame(rows)

    fig, ax = plt.subplots(1, 4, figsize=(17, 3.8))
    (t, x, cfg, tk, ok), (tc, xc, _, _, okc) = data["Pe d = 0.2"], data["Pe = 0 control"]
    v_unit = cfg.M * cfg.eps / cfg.L
    vx = np.gradient(x.mean(axis=1), t) / v_unit
    vc = np.gradient(xc.mean(axis=1), tc) / v_unit
    for v, lab in ((vx, "Pe d = 0.2"), (vc, "control"), (vx - vc, "difference")):
        tr_, vr = running(t, v, 2e4)
        ax[0].plot(tr_ / 1e6, vr, lw=0.7, label=lab)
    ax[0].axhline(0, color="k", lw=0.5)
    ax[0].set(xlabel="flow time / 10^6", ylabel="V_par / V (running mean 2e4)")
    ax[0].legend(fontsize=7)
    m = (t >= ARREST[0]) & (t <= ARREST[1])
    rel = (x[m] - x[m][0]) - (x[m] - x[m][0]).mean(axis=1, keepdims=True)
    top = np.argsort(np.abs(rel).max(axis=0))[-5:]
    for i in top:
        ax[1].plot(t / 1e6, x[:, i] - x[0, i], lw=0.7)
    ax[1].axvspan(*(np.array(ARREST) / 1e6), color="gray", alpha=0.15)
    ax[1].set(xlabel="flow time / 10^6", ylabel="x(t) - x(0) (sites)",
              title="the 5 droplets moving most in the arrest", )
    xs = np.arange(ok.shape[1]) + 0.5
    for (lo, hi), ls in ((CREEP, "-"), (ARREST, "--")):
        for o, tt, lab in ((ok, tk, "Pe d = 0.2"), (okc, tk, "control")):
            mk = (tt >= lo) & (tt <= hi)
            ax[2].plot(xs, o[mk].mean(axis=0), ls=ls, lw=0.8, label=f"{lab} {lo:.1e}-{hi:.1e}")
    ax[2].set(xlabel="x (sites)", ylabel="U_O(x) of the busiest lane")
    ax[2].legend(fontsize=6)
    ax[3].imshow(ok, aspect="auto", origin="lower", extent=(0, ok.shape[1], tk[0] / 1e6,
                                                            tk[-1] / 1e6), cmap="magma")
    ax[3].set(xlabel="x (sites)", ylabel="flow time / 10^6", title="U_O kymograph, Pe d = 0.2")
    fig.suptitle("stage 4, rough walls, Phi = 0.9, d = 0.5, placement 0 (fixed engine)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(DOCS / "yielding_stick_slip_stage4.png", dpi=120)
    plt.close(fig)
    with markdown():
        print(f"## stick-slip on stage 4's placement-0 pair (slip: |relative displacement| > "
              f"{SLIP_SITES} site over {SLIP_BLOCK:.0e}; R = {cfg.R})")
        print(table)


if __name__ == "__main__":
    main()
