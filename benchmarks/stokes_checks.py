"""Measurements of the coupled Stokes flow (flow = "stokes") for docs/hydrodynamics.md:

1. spurious flow of one relaxed droplet at rest (Pe = 0): max |u| against sigma / eta, and how
   far the droplet moves over T time units;
2. mass of every droplet over 1e5 steps with a frozen obstacle and without;
3. cost: the stepping time of the default dense scene under "stokes" beside "imposed" (same
   process, interleaved), and the flow part's share.

    python benchmarks/stokes_checks.py > benchmarks/results/stokes_checks.txt
    python benchmarks/stokes_checks.py spurious    # item 1 alone, over 1e5 time units
"""

from __future__ import annotations

import sys
import time

import numpy as np
import rustdrops


def spurious(eta: float, T: float) -> None:
    cfg = rustdrops.Config(L=48, centers=[(24.0, 24.0)], Pe=0.0, flow="stokes", eta=eta,
                           t_relax=2000)
    s = rustdrops.Simulation(cfg)
    s.relax()
    ux, uy = s.velocity()
    sigma = s.derived()["sigma"]
    x0 = s.observe().to_pylist()[0]
    s.advance(T)
    ux1, uy1 = s.velocity()
    x1 = s.observe().to_pylist()[0]
    u0 = max(np.abs(ux).max(), np.abs(uy).max())
    u = max(np.abs(ux1).max(), np.abs(uy1).max())
    print(f"spurious flow, eta = {eta:g}: max|u| = {u0 * eta / sigma:.3e} sigma/eta after the "
          f"relaxation, {u:.3e} = {u * eta / sigma:.3e} sigma/eta at the end; "
          f"droplet moved ({x1['x'] - x0['x']:+.2e}, {x1['y'] - x0['y']:+.2e}) sites in "
          f"{T:g} time units (centroid, relaxed for 2000 first)")


def masses(frozen: bool, steps: int) -> None:
    centers = [(48.0, 24.0), (12.0, 12.0), (20.0, 36.0), (80.0, 30.0)]
    cfg = rustdrops.Config(L=48, Lx=96, centers=centers, frozen=[0] if frozen else [],
                           Pe=20.0, flow="stokes", eta=50.0, t_relax=20)
    s = rustdrops.Simulation(cfg)
    s.relax()
    m0 = np.array([r["mass"] for r in s.observe().to_pylist()])
    t0 = time.perf_counter()
    s.step(steps)
    el = time.perf_counter() - t0
    m1 = np.array([r["mass"] for r in s.observe().to_pylist()])
    rel = np.abs(m1 - m0) / m0
    print(f"masses over {steps} steps, {'one frozen obstacle' if frozen else 'no obstacle'}: "
          f"max relative change {rel.max():.2e} ({el:.0f} s)")


def cost(L: int, rounds: int = 3, units: float = 50.0) -> None:
    rates: dict[str, list[float]] = {"imposed": [], "stokes": []}
    sims = {}
    for flow in rates:
        cfg = rustdrops.Config(L=L, packing_fraction=0.67, d=0.5, Pe=2.0, t_relax=0, threads=1,
                               flow=flow)
        sims[flow] = rustdrops.Simulation(cfg)
        sims[flow].relax(20)
    for _ in range(rounds):
        for flow, s in sims.items():
            t0 = time.perf_counter()
            s.advance(units)
            rates[flow].append((time.perf_counter() - t0) / units)
    ti, ts = np.median(rates["imposed"]), np.median(rates["stokes"])
    print(f"cost L = {L}, 1 thread: imposed {ti * 1e3:.3f} ms/unit, stokes {ts * 1e3:.3f} "
          f"ms/unit; flow part = {(ts - ti) / ti:.2f} x the phase-field step")


def main() -> None:
    for eta in (50.0, 680.0):
        spurious(eta, 1e5)
    if sys.argv[1:] == ["spurious"]:
        return
    for L in (128, 256):
        cost(L)
    for frozen in (False, True):
        masses(frozen, 100_000)


if __name__ == "__main__":
    main()
