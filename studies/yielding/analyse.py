"""The yielding study's per-point table (issue 13; docs/yielding.md, section 4): every finished
point of studies/yielding/runs/<family>/..., measured against its Pe = 0 control over the same
window, with the two halves of that window and the seed scatter.

    python studies/yielding/analyse.py                    # every family found under runs/
    python studies/yielding/analyse.py --runs DIR --out studies/yielding/results

Per point (window W = [t_sim/2, t_sim], the default steady state of `analyze`; halves W1, W2):

* ``V_par``: the mobile droplets' mean v_x / V over W (timeseries.parquet, frozen droplets left
  out by `analyze`); ``V_ctrl``: the same of the Pe = 0 control (the same placement, d,
  packing, flow, eta and seed, relaxed to the same bytes) over the *same* W; ``dV = V_par -
  V_ctrl``, the drive-driven part, and ``dV_h1``, ``dV_h2`` over the halves; ``mobility =
  dV / Pe`` (1 for droplets carried at the centreline speed, ~2/3 for the mean of Poiseuille).
* ``Q``: the fluid's flux sum_y u_x over W (profiles.parquet), minus the control's (``dQ``),
  over the empty channel's flux at the same drive: ``dQ_rel`` against the smooth channel Q0
  (analytic), ``dQ_rough`` against the rough one (Q0 x Q_ROUGH, asperities.txt; smooth walls:
  = dQ_rel). Under flow = "imposed" the fluid is the imposed flow: no Q columns.
* ``sigma_w = G L / 2``: the wall stress of the drive (the empty channel's), the flow curve's
  stress axis; ``gamma_w = 6 dQ / L^2``: the Newtonian-equivalent wall shear rate of the flux.
* ``dx_drive = dV V t_sim``: how far (lattice sites) the drive moved the mobile droplets on
  average over the whole run, and ``strain = 3 dx_drive / L``: the shear strain it puts across
  the channel (a parabolic profile moves its centre 1.5x the mean, over the half width L/2).
  A solid below its yield stress also moves at first, until it has loaded elastically to a
  strain of order its yield strain (a few per cent for emulsions): a steady mobility means
  flow only where the strain is well beyond that.
* ``gamma2`` (the speeds' excess kurtosis over W, mobile droplets) and over the halves, from
  trajectory.parquet; ``Psi_L``, ``Psi_prime``: the lane order parameters of `analyze`
  (observables.parquet; the same window W, mobile droplets).

Across seeds (table ``summary``): mean and standard error of dV/Pe, dQ_rough, gamma2 per
(family, d, Pe), and ``halves_ok``: every seed's |dV_h1 - dV_h2| within 2 standard errors of
the seed scatter of dV (with one seed: unknown).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import rustdrops
from rustdrops.observables import empty_channel_profile, excess_kurtosis

HERE = Path(__file__).parent
Q_ROUGH = {128: 0.9021, 96: 0.876, 64: 0.829}  # asperities.txt: one half disc per wall, Lx = 128


def markdown(rows: int = 100, width: int = 250) -> pl.Config:
    """The study's printed tables: Markdown, no shape or dtype lines, 4 decimals."""
    return pl.Config(tbl_rows=rows, tbl_cols=30, tbl_width_chars=width, float_precision=4,
                     tbl_formatting="MARKDOWN", tbl_hide_dataframe_shape=True,
                     tbl_hide_column_data_types=True, fmt_str_lengths=80)


def finished_points(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob("observables.parquet"))


def _key(cfg: rustdrops.Config) -> tuple[Any, ...]:
    """What a point shares with its Pe = 0 control."""
    return (cfg.L, cfg.Lx_, round(cfg.d, 9), round(cfg.packing_fraction, 9), cfg.seed, cfg.flow,
            round(cfg.eta, 6), tuple(map(tuple, cfg.centers or ())), tuple(cfg.frozen or ()),
            cfg.numerics, cfg.t_relax)


def q0_rough(cfg: rustdrops.Config) -> float:
    """The rough empty channel's flux at cfg's drive (the smooth one's times Q_ROUGH)."""
    return float(empty_channel_profile(cfg).sum()) * Q_ROUGH.get(cfg.L, math.nan)


def _window(t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    return (t >= lo) & (t <= hi)


class Run:
    def __init__(self, d: Path) -> None:
        self.dir = d
        self.cfg = rustdrops.Config.load(d / "config.toml")
        ts = pl.read_parquet(d / "timeseries.parquet", columns=["t", "V_par"])
        self.t, self.vpar = ts["t"].to_numpy(), ts["V_par"].to_numpy()
        ob = pl.read_parquet(d / "observables.parquet", columns=["Psi_L", "Psi_prime", "V_unit"])
        self.lanes = (float(ob["Psi_L"][0]), float(ob["Psi_prime"][0]))
        self.v_unit = float(ob["V_unit"][0])
        self.flux: tuple[np.ndarray, np.ndarray] | None = None
        prof = d / "profiles.parquet"
        if self.cfg.flow != "imposed" and prof.is_file():
            p = pl.read_parquet(prof, columns=["t", "u_fluid"]).group_by("t").agg(
                pl.col("u_fluid").sum()).sort("t")
            self.flux = (p["t"].to_numpy(), p["u_fluid"].to_numpy())

    def v_mean(self, lo: float, hi: float) -> float:
        m = _window(self.t, lo, hi)
        return float(self.vpar[m].mean()) if m.any() else math.nan

    def q_mean(self, lo: float, hi: float) -> float:
        if self.flux is None:
            return math.nan
        m = _window(self.flux[0], lo, hi)
        return float(self.flux[1][m].mean()) if m.any() else math.nan

    def gamma2(self, windows: list[tuple[float, float]]) -> list[float]:
        """The mobile droplets' speed kurtosis over each window (the trajectory read once)."""
        tr = pl.read_parquet(self.dir / "trajectory.parquet", columns=["t", "droplet", "vx", "vy"])
        tr = tr.filter(~pl.col("droplet").is_in(list(self.cfg.frozen or ())))
        t = tr["t"].to_numpy()
        speed = np.hypot(tr["vx"].to_numpy(), tr["vy"].to_numpy())
        out = []
        for lo, hi in windows:
            v = speed[_window(t, lo, hi)]
            out.append(excess_kurtosis(v) if v.size > 3 else math.nan)
        return out


def phi_of(family: str, cfg: Any) -> float:
    """The nominal packing: the family's ``phi<value>`` (rough families above 0.91, which the
    engine cannot carry as a label), else the config's packing_fraction."""
    m = re.search(r"_phi([0-9]+(?:\.[0-9]+)?)", family)
    return float(m.group(1)) if m else float(cfg.packing_fraction)


def family_of(run_dir: Path, root: Path) -> str:
    rel = run_dir.relative_to(root).parts
    return rel[0]


def sweep_of(run_dir: Path, root: Path) -> tuple[str, ...]:
    """The sweep directory a run belongs to (family/placement)."""
    return run_dir.relative_to(root).parts[:2]


def control_of(r: Run, controls: dict[tuple[Any, ...], list[Run]], root: Path) -> Run | None:
    """The point's Pe = 0 control: the one of its own sweep (the same start: relaxation or
    ``start_from`` state) if there is one, else one of another sweep with the same config
    (stage 1 kept its controls in their own directories) covering the point's window."""
    cands = [c for c in controls.get(_key(r.cfg), []) if c.cfg.t_sim >= r.cfg.t_sim]
    own = [c for c in cands if sweep_of(c.dir, root) == sweep_of(r.dir, root)]
    return (own or cands or [None])[0]


def analyse(root: Path) -> tuple[pl.DataFrame, pl.DataFrame]:
    points: list[Run] = []
    controls: dict[tuple[Any, ...], list[Run]] = {}
    fam: dict[Path, str] = {}
    for d in finished_points(root):
        r = Run(d)
        fam[d] = family_of(d, root)
        if r.cfg.Pe == 0.0:
            controls.setdefault(_key(r.cfg), []).append(r)
        else:
            points.append(r)
    rows: list[dict[str, Any]] = []
    for r in points:
        cfg = r.cfg
        T = cfg.t_sim
        lo, mid, hi = T / 2, 3 * T / 4, T
        c = control_of(r, controls, root)
        covered = c is not None
        v = [r.v_mean(lo, hi), r.v_mean(lo, mid), r.v_mean(mid, hi)]
        vc = [c.v_mean(lo, hi), c.v_mean(lo, mid), c.v_mean(mid, hi)] if covered else [math.nan] * 3
        q = [r.q_mean(lo, hi), r.q_mean(lo, mid), r.q_mean(mid, hi)]
        qc = [c.q_mean(lo, hi), c.q_mean(lo, mid), c.q_mean(mid, hi)] if covered else [math.nan] * 3
        q0 = float(empty_channel_profile(cfg).sum())
        rough = len(cfg.frozen or ()) > 0
        q0r = q0 * (Q_ROUGH.get(cfg.L, math.nan) if rough else 1.0)
        G = float(cfg.derived["G"]) if cfg.flow != "imposed" else math.nan
        dq = q[0] - qc[0]
        rows.append(dict(
            family=fam[r.dir], walls="rough" if rough else "smooth", flow=cfg.flow, eta=cfg.eta,
            Phi=phi_of(fam[r.dir], cfg), L=cfg.L, d=cfg.d, Pe=cfg.Pe, Pe_d=cfg.Pe * cfg.d,
            seed=cfg.seed, t_sim=T, control=str(c.dir) if covered else "",
            V_par=v[0], V_ctrl=vc[0], dV=v[0] - vc[0], dV_h1=v[1] - vc[1], dV_h2=v[2] - vc[2],
            mobility=(v[0] - vc[0]) / cfg.Pe, mobility_raw=v[0] / cfg.Pe,
            Q=q[0], Q_ctrl=qc[0], dQ_rel=dq / q0, dQ_rough=dq / q0r,
            dQ_rough_h1=(q[1] - qc[1]) / q0r, dQ_rough_h2=(q[2] - qc[2]) / q0r,
            sigma_w=G * cfg.L / 2, gamma_w=6 * dq / cfg.L**2,
            Psi_L=r.lanes[0], Psi_prime=r.lanes[1],
            dx_drive=(v[0] - vc[0]) * r.v_unit * T,
            strain=3 * (v[0] - vc[0]) * r.v_unit * T / cfg.L,
            **dict(zip(("gamma2", "gamma2_h1", "gamma2_h2"),
                       r.gamma2([(lo, hi), (lo, mid), (mid, hi)]), strict=True)),
            path=str(r.dir)))
    table = pl.DataFrame(rows) if rows else pl.DataFrame()
    if table.is_empty():
        return table, table
    keys = ["family", "walls", "flow", "eta", "Phi", "L", "d", "Pe", "Pe_d"]
    summary = table.group_by(keys).agg(
        pl.len().alias("seeds"),
        pl.col("mobility").mean().alias("mobility"),
        (pl.col("mobility").std() / pl.len().sqrt()).alias("mobility_err"),
        pl.col("mobility_raw").mean().alias("mobility_raw"),
        pl.col("dQ_rough").mean().alias("dQ_rough"),
        (pl.col("dQ_rough").std() / pl.len().sqrt()).alias("dQ_rough_err"),
        pl.col("gamma2").mean().alias("gamma2"),
        (pl.col("gamma2").std() / pl.len().sqrt()).alias("gamma2_err"),
        pl.col("Psi_L").mean().alias("Psi_L"),
        (pl.col("Psi_L").std() / pl.len().sqrt()).alias("Psi_L_err"),
        pl.col("Psi_prime").mean().alias("Psi_prime"),
        (pl.col("Psi_prime").std() / pl.len().sqrt()).alias("Psi_prime_err"),
        pl.col("dV").std().alias("dV_seed_std"),
        (pl.col("dV_h1") - pl.col("dV_h2")).abs().max().alias("dV_halves_maxdiff"),
        pl.col("strain").mean().alias("strain"),
    ).with_columns(
        pl.when(pl.col("seeds") > 1)
        .then(pl.col("dV_halves_maxdiff") <= 2 * pl.col("dV_seed_std"))
        .otherwise(None).alias("halves_ok")
    ).sort(keys)
    return table, summary


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results"))
    args = ap.parse_args()
    table, summary = analyse(Path(args.runs))
    if table.is_empty():
        print(f"no finished point under {args.runs}")
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table.write_parquet(out / "points.parquet")
    summary.write_parquet(out / "summary.parquet")
    with markdown(rows=200):
        print("## per point (window: the second half of t_sim; d = point - Pe = 0 control)")
        print(table.select("family", "L", "d", "Pe_d", "seed", "t_sim", "V_par", "V_ctrl", "dV",
                           "dV_h1", "dV_h2", "mobility", "dQ_rough", "dQ_rough_h1",
                           "dQ_rough_h2", "sigma_w", "strain", "gamma2", "gamma2_h1",
                           "gamma2_h2"))
        print("\n## over seeds (mean, standard error)")
        print(summary.drop("walls", "flow", "eta"))


if __name__ == "__main__":
    main()
