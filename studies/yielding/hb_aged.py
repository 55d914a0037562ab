"""Flow curves of the aged packings and their Herschel-Bulkley fits (issue 13, item 1; docs/
yielding.md, section 8.10): every drive run from a packing aged to rest at L = 128 (rough walls,
stokes, eta = 680), against its own Pe = 0 control from the same state:

* Phi = 0.9, d = 0.5, placements 0-4: Pe d = 0.2-3.2 (stages 8-12, fss.drive_blocks), the
  paper's named points Pe d = 0.31, 1.57, 7.85 (stage 13, placements 0-2; control: stage 10's)
  and Pe d = 6.4, 12.8 in 48-site boxes (stage 19; control: stage 10's or 12's);
* Phi = 0.8, d = 0.5, placements 0-2: Pe d = 0.2-3.2 (stage 18) and 6.4, 12.8 (stage 18b,
  control: stage 18's);
* Phi = 0.9, d = 0.1 and 2 (stages 15c, 15 and 20 for Pe d = 6.4, 12.8: one or two
  placements; d = 2 over stage 15's windows, 4x d = 0.5's in lattice time).

Per point, over its window (blocks of creep.BLOCK): ``mob`` = the drive-driven mean droplet
velocity over Pe (units of V) over the window's second half, and ``alpha`` (mob ~ t^-alpha over
the second half; > 1: creeping to rest, fss.py's criterion). In units of the capillary stress
and rate (sigma/R and sigma/(eta R)): sigma_w R/sigma = 0.1 Pe d at eta = 680, L = 128 (every
d), and the Newtonian-equivalent wall shear rate of the droplets' mean velocity, 6 dV / L, is
gamma_w eta R/sigma = 1.5 mob sigma_w R/sigma (the solvent alone: mob = 2/3, gamma_w = sigma_w).

The fit: sigma = sigma_y + K gamma^n (flow_curves.hb_fit: least squares in log sigma) over the
flowing points (alpha < 1) of a family, its errors from a bootstrap over placements; beside it
the power law (sigma_y = 0), and the alpha = 1 threshold's sigma_y (fss.crossing per placement,
their median) for comparison. ``rms_log``: the fit's rms residual in ln sigma.

    python studies/yielding/hb_aged.py > /tmp/hb_aged.md && \\
        mv /tmp/hb_aged.md studies/yielding/results/fixed/hb_aged.md  # (it reads the old one)
        # + results/fixed/hb_aged{,_points}.parquet, hb_aged_fits.csv, figures/yielding_hb.png
    rustdrops phase-diagram studies/yielding/results/fixed/hb_aged_points.parquet \
        --yield-observable alpha --yield-threshold 1 --select family=phi0.9_d0.5 --out /tmp/pd_hb
        # the gamma2 = 1 boundary of the aged packings (and alpha = 1) per family

Reads finished points only (a point whose blocks do not reach its window's end is left out).
What the runs on this checkout do not cover is taken from the tables written before (kept.py):
the per-point rows from hb_aged.parquet, and the controls and the aged Phi = 0.8 states from
hb_aged.md (to its 4 decimals), so that a placement added on a fresh checkout joins the earlier
ones.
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
import rustdrops
from analyse import markdown
from creep import BLOCK, blocks, local_exponent, velocity
from flow_curves import hb_fit, power_law
from kept import md_table, merge

HERE = Path(__file__).parent
DOCS = HERE.parent.parent / "docs" / "figures"
N_BOOT = 400
PKEYS = ["family", "placement", "Pe_d"]
REST08_HEAD = "## the aged Phi = 0.8 states"
CONTROLS_HEAD = "## the Pe = 0 controls"


def point_rows(point: Path, control: Path, **label: object) -> list[dict]:
    """One point's blocks against its control, up to the point's own window (t_sim); none
    until the point has run to the end of it."""
    try:
        cfg = rustdrops.Config.load(point / "config.toml")
        b = blocks(point, control, 0.0, BLOCK)
    except (ValueError, FileNotFoundError):
        return []
    b = [r for r in b if r["t_lo"] + BLOCK <= cfg.t_sim + 1.0]
    if not b or b[-1]["t_lo"] + BLOCK < cfg.t_sim - 1.0:
        return []
    return [dict(**label, Pe=cfg.Pe, Pe_d=round(cfg.Pe * cfg.d, 4), d=cfg.d, **r) for r in b]


def sweep_rows(root: Path, control: Path | None = None, **label: object) -> list[dict]:
    """Every driven point of a sweep against ``control`` (default: the sweep's own Pe = 0)."""
    by_pe = fss.runs_of(root)
    ctrl = control or by_pe.get(0.0)
    if ctrl is None:
        return []
    return [r for pe, p in sorted(by_pe.items()) if pe != 0.0
            for r in point_rows(p, ctrl, **label)]


def collect(runs: Path) -> pl.DataFrame:
    rows = []
    b = fss.drive_blocks(runs)
    if not b.is_empty():
        rows += [dict(family="phi0.9_d0.5", phi=0.9, placement=r["placement"], Pe=r["Pe"],
                      Pe_d=r["Pe_d"], d=0.5, t_lo=r["t_lo"], t_mid=r["t_mid"], dV=r["dV"],
                      mob=r["mob"]) for r in b.filter(pl.col("L") == 128).iter_rows(named=True)]
    lab9 = dict(family="phi0.9_d0.5", phi=0.9)
    for s in fss.PLACEMENTS:
        if s < 3:
            ctrl = fss.runs_of(runs / "stage10_bracket_phi0.9" / f"s{s}").get(0.0)
            if ctrl is not None:
                rows += sweep_rows(runs / "stage13_named_phi0.9" / f"s{s}", ctrl, **lab9,
                                   placement=s)
        else:
            ctrl = fss.runs_of(runs / "stage12_aged_fss_phi0.9" / "L128" / f"s{s}").get(0.0)
        if ctrl is not None:
            rows += sweep_rows(runs / "stage19_aged_high_phi0.9" / f"s{s}", ctrl, **lab9,
                               placement=s)
    for s in (0, 1, 2):
        lab8 = dict(family="phi0.8_d0.5", phi=0.8, placement=s)
        own = fss.runs_of(runs / "stage18_aged_phi0.8" / f"s{s}")
        rows += sweep_rows(runs / "stage18_aged_phi0.8" / f"s{s}", **lab8)
        if 0.0 in own:
            rows += sweep_rows(runs / "stage18b_aged_high_phi0.8" / f"s{s}", own[0.0], **lab8)
        for d, fam in ((0.1, "stage15c_aged_phi0.9"), (2.0, "stage15_aged_phi0.9")):
            labd = dict(family=f"phi0.9_d{d}", phi=0.9, placement=s)
            own = fss.runs_of(runs / fam / f"d{d}" / f"s{s}")
            rows += sweep_rows(runs / fam / f"d{d}" / f"s{s}", **labd)
            if 0.0 in own:
                rows += sweep_rows(runs / "stage20_aged_high_phi0.9" / f"d{d}" / f"s{s}",
                                   own[0.0], **labd)
    return pl.DataFrame(rows)


# where each family's points are, for their gamma2 (the run's own observables.parquet: the
# paper's excess kurtosis of the droplet speeds over the window's second half, no control)
SOURCES = {
    "phi0.9_d0.5": [("stage8_aged_phi0.9", "s{s}"), ("stage10_bracket_phi0.9", "s{s}"),
                    ("stage12_aged_fss_phi0.9", "L128/s{s}"), ("stage13_named_phi0.9", "s{s}"),
                    ("stage19_aged_high_phi0.9", "s{s}")],
    "phi0.8_d0.5": [("stage18_aged_phi0.8", "s{s}"), ("stage18b_aged_high_phi0.8", "s{s}")],
    "phi0.9_d0.1": [("stage15c_aged_phi0.9", "d0.1/s{s}"),
                    ("stage20_aged_high_phi0.9", "d0.1/s{s}")],
    "phi0.9_d2.0": [("stage15_aged_phi0.9", "d2.0/s{s}"),
                    ("stage20_aged_high_phi0.9", "d2.0/s{s}")],
}


OBS = ["gamma2", "gamma2_vx", "Psi_prime", "Psi_L", "Q_rel"]


def gamma2(runs: Path) -> pl.DataFrame:
    """OBS of every driven point and control of SOURCES, from each run's observables (the first
    run found for a (family, placement, Pe d); the Pe = 0 controls too): gamma2 of |v|, of v_x,
    the lanes' Psi', Psi_L, and the fluid flux over the smooth empty channel's, Q_rel."""
    rows, seen = [], set()
    for fam, where in SOURCES.items():
        for stage, sub in where:
            for s in fss.PLACEMENTS:
                for pe, r in fss.runs_of(runs / stage / sub.format(s=s)).items():
                    f = r / "observables.parquet"
                    cfg = rustdrops.Config.load(r / "config.toml")
                    key = (fam, s, round(pe * cfg.d, 4))
                    if key in seen or not f.is_file():
                        continue
                    seen.add(key)
                    o = pl.read_parquet(f, columns=OBS).row(0, named=True)
                    rows.append(dict(family=fam, placement=s, Pe_d=key[2], **o))
    return pl.DataFrame(rows)


def rest08(runs: Path) -> pl.DataFrame:
    """The aged Phi = 0.8 states (stage 17, Pe = 0): mean mobile V_par (units of V) over the
    last 5e5 of the aging, its largest block of 5e4, and at_rest (|V_par| < fss.STUCK), as
    fss.rest does for Phi = 0.9."""
    rows = []
    for s in (0, 1, 2):
        r = fss.runs_of(runs / "stage17_age_phi0.8" / f"s{s}").get(0.0)
        if r is None or not (r / "final_state.bin").is_file():
            continue
        t, v = velocity(r)
        late = t >= t[-1] - fss.REST
        blk = [float(v[late & (t >= lo) & (t < lo + 5e4)].mean())
               for lo in np.arange(t[-1] - fss.REST, t[-1], 5e4)]
        vm = float(v[late].mean())
        rows.append(dict(placement=s, age_end=fss.RELAX + float(t[-1]), V_last_5e5=vm,
                         max_abs_block=float(np.nanmax(np.abs(blk))),
                         at_rest=abs(vm) < fss.STUCK))
    return pl.DataFrame(rows)


def per_point(b: pl.DataFrame) -> pl.DataFrame:
    out = []
    keys = ["family", "phi", "d", "placement", "Pe_d"]
    for k, g in b.sort("t_lo").group_by(keys, maintain_order=True):
        t, mob = g["t_mid"].to_numpy(), g["mob"].to_numpy()
        half = t >= 0.5 * (t[-1] + 0.5 * BLOCK)
        m2 = float(mob[half].mean())
        sig = 0.1 * k[4]
        out.append(dict(zip(keys, k, strict=True), Pe=float(g["Pe"][0]),
                        t_end=float(g["t_lo"][-1] + BLOCK), mob=m2,
                        alpha=local_exponent(t, mob, 0.5), sigma=sig, gamma=1.5 * m2 * sig))
    p = pl.DataFrame(out).sort(keys)
    return p.with_columns(flowing=pl.col("alpha") < 1.0)


def fit(p: pl.DataFrame, seed: int = 0) -> dict:
    ok = p.filter(pl.col("flowing") & (pl.col("gamma") > 0))
    out: dict = dict(points=p.height, flowing=ok.height, placements=p["placement"].n_unique())
    # the alpha = 1 threshold per placement (fss.crossing), their median (censored: fss)
    xs, br = [], []
    for _, g in p.group_by("placement", maintain_order=True):
        g = g.filter(pl.col("alpha").is_not_nan()).sort("Pe_d")
        x, txt = fss.crossing(g["Pe_d"].to_numpy(), g["alpha"].to_numpy())
        xs.append(x)
        br.append(txt)
    out["sigma_y_alpha"] = 0.1 * fss.censored_median(np.array(xs), br)
    out["brackets_alpha"] = "; ".join(br)
    # the paper's string criterion: where gamma2 falls through 1 (the same rule, per placement)
    xg, bg = [], []
    if "gamma2" in p.columns:
        for _, g in p.group_by("placement", maintain_order=True):
            g = g.filter(pl.col("gamma2").is_not_null()).sort("Pe_d")
            x, txt = fss.crossing(g["Pe_d"].to_numpy(), g["gamma2"].to_numpy())
            xg.append(x)
            bg.append(txt)
    out["Pe_d_gamma2"] = fss.censored_median(np.array(xg), bg) if xg else math.nan
    out["brackets_gamma2"] = "; ".join(bg)
    if ok["Pe_d"].n_unique() < 4:
        return out
    gm, sg = ok["gamma"].to_numpy(), ok["sigma"].to_numpy()
    r = hb_fit(gm, sg)
    out.update(r)
    pred = np.log(r["sigma_y"] + r["K"] * gm ** r["n"])
    out["rms_log"] = float(np.sqrt(np.mean((np.log(sg) - pred) ** 2)))
    out["K_pl"], out["n_pl"] = power_law(gm, sg)
    out["rms_log_pl"] = float(np.sqrt(np.mean(
        (np.log(sg) - np.log(out["K_pl"] * gm ** out["n_pl"])) ** 2)))
    out["sigma_min_flowing"] = float(sg.min())
    out["sigma_max_at_rest"] = float(p.filter(~pl.col("flowing"))["sigma"].max() or math.nan)
    seeds = sorted(set(ok["placement"].to_list()))
    if len(seeds) > 1:
        rng = np.random.default_rng(seed)
        boot = []
        for _ in range(N_BOOT):
            pick = rng.choice(seeds, size=len(seeds), replace=True)
            bb = pl.concat([ok.filter(pl.col("placement") == s) for s in pick])
            if bb["Pe_d"].n_unique() < 4:
                continue
            boot.append(hb_fit(bb["gamma"].to_numpy(), bb["sigma"].to_numpy()))
        for k in ("sigma_y", "K", "n"):
            v = np.array([x[k] for x in boot])
            out[f"{k}_err"] = float(np.nanstd(v))
        out["boot"] = len(boot)
    return out


def over_placements(each: pl.DataFrame) -> pl.DataFrame:
    """Mean +- standard error and median over the placements of each family's per-placement
    fits (the alpha = 1 threshold's median over all placements is the family row's)."""
    rows = []
    for (f,), g in each.group_by(["family"], maintain_order=True):
        g = g.filter(pl.col("n").is_not_null()) if "n" in g.columns else g.clear()
        row: dict = dict(family=f, fitted=g.height)
        for k in ("sigma_y", "n", "K", "rms_log"):
            v = g[k].drop_nulls().drop_nans().to_numpy() if g.height else np.array([])
            row[k] = float(v.mean()) if len(v) else math.nan
            row[f"{k}_se"] = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else math.nan
            row[f"{k}_median"] = float(np.median(v)) if len(v) else math.nan
        rows.append(row)
    return pl.DataFrame(rows)


def plot(p: pl.DataFrame, fits: pl.DataFrame, path: Path) -> None:
    fams = p["family"].unique(maintain_order=True).to_list()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.3))
    for i, fam in enumerate(fams):
        g = p.filter(pl.col("family") == fam)
        c = f"C{i}"
        for flowing, fill in ((True, "full"), (False, "none")):
            h = g.filter(pl.col("flowing") == flowing)
            ax[0].loglog(h["gamma"].clip(1e-6), h["sigma"], "o", color=c, fillstyle=fill,
                         ms=4, label=fam if flowing else None)
        ax[1].semilogx(g["Pe_d"], g["mob"], "o", color=c, ms=4, label=fam)
        for flowing, fill in ((True, "full"), (False, "none")):
            h = g.filter(pl.col("flowing") == flowing)
            ax[2].semilogy(h["Q_rough"], h["sigma"], "o", color=c, fillstyle=fill, ms=4,
                           label=fam if flowing else None)
        f = fits.filter(pl.col("family") == fam)
        if f.height and "n" in f.columns:
            for r in f.iter_rows(named=True):
                if r["n"] is None or math.isnan(r["n"]):
                    continue
                gl = np.logspace(-4, 0.5, 60)
                ax[0].plot(gl, r["sigma_y"] + r["K"] * gl ** r["n"], "-", color=c, lw=0.6)
    gl = np.logspace(-4, 0.5, 10)
    ax[0].plot(gl, gl, "k:", lw=0.8, label="the solvent alone")
    ax[0].set(xlabel="gamma_w eta R / sigma (6 dV / L, second half of the window)",
              ylabel="sigma_w R / sigma = 0.1 Pe d")
    ax[0].set_title("filled: flowing (alpha < 1), open: creeping to rest; lines: HB fit per "
                    "placement", fontsize=8)
    ax[1].axhline(0, color="k", lw=0.5)
    ax[1].set(xlabel="Pe d", ylabel="drive-driven mobility dV / (Pe V), second half")
    ax[2].set(xlabel="Q / Q0 (the fluid's flux over the rough empty channel's)",
              ylabel="sigma_w R / sigma", xlim=(-0.1, 1.0))
    ax[2].axvline(0, color="k", lw=0.5)
    for a in ax:
        a.legend(fontsize=7)
    fig.suptitle("aged packings at L = 128, rough walls, stokes eta = 680", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    ap.add_argument("--kept", default=str(HERE / "results" / "fixed"),
                    help="the tables written before (hb_aged.parquet, hb_aged.md), for what the "
                    "runs here do not cover")
    a = ap.parse_args()
    kdir = Path(a.kept)
    # read before anything is written (--kept may be --out)
    kp = (pl.read_parquet(kdir / "hb_aged.parquet") if (kdir / "hb_aged.parquet").is_file()
          else None)
    kctrl = md_table(kdir / "hb_aged.md", CONTROLS_HEAD)
    krest = md_table(kdir / "hb_aged.md", REST08_HEAD)
    b = collect(Path(a.runs))
    p = pl.DataFrame()
    controls = pl.DataFrame()
    if not b.is_empty():
        p = per_point(b)
        g2 = gamma2(Path(a.runs))
        controls = g2.filter(pl.col("Pe_d") == 0.0).drop("Pe_d", "Q_rel")
        # the fluid's flux over the rough empty channel's (0.902 of the smooth one's at L = 128,
        # section 3.1), the Q/Q0; the control's own flux is not subtracted (Q_rel is
        # relative to the drive's, undefined at Pe = 0; the aged states at rest push the fluid
        # at a few % of the smallest drive, section 8.5)
        p = p.join(g2, on=PKEYS, how="left").with_columns(Q_rough=pl.col("Q_rel") / 0.902)
    p = merge(p, kp, PKEYS).sort(["family", "placement", "Pe_d"])
    if p.is_empty():
        print(f"no driven aged runs under {a.runs}, and no {kdir / 'hb_aged.parquet'}")
        return
    order = {f: i for i, f in enumerate(SOURCES)}
    controls = merge(controls, kctrl, ["family", "placement"]).with_columns(
        pl.col("placement").cast(pl.Int64))
    controls = controls.sort(pl.col("family").replace_strict(order, default=len(order)),
                             "placement")
    r08 = merge(rest08(Path(a.runs)), krest, ["placement"])
    if not r08.is_empty():
        r08 = r08.with_columns(pl.col("placement").cast(pl.Int64)).sort("placement")
    fits = pl.DataFrame([dict(family=f, placement="all", **fit(g)) for (f,), g in
                         p.group_by(["family"], maintain_order=True)], infer_schema_length=None)
    each = pl.DataFrame([dict(family=f, placement=str(s), **fit(g)) for (f, s), g in
                         p.group_by(["family", "placement"], maintain_order=True)],
                        infer_schema_length=None)
    spread = over_placements(each)
    Path(a.out).mkdir(parents=True, exist_ok=True)
    p.write_parquet(Path(a.out) / "hb_aged.parquet")
    # one row per point for `rustdrops phase-diagram` (seed = placement; V_drive: the
    # drive-driven V_par of the second half, units of V)
    p.with_columns(seed=pl.col("placement"), V_drive=pl.col("mob") * pl.col("Pe")).write_parquet(
        Path(a.out) / "hb_aged_points.parquet")
    pl.concat([fits, each], how="diagonal_relaxed").drop("boot", strict=False).write_csv(
        Path(a.out) / "hb_aged_fits.csv")
    plot(p, each, DOCS / "yielding_hb.png")
    with markdown():
        print("## per point: second half of each window (sigma, gamma in sigma/R and "
              "sigma/(eta R))")
        print(p)
        print(f"\n## Herschel-Bulkley fits over the flowing points (bootstrap over placements, "
              f"{N_BOOT} draws) and the alpha = 1 threshold")
        print(fits)
        print("\n## the same per placement (each placement's own yield stress)")
        print(each.drop([c for c in each.columns if c.endswith("_err") or c == "boot"]))
        print("\n## per family over the placements with an HB fit: mean +- standard error")
        print(spread)
        print("\n" + REST08_HEAD + ": the last 5e5 at Pe = 0 (V_par in units of V; "
              f"at_rest: |V_par| < {fss.STUCK:g})")
        print(r08)
        print("\n" + CONTROLS_HEAD + " (the aged states at rest): gamma2, lanes")
        print(controls)


if __name__ == "__main__":
    main()
