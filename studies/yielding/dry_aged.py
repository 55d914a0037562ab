"""The dry model on the aged rough scenes (issue 13, item 2's dry column; docs/yielding.md,
section 8.11): stage 22 loads the three aged d = 0.5, Phi = 0.9 states (the same as stages 8-19
drive with the fluid on) into the paper's model (flow = "imposed": no fluid response) and
drives them at Pe d = 0.05, 0.2, 0.8, 3.2 beside a Pe = 0 control for 2e5.

Section 9.1a's symmetry: under Cahn-Hilliard each droplet's centre moves with its own
phi-weighted imposed flow whatever its neighbours, frozen or not, so no drive can leave a
mobile droplet at rest. Per point, from each run's observables (the second half of its window):
``V_par`` (units of V), the control's, their difference ``V_drive`` and the mobility
``V_drive / Pe``; gamma2, Psi', Psi_L. Beside it, the same aged state with the fluid on
(hb_aged.parquet: ``mob_stokes``, the drive-driven mobility over the same second half of its
own 4e5 or 2e5 window, and ``alpha_stokes``; > 1: creeping to rest).

    python studies/yielding/dry_aged.py > studies/yielding/results/fixed/dry_aged.md
        # + results/fixed/dry_aged_points.parquet (one row per driven point)
    rustdrops phase-diagram studies/yielding/results/fixed/dry_aged_points.parquet \\
        --out /tmp/pd_dry   # the paper's criteria: <V_par> = 2.5e-3 (here V_drive), gamma2 = 1

What the runs on this checkout do not cover is kept from dry_aged_points.parquet (kept.py).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import polars as pl
import rustdrops
from analyse import markdown
from fss import runs_of
from kept import merge

HERE = Path(__file__).parent
FAM = "stage22_aged_dry_phi0.9"
OBS = ["V_par", "gamma2", "gamma2_vx", "Psi_prime", "Psi_L"]
KEYS = ["placement", "Pe_d"]


def points(runs: Path) -> pl.DataFrame:
    rows = []
    for s in (0, 1, 2):
        by = {pe: r for pe, r in runs_of(runs / FAM / f"s{s}").items()
              if (r / "observables.parquet").is_file()}
        if 0.0 not in by:
            continue
        c = pl.read_parquet(by[0.0] / "observables.parquet", columns=OBS).row(0, named=True)
        for pe, r in sorted(by.items()):
            if pe == 0.0:
                continue
            cfg = rustdrops.Config.load(r / "config.toml")
            o = pl.read_parquet(r / "observables.parquet", columns=OBS).row(0, named=True)
            rows.append(dict(placement=s, seed=s, d=cfg.d, L=cfg.L, Pe=pe,
                             Pe_d=round(pe * cfg.d, 4), t_sim=cfg.t_sim, **o,
                             V_par_control=c["V_par"], gamma2_control=c["gamma2"],
                             V_drive=o["V_par"] - c["V_par"],
                             mobility=(o["V_par"] - c["V_par"]) / pe))
    return pl.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    ap.add_argument("--kept", default=str(HERE / "results" / "fixed"))
    a = ap.parse_args()
    out, kdir = Path(a.out), Path(a.kept)
    kf = kdir / "dry_aged_points.parquet"
    p = merge(points(Path(a.runs)), pl.read_parquet(kf) if kf.is_file() else None, KEYS)
    if p.is_empty():
        print(f"no stage 22 runs under {a.runs}")
        return
    p = p.sort(["Pe_d", "placement"])
    out.mkdir(parents=True, exist_ok=True)
    # for `rustdrops phase-diagram`: the yield observable is the drive-driven V_par
    p.with_columns(V_par_raw=pl.col("V_par"), V_par=pl.col("V_drive")).write_parquet(
        out / "dry_aged_points.parquet")
    hb = HERE / "results" / "fixed" / "hb_aged.parquet"
    wet = (pl.read_parquet(hb).filter(pl.col("family") == "phi0.9_d0.5").select(
        "placement", "Pe_d", mob_stokes="mob", alpha_stokes="alpha") if hb.is_file()
        else pl.DataFrame(schema={"placement": pl.Int64, "Pe_d": pl.Float64}))
    t = p.join(wet, on=KEYS, how="left")
    agg = t.group_by("Pe_d").agg(
        pl.len().alias("n"), *[pl.col(c).mean().alias(c) for c in ("mobility", "gamma2",
                                                                   "Psi_prime", "Psi_L")],
        (pl.col("mobility").std() / pl.len().sqrt()).alias("mobility_se"),
        pl.col("mob_stokes").mean().alias("mob_stokes"),
        pl.col("alpha_stokes").mean().alias("alpha_stokes")).sort("Pe_d")
    with markdown():
        print("## per point (second half of 2e5; V in units of V; mobility = V_drive / Pe); "
              "mob_stokes, alpha_stokes: the same state and drive with the fluid on "
              "(hb_aged.parquet)")
        print(t.select("placement", "Pe_d", "V_par", "V_par_control", "V_drive", "mobility",
                       "gamma2", "gamma2_control", "Psi_prime", "Psi_L", "mob_stokes",
                       "alpha_stokes"))
        print("\n## per Pe d: mean over the placements (mobility +- standard error)")
        print(agg)


if __name__ == "__main__":
    main()
