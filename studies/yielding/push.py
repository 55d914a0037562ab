"""The push of the packing on the asperities with the fixed engine (docs/yielding.md, section
8.4): the mobile droplets' net x-force on the fluid (``Simulation.net_force()``; with the
momentum-conserving overlap forces it is exactly the frozen droplets' reaction on them), in
each stage-4/5 placement's shared relaxed state (t_relax = 5e5) and in every finished point's
final state (``final_state.bin``, at t_relax + t_sim + 1):

* at Pe = 0 (the controls) it is the relaxation criterion of issue 13 along the run: the push
  over the smallest drive's force G_min L Lx (Pe d = 0.05), which the issue wants <= 1 %;
* under a drive, ``push_over_drive`` = F_x / (G L Lx): the asperities hold the packing back,
  so F_x < 0, and -F_x / (G L Lx) is the share of the drive's force on the fluid that the
  packing passes on to the asperities (a solid held by them would take nearly all of it, the
  rest being the fluid's own wall friction; a suspension flowing past them less).

    python studies/yielding/push.py --out studies/yielding/results/fixed \
        > studies/yielding/results/fixed/push.md

Between the states, the controls' fluid flux: at Pe = 0 the fluid is driven by the push
alone, so ``control_flux`` gives each control's flux Q(t) over blocks of 5e4 in units of the
rough empty channel's flux at the smallest drive (``Q_over_Q0min``: the push as a fraction of
that drive, had it acted as the drive does, uniformly): the criterion's history, every sample.

A few seconds per state (one diagnostic solve each, nothing is stepped).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import polars as pl
import rustdrops
from analyse import Run, family_of, markdown, q0_rough

HERE = Path(__file__).parent
FAMILIES = ("stage4_", "stage5_")
BLOCK = 5e4


def control_flux(runs: Path) -> list[dict]:
    out = []
    for cfg_file in sorted(runs.glob("*/s*/d=*/Pe=0.0/seed=*/t_sim=*/config.toml")):
        fam = family_of(cfg_file.parent, runs)
        if not fam.startswith(FAMILIES) or not (cfg_file.parent / "observables.parquet").is_file():
            continue
        r = Run(cfg_file.parent)
        if r.flux is None:
            continue
        cmin = r.cfg.replace(Pe=0.05 / r.cfg.d)
        q0min = q0_rough(cmin)
        t, q = r.flux
        for lo in np.arange(0.0, r.cfg.t_sim, BLOCK):
            m = (t >= lo) & (t < lo + BLOCK)
            if m.any():
                out.append(dict(family=fam, seed=r.cfg.seed, t_lo=float(lo),
                                Q_over_Q0min=float(q[m].mean() / q0min)))
    return out


def _push(cfg: rustdrops.Config, data: bytes, relaxed: bool) -> float:
    sim = rustdrops.Simulation(cfg.replace(threads=1))
    (sim.load_relaxed if relaxed else sim.load_state)(data)
    return float(sim.net_force()[0])


def rows(runs: Path) -> list[dict]:
    out = []
    for cfg_file in sorted(runs.glob("*/s*/d=*/Pe=*/seed=*/t_sim=*/config.toml")):
        run_dir = cfg_file.parent
        fam = family_of(run_dir, runs)
        if not fam.startswith(FAMILIES):
            continue
        cfg = rustdrops.Config.load(cfg_file)
        g_min = float(cfg.replace(Pe=0.05 / cfg.d).derived["G"])
        drive_min = g_min * cfg.L * cfg.Lx_
        drive = float(cfg.derived["G"]) * cfg.L * cfg.Lx_
        base = dict(family=fam, seed=cfg.seed, Pe=cfg.Pe, Pe_d=cfg.Pe * cfg.d)
        relaxed = sorted((run_dir.parents[3] / "_relaxed").glob("*.bin"))
        if relaxed and cfg.Pe == 0.0:
            f = _push(cfg, relaxed[0].read_bytes(), True)
            out.append(dict(base, state="relaxed", t=0.0, push=f,
                            push_over_drive_min=f / drive_min, push_over_drive=float("nan")))
        final = run_dir / "final_state.bin"
        if final.is_file():
            f = _push(cfg, rustdrops.read_state(final), False)
            out.append(dict(base, state="final", t=float(cfg.t_sim + 1), push=f,
                            push_over_drive_min=f / drive_min,
                            push_over_drive=f / drive if drive > 0 else float("nan")))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results" / "fixed"))
    a = ap.parse_args()
    t = pl.DataFrame(rows(Path(a.runs)))
    if t.is_empty():
        print(f"no stage-4/5 state under {a.runs}")
        return
    t = t.sort("family", "seed", "Pe", "t")
    Path(a.out).mkdir(parents=True, exist_ok=True)
    t.write_parquet(Path(a.out) / "push.parquet")
    with markdown(width=220):
        print(f"## the packing's push on the asperities (rustdrops {rustdrops.__version__}); t: "
              "flow time after the 5e5 relaxation")
        print(t)
        cf = pl.DataFrame(control_flux(Path(a.runs)))
        if not cf.is_empty():
            cf.write_parquet(Path(a.out) / "control_flux.parquet")
            print("\n## the controls' fluid flux over blocks of 5e4 / the smallest drive's empty "
                  "rough-channel flux (mean, s.d. and extremes over the blocks; last block)")
            print(cf.sort("t_lo").group_by("family", "seed", maintain_order=True).agg(
                pl.len().alias("blocks"), pl.col("Q_over_Q0min").mean().alias("mean"),
                pl.col("Q_over_Q0min").std().alias("sd"),
                pl.col("Q_over_Q0min").min().alias("min"),
                pl.col("Q_over_Q0min").max().alias("max"),
                pl.col("Q_over_Q0min").last().alias("last")).sort("family", "seed"))


if __name__ == "__main__":
    main()
