"""Stage 3 of the yielding study (docs/yielding.md, section 8.1): does the drive-driven velocity
of the small drives stay flat to a strain well beyond an emulsion's yield strain, or decay as a
solid below its yield stress would once it has loaded elastically?

    python studies/yielding/stage3.py        # > results/stage3.md, docs/figures/yielding_stage3.png
    python studies/yielding/stage3.py --stage 4 --out studies/yielding/results/fixed \
        > studies/yielding/results/fixed/stage4.md   # stage 4 (the fixed engine, section 8.4)

For every finished stage-3 point (runs/stage3_*/, t_sim = 4e6; with ``--stage 4``, runs/stage4_*/,
whose short-window twins are stage 5's, ``COUNTERPART``) and its Pe = 0 control (the same
sweep, the same relaxed state, analyse.py's pairing):

* mobility (V_par - V_ctrl)/Pe over windows of flow time: ``mob_stage2_window``, stage 2's
  window [t2/2, t2] of the same point (t2 = 4e5 or 2e5: the two runs are the same bytes up to
  t2, so it must equal stage 2's own ``mob_stage2``), ``mob_mid`` over [0.25, 0.625] t_sim and
  ``mob_last`` over [0.625, 1] t_sim (``mid``, ``last``: the windows);
* ``mob_err``: the standard error of the mobility over the second half from its blocks of 2e5
  (blocks longer than the creep's correlation time, which is not measured: a lower bound if
  the creep is slower);
* ``strain_end``: 3 x / L with x the drive-driven displacement integrated over the whole run (as
  analyse.py's strain), and ``strain_at_2e5``: the same at t = 2e5, the end of the loading
  transient seen in stage 2;
* ``V_par_end``, ``V_ctrl_end``: the point's and the control's own mean V_par over the last
  block (against the paper's stuck threshold 2.5e-3);
* ``flat``: the last window's mobility within 2 ``mob_err`` of the one before it.

The figure: the block mobility against flow time, and the strain, per point; and
docs/figures/yielding_stage3_profiles.png (``arrest_profiles``): the fluid's and droplets'
u_x(y) early and late in the 4e6 runs. Stage 3d (``pinning``): the arrested states continued
under the fast and the paper's numerics (results/stage3d_pinning.parquet).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import polars as pl
from analyse import Run, _key, family_of, finished_points, markdown, phi_of

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
BLOCK = 2e5
STUCK = 2.5e-3  # the paper's stuck threshold of <V_par>
#: the family prefix of each long stage's short-window twin (the same relaxed states, the same
#: bytes up to the twin's t_sim): stage 3 continued stage 2; stage 4 (fixed engine) has stage 5
COUNTERPART = {3: "stage2_", 4: "stage5_"}
STAGE = 3  # set by main (--stage)


def _e(x: float) -> str:
    return f"{x:.2g}".replace("e+0", "e").replace("e+", "e")


def pairs(root: Path) -> list[tuple[str, Run, Run | None]]:
    """Every finished stage-3 point with its Pe = 0 control, or None while the control has not
    finished (then its numbers are the point's own, uncorrected: ``paired`` false)."""
    runs = [(family_of(d, root), Run(d)) for d in finished_points(root)
            if family_of(d, root).startswith(f"stage{STAGE}_")]
    ctrl = {(f, _key(r.cfg)): r for f, r in runs if r.cfg.Pe == 0.0}
    return [(f, r, ctrl.get((f, _key(r.cfg)))) for f, r in runs if r.cfg.Pe > 0]


def drive_velocity(r: Run, c: Run | None) -> tuple[np.ndarray, np.ndarray]:
    """(t, V_par - V_ctrl) on the point's sample times (the control sampled alike; without a
    control, V_par itself)."""
    if c is None:
        return r.t, r.vpar
    n = min(r.t.size, c.t.size)
    assert np.array_equal(r.t[:n], c.t[:n]), "point and control sampled at other times"
    return r.t[:n], r.vpar[:n] - c.vpar[:n]


def rows(root: Path, stage2: pl.DataFrame | None) -> tuple[list[dict], list[tuple]]:
    out, curves = [], []
    for fam, r, c in pairs(root):
        cfg = r.cfg
        t, dv = drive_velocity(r, c)
        pe = cfg.Pe

        def mob(lo: float, hi: float, t: np.ndarray = t, dv: np.ndarray = dv,
                pe: float = pe) -> float:
            m = (t >= lo) & (t <= hi)
            return float(dv[m].mean() / pe) if m.any() else float("nan")

        edges = np.arange(0.0, cfg.t_sim + 1, BLOCK)
        blocks = np.array([mob(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)])
        mid = 0.5 * (edges[:-1] + edges[1:])
        half = blocks[mid > cfg.t_sim / 2]
        err = float(half.std(ddof=1) / np.sqrt(half.size))
        # displacement: the trapezoid of dV (in V) over t, times V (sites per time unit)
        x = np.concatenate([[0.0], np.cumsum(0.5 * (dv[1:] + dv[:-1]) * np.diff(t))]) * r.v_unit
        strain = 3 * x / cfg.L
        s2, t2 = float("nan"), 0.0
        if stage2 is not None:
            f2 = fam.replace(f"stage{STAGE}_", COUNTERPART[STAGE], 1)
            hit = stage2.filter((pl.col("family") == f2) & (pl.col("seed") == cfg.seed)
                                & ((pl.col("Pe") - pe).abs() < 1e-9))
            if hit.height:
                s2, t2 = float(hit["mobility"][0]), float(hit["t_sim"][0])
        T = cfg.t_sim
        w = {"mob_stage2_window": mob(t2 / 2, t2) if t2 else float("nan"),
             "mid": f"{_e(0.25 * T)}-{_e(0.625 * T)}", "mob_mid": mob(0.25 * T, 0.625 * T),
             "last": f"{_e(0.625 * T)}-{_e(T)}", "mob_last": mob(0.625 * T, T)}
        last, before = w["mob_last"], w["mob_mid"]
        out.append(dict(family=fam, Phi=phi_of(fam, cfg), d=cfg.d, Pe=pe, Pe_d=pe * cfg.d,
                        seed=cfg.seed, t_sim=cfg.t_sim, paired=c is not None, mob_stage2=s2,
                        **w, mob_err=err, V_par_end=r.v_mean(cfg.t_sim - BLOCK, cfg.t_sim),
                        V_ctrl_end=(c.v_mean(cfg.t_sim - BLOCK, cfg.t_sim) if c is not None
                                    else float("nan")),
                        gamma2_h2=r.gamma2([(cfg.t_sim / 2, cfg.t_sim)])[0],
                        strain_at_2e5=float(np.interp(2e5, t, strain)),
                        strain_end=float(strain[-1]),
                        flat=bool(abs(last - before) <= 2 * err)))
        own = "" if c is not None else ", own V_par (no control yet)"
        curves.append((f"{fam} s{cfg.seed} Pe d = {pe * cfg.d:g}{own}", mid, blocks, t, strain))
    return out, curves


def pinning(root: Path, t_start: float = 3.6e6) -> list[dict]:
    """Stage 3d: each kept state continued under the fast and the paper's numerics
    (runs/stage3d_pinning_*/, made with the fixed engine of docs/yielding.md section 8.3),
    against the original run over the same stretch of flow time (its [t_start, t_start + T]);
    V_par's halves, gamma2, and the paper's stuck test |V_par| < 2.5e-3."""
    orig = {(r.cfg.seed, r.cfg.Pe): r for d in finished_points(root)
            if family_of(d, root).startswith("stage3_") for r in [Run(d)]}
    out = []
    for d in finished_points(root):
        fam = family_of(d, root)
        if not fam.startswith("stage3d_pinning"):
            continue
        r = Run(d)
        cfg, T = r.cfg, r.cfg.t_sim
        o = orig.get((cfg.seed, cfg.Pe))
        out.append(dict(family=fam, seed=cfg.seed, Pe_d=cfg.Pe * cfg.d, numerics=cfg.numerics,
                        dt=cfg.dt_, laplacian=cfg.laplacian_, t_sim=T,
                        V_par=r.v_mean(0, T), V_par_h1=r.v_mean(0, T / 2),
                        V_par_h2=r.v_mean(T / 2, T), gamma2=r.gamma2([(0, T)])[0],
                        V_par_original=(o.v_mean(t_start, t_start + T) if o is not None
                                        else float("nan")),
                        stuck=bool(abs(r.v_mean(0, T)) < STUCK)))
    return out


#: windows of the profiles, fractions of t_sim: while the drive strains the packing, and the end
PROFILE_WINDOWS = {"early": (0.05, 0.3), "late": (0.75, 1.0)}


def arrest_profiles(root: Path) -> list[dict]:
    """Item 3 on the long runs: the fluid's and the droplets' drive-driven u_x(y) (point minus
    control, or the point's own while the control has not finished) in units of the empty
    channel's centreline speed Pe V, early and late in each 4e6 run, with figures.py's plug
    width; ``u_drop_bulk`` / ``u_fluid_bulk``: the mean over the channel's central half."""
    from figures import _window_profiles, plug_width

    out = []
    for fam, r, c in pairs(root):
        cfg = r.cfg
        if cfg.t_sim < 4e6:
            continue
        v0 = r.v_unit * cfg.Pe
        for name, (a, b) in PROFILE_WINDOWS.items():
            lo, hi = a * cfg.t_sim, b * cfg.t_sim
            y, uf, ud = _window_profiles(r.dir, lo, hi)
            if c is not None:
                _, cf, cd = _window_profiles(c.dir, lo, hi)
                uf, ud = uf - cf, ud - cd
            uf, ud = uf / v0, ud / v0
            bulk = np.abs(y - cfg.L / 2) < cfg.L / 4
            out.append(dict(family=fam, seed=cfg.seed, Pe_d=cfg.Pe * cfg.d, paired=c is not None,
                            window=name, t_lo=lo, t_hi=hi,
                            u_fluid_bulk=float(np.mean(uf[bulk])),
                            u_drop_bulk=float(np.nanmean(ud[bulk])),
                            plug_width_rel=plug_width(y, uf) / cfg.L,
                            y=y.tolist(), u_fluid=uf.tolist(), u_droplets=ud.tolist()))
    return out


def plot_profiles(prof: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for k, p in enumerate(prof):
        col = f"C{k}"
        lab = (f"s{p['seed']} Pe d = {p['Pe_d']:g}, t in [{_e(p['t_lo'])}, {_e(p['t_hi'])}]"
               + ("" if p["paired"] else " (own)"))
        ax.plot(p["y"], p["u_fluid"], color=col, label=lab)
        ax.plot(p["y"], p["u_droplets"], "--", color=col)
    yy = np.linspace(0, 128, 100)
    ax.plot(yy, 4 * yy * (128 - yy) / 128**2, ":", color="gray", label="empty channel")
    ax.set(xlabel="y", ylabel="drive-driven u_x / (Pe V)")
    ax.legend(fontsize=7)
    ax.set_title(f"stage {STAGE}, rough walls, Phi = 0.9: solid fluid, dashed droplets", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot(curves: list[tuple], path: Path) -> None:
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for label, mid, blocks, t, strain in curves:
        a.plot(mid / 1e6, blocks, "o-", ms=3, label=label)
        b.plot(t / 1e6, strain, label=label)
    a.axhline(0.0, color="k", lw=0.5)
    a.set_xlabel("flow time t / 10^6")
    a.set_ylabel("mobility (V_par - V_ctrl) / Pe, blocks of 2e5")
    b.set_xlabel("flow time t / 10^6")
    b.set_ylabel("drive-driven strain 3 x / L")
    a.legend(fontsize=7)
    fig.suptitle(f"Stage {STAGE}{' and 3b' if STAGE == 3 else ''}: rough walls, stokes, d = 0.5, "
                 f"drives run 5-10x stage {COUNTERPART[STAGE][5:-1]}")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results"))
    ap.add_argument("--stage", type=int, choices=sorted(COUNTERPART), default=3)
    a = ap.parse_args()
    global STAGE
    STAGE = a.stage
    n = f"stage{STAGE}"
    pts = Path(a.out) / "points.parquet"
    stage2 = pl.read_parquet(pts) if pts.is_file() else None
    r, curves = rows(Path(a.runs), stage2)
    if not r:
        print(f"no finished {n} point with its control under {a.runs}")
        return
    t = pl.DataFrame(r).sort("family", "seed", "Pe")
    t.write_parquet(Path(a.out) / f"{n}.parquet")
    plot(curves, DOCS / f"yielding_{n}.png")
    pin = pinning(Path(a.runs)) if STAGE == 3 else []
    prof = arrest_profiles(Path(a.runs))
    if prof:
        plot_profiles(prof, DOCS / f"yielding_{n}_profiles.png")
        pl.DataFrame(prof).write_parquet(Path(a.out) / f"{n}_profiles.parquet")
    with markdown():
        print(f"## stage {STAGE}: mobility over windows of flow time (point - control), strain")
        print("(paired = false: no finished control yet, the point's own V_par and strain)")
        print(t)
        if prof:
            print(f"\n## stage {STAGE}: profiles early and late in the 4e6 runs (item 3)")
            print(pl.DataFrame(prof).drop("y", "u_fluid", "u_droplets"))
        if pin:
            pt = pl.DataFrame(pin).sort("seed", "numerics")
            pt.write_parquet(Path(a.out) / "stage3d_pinning.parquet")
            print("\n## stage 3d: stage 3c's states at t = 3.6e6 continued with the fixed engine "
                  "(section 8.3) under the fast and the paper's numerics; V_par_original: the "
                  "old engine over the same stretch")
            print(pt)


if __name__ == "__main__":
    main()
