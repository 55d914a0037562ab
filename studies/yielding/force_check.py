"""Newton's third law on the yielding study's packings (docs/yielding.md, section 8.3;
docs/hydrodynamics.md, "Known limits"): the droplets' net x-force on the fluid, with the frozen
asperities as obstacles (the push they take) and with every droplet counted as mobile (where no
x-force can act: the walls are flat in x), from the engine and from the fields in NumPy in two
forms of the overlap force:

* ``old``: the site force -phi_i d_x (2 eps phi_i (h - phi_i^2)) summed (the engine's net force
  before the fix: its own terms' net was removed, the overlap's kept);
* ``pair``: -eps sum phi_i^2 d_x (h - phi_i^2), whose pairs cancel exactly (the engine's now).

    python studies/yielding/force_check.py > studies/yielding/results/force_check.md

States: each stage-3 placement's shared relaxed state (runs/stage3_rough_stokes_phi0.9/s*/
_relaxed/) and the Pe d = 0.2 states kept at t = 3.6e6 (runs/_kept/, keep_checkpoints.sh). The
drive of Pe d = 0.2 is G L Lx = 0.085. A few seconds per state (one diagnostic solve each).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import polars as pl
import rustdrops
from analyse import markdown

HERE = Path(__file__).parent


def unfreeze(state: bytes, n: int, w: int, h: int) -> bytes:
    """The same state with every droplet mobile (the per-box frozen flag of the state format:
    origin x, origin y (8 bytes each), frozen (1), then the w x h field)."""
    b = bytearray(state)
    head = 16 + int.from_bytes(b[8:16], "little")
    for i in range(n):
        b[head + i * (17 + 8 * w * h) + 16] = 0
    return bytes(b)


def _dx(a: np.ndarray) -> np.ndarray:
    return 0.5 * (np.roll(a, -1, -1) - np.roll(a, 1, -1))


def numpy_forces(phi: np.ndarray, eps: float, which: list[int]) -> tuple[float, float]:
    """(old, pair) net x-force of the droplets ``which`` on the global grid."""
    h = (phi**2).sum(axis=0)
    old = pair = 0.0
    for i in which:
        p = phi[i]
        g = h - p * p
        old -= float((p * _dx(2 * eps * p * g)).sum())
        pair -= float(eps * (p * p * _dx(g)).sum())
    return old, pair


def rows(runs: Path) -> list[dict]:
    out = []
    base = runs / "stage3_rough_stokes_phi0.9"
    for s in (0, 1, 2):
        pts = sorted((base / f"s{s}").glob("d=0.5/Pe=0.4/seed=*/t_sim=*/config.toml"))
        if not pts:
            continue
        cfg = rustdrops.Config.load(pts[0]).replace(threads=1)
        states = [("relaxed", f.read_bytes(), True)
                  for f in (base / f"s{s}" / "_relaxed").glob("*.bin")]
        kept = runs / "_kept" / f"stage3_phi0.9_s{s}_Pe0.4.bin"
        if kept.is_file():
            states.append(("t = 3.6e6, Pe d = 0.2", rustdrops.read_state(kept), False))
        w, hb = cfg.derived["box"]
        drive = float(cfg.derived["G"]) * cfg.L * cfg.Lx_
        for label, st, relaxed in states:
            sims = []
            for data, frozen in ((st, list(cfg.frozen)), (unfreeze(st, cfg.n_droplets, w, hb), [])):
                sim = rustdrops.Simulation(cfg.replace(frozen=frozen))
                (sim.load_relaxed if relaxed else sim.load_state)(data)
                sims.append(sim)
            phi = sims[0].fields()
            mobile = [i for i in range(len(phi)) if i not in cfg.frozen]
            old_m, pair_m = numpy_forces(phi, cfg.eps, mobile)
            old_a, pair_a = numpy_forces(phi, cfg.eps, list(range(len(phi))))
            out.append(dict(seed=s, state=label, drive=drive,
                            engine_obstacles=sims[0].net_force()[0],
                            engine_all_mobile=sims[1].net_force()[0],
                            old_obstacles=old_m, old_all_mobile=old_a,
                            pair_obstacles=pair_m, pair_all_mobile=pair_a,
                            pair_sum_abs=sum(abs(numpy_forces(phi, cfg.eps, [i])[1])
                                             for i in range(len(phi)))))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default=str(HERE / "runs"))
    ap.add_argument("--out", default=str(HERE / "results"))
    a = ap.parse_args()
    t = pl.DataFrame(rows(Path(a.runs)))
    if t.is_empty():
        print(f"no stage-3 state under {a.runs}")
        return
    t.write_parquet(Path(a.out) / "force_check.parquet")
    with markdown(width=220):
        print("## net x-force on the fluid: with the asperities as obstacles, and all mobile")
        print(f"(rustdrops {rustdrops.__version__}; engine = the pairwise form; old = the "
              "site force before the fix, in NumPy)")
        print(t)


if __name__ == "__main__":
    main()
