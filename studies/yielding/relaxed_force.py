"""The issue's relaxation criterion on every shared relaxation of the study (issue 13;
docs/yielding.md, section 8): the mobile droplets' net x-force on the fluid in the relaxed
state (``Simulation.net_force()``, the push the asperities and walls must take), against the
force the smallest drive of its sweep puts on the fluid, G_min L Lx. The issue asks for
|F_x| <= 1 % of it before the drive starts.

    python studies/yielding/relaxed_force.py > studies/yielding/results/relaxed_force.md

Also the relaxed state's effective packing (issue 13, "Packing"), over the area the frozen
asperities leave free (scenes.py: L Lx - 2 x 104 sites; L Lx with smooth walls), of the
mobile droplets: ``area_eff`` the sites with phi > phi0/2, ``body_eff`` sum(phi^2)/phi0^2, and
``vapour`` the mass fraction at phi <= 0.1 phi0 (as packing.py).

Reads runs/<family>/<seed dir>/_relaxed/*.bin with the sweep.toml beside it (a few seconds:
one solve per state, nothing is stepped).
"""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path

import numpy as np
import polars as pl
import rustdrops
import scenes
from analyse import markdown, phi_of
from rustdrops.sweep import SweepSpec, expand, relax_config, relax_key, worker_config

HERE = Path(__file__).parent
PHI0 = 2.0


def packing(sim: rustdrops.Simulation, frozen: list[int]) -> dict[str, float]:
    f = sim.fields()
    mob = np.delete(f, frozen, axis=0)
    cfg = sim.config
    free = cfg.L * cfg.Lx_ - scenes.A_OBST * len(frozen)
    mass = mob.sum()
    return dict(N_mobile=int(mob.shape[0]),
                area_eff=float((mob > PHI0 / 2).sum() / free),
                body_eff=float((mob**2).sum() / PHI0**2 / free),
                vapour=float(mob[mob <= 0.1 * PHI0].sum() / mass))


def rows(root: Path) -> list[dict]:
    out = []
    for sweep_file in sorted(root.rglob("sweep.toml")):
        rel = sweep_file.parent / "_relaxed"
        if not rel.is_dir():
            continue
        spec = SweepSpec.load(sweep_file)
        by_name: dict[str, list[rustdrops.Config]] = {}
        for p in expand(spec):
            cfg = worker_config(spec, p)
            name = hashlib.sha256(relax_key(cfg).encode()).hexdigest()[:16]
            by_name.setdefault(name, []).append(cfg)
        for f in sorted(rel.glob("*.bin")):
            cfgs = by_name.get(f.stem)
            if not cfgs:
                continue
            rc = relax_config(cfgs[0])
            sim = rustdrops.Simulation(rc)
            sim.load_relaxed(f.read_bytes())
            fx, fy = sim.net_force() or (float("nan"), float("nan"))
            pe_min = min(c.Pe for c in cfgs if c.Pe > 0)
            g_min = float(cfgs[0].replace(Pe=pe_min).derived["G"])
            drive = g_min * rc.L * rc.Lx_
            fam = str(sweep_file.parent.relative_to(root))
            out.append(dict(family=fam, Phi=phi_of(fam, rc), seed=rc.seed, t_relax=rc.t_relax,
                            Pe_min=pe_min, Pe_min_d=pe_min * rc.d, F_x=fx, F_y=fy,
                            drive_min=drive, F_x_over_drive=fx / drive,
                            criterion_met=abs(fx) <= 0.01 * drive,
                            # mean_force = "auto": without frozen droplets the solve removes
                            # it (a lattice residual, nothing takes it)
                            push_kept=bool(rc.frozen) and rc.mean_force != "remove",
                            **packing(sim, list(rc.frozen))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results"))
    a = ap.parse_args()
    t = pl.DataFrame(rows(Path(a.runs)))
    if t.is_empty():
        print(f"no shared relaxation under {a.runs}")
        return
    Path(a.out).mkdir(parents=True, exist_ok=True)
    t.write_parquet(Path(a.out) / "relaxed_force.parquet")
    with markdown(width=200):
        print("## net x-force of the relaxed state against the smallest drive's G L Lx")
        print(t)


if __name__ == "__main__":
    main()
