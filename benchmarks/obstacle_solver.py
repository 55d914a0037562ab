"""The obstacle solve of a rough-walled scene: capacitance (the default) against the sparse
Cholesky (``method = "sparse"``, the solver before 0.2.1), in the same process, on the yielding
study's rough walls (Phi = 0.9, L = 128, stokes, eta = 680: two half-disc asperities, frozen
droplets 0 and 1) and on the flow-solver benchmark's disc (radius L/16, chi = 1e4 eta):

    .venv/bin/python benchmarks/obstacle_solver.py > benchmarks/results/obstacle_solver.txt

Per case: the number of obstacle faces k (chi > 0), the setup (factorisation) and the time of one
solve after it (median of three timed_solve calls of `repeat` solves each, one thread), their
ratio, the agreement of the two solutions (max|du| / max|u|), and one phase-field step of the
rough scene for scale. The rough walls' chi is the engine's (flow.rs: 100 eta max(phi - 0.1
phi0, 0) / phi0 summed over the frozen droplets' fields). About a minute.

With ``--engine T``: the wall time of relaxing the rough scene for T time units (one thread,
the flow solved every 13 steps, as the study runs), to run once per build, e.g. against 0.2.0
through PYTHONPATH=DIR holding a copy of python/rustdrops with that build's extension.
"""

from __future__ import annotations

import platform
import statistics
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import rustdrops
from rustdrops import flow
from rustdrops.observers import PHI0

SCENE = Path(__file__).parent.parent / "studies/yielding/stage5_rough_stokes_phi0.9_s0.toml"


def scene_config(t_relax: float) -> rustdrops.Config:
    """The study's rough scene, relaxing t_relax, one thread, no overlap profiles or snapshots."""
    b = tomllib.loads(SCENE.read_text())["base"]
    b.update(t_relax=t_relax, t_sim=0, Pe=0.4, threads=1)
    for k in ("overlap_every", "snapshot_every"):
        b.pop(k, None)
    return rustdrops.Config(**b)


def rough_scene() -> tuple[rustdrops.Simulation, np.ndarray, float]:
    cfg = scene_config(0.0)
    sim = rustdrops.Simulation(cfg)
    chi = np.zeros((cfg.L, cfg.Lx or cfg.L))
    for i, fz in enumerate(sim.frozen()):
        if fz:
            chi += 100.0 * cfg.eta * np.maximum(sim.field(i) - 0.1 * PHI0, 0.0) / PHI0
    return sim, chi, float(cfg.eta)


def disc(L: int) -> np.ndarray:
    y, x = np.mgrid[0:L, 0:L] + 0.5
    return np.where((x - L / 2) ** 2 + (y - L / 2) ** 2 <= (L / 16) ** 2, 1e4, 0.0)


def faces(chi: np.ndarray) -> int:
    # the solver's obstacle faces: u_x faces (mean of the two sites beside) and interior u_y faces
    cx = 0.5 * (chi + np.roll(chi, 1, axis=1))
    cy = 0.5 * (chi[:-1] + chi[1:])
    return int((cx > 0).sum() + (cy > 0).sum())


def timed(chi: np.ndarray, eta: float, method: str, repeat: int):
    L, Lx = chi.shape
    rng = np.random.default_rng(0)
    fx = rng.uniform(-1, 1, (L, Lx)) * 1e-3
    fy = rng.uniform(-1, 1, (L + 1, Lx)) * 1e-3
    G = 1e-5
    setup, per = [], []
    for _ in range(3):
        u, s, p = flow.timed_solve(fx, fy, eta=eta, G=G, obstacle=chi, repeat=repeat,
                                   method=method)
        setup.append(s)
        per.append(p)
    return u, statistics.median(setup), statistics.median(per)


def step_seconds(sim: rustdrops.Simulation, steps: int = 26) -> float:
    sim.step(2)
    ts = []
    for _ in range(3):
        t0 = time.perf_counter()
        sim.step(steps)
        ts.append((time.perf_counter() - t0) / steps)
    return statistics.median(ts)


def engine_seconds(t: float) -> None:
    sim = rustdrops.Simulation(scene_config(t))
    t0 = time.perf_counter()
    sim.relax()
    wall = time.perf_counter() - t0
    print(f"# {rustdrops.__file__}: relaxing the rough scene {t:g} time units took {wall:.2f} s "
          f"({t / wall:.0f} time units / s, one thread, setup and factorisation included)")


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--engine":
        engine_seconds(float(sys.argv[2]))
        return
    print(f"# obstacle_solver.py  rustdrops {rustdrops.__version__}  "
          f"{time.strftime('%Y-%m-%d %H:%M')}  {platform.machine()}")
    sim, chi_rough, eta = rough_scene()
    cases = [("study's rough walls, L = 128, eta = 680", chi_rough, eta, 50),
             ("disc R = L/16 chi = 1e4, L = 128", disc(128), 1.0, 50),
             ("disc R = L/16 chi = 1e4, L = 256", disc(256), 1.0, 10)]
    print("# seconds, one thread; solve = one solve after setup (median of 3 x repeat)")
    print(f"{'case':<42} {'k':>5} {'cap setup':>10} {'cap solve':>10} {'sparse setup':>12} "
          f"{'sparse solve':>12} {'speed-up':>8} {'max|du|/max|u|':>14}")
    for name, chi, e, rep in cases:
        (ua, va, _), sa, pa = timed(chi, e, "auto", rep)
        (ub, vb, _), sb, pb = timed(chi, e, "sparse", max(rep // 5, 2))
        scale = max(np.abs(ub).max(), np.abs(vb).max())
        d = max(np.abs(ua - ub).max(), np.abs(va - vb).max()) / scale
        print(f"{name:<42} {faces(chi):>5} {sa:>10.2e} {pa:>10.2e} {sb:>12.2e} {pb:>12.2e} "
              f"{pb / pa:>8.1f} {d:>14.1e}", flush=True)
    st = step_seconds(sim)
    print(f"# one phase-field step of the rough scene (74 boxes of 32^2, fast numerics, flow "
          f"solved every 13 steps, included): {st:.2e} s")


if __name__ == "__main__":
    main()
