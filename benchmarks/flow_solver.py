"""Cost of one standalone Stokes solve (rustdrops.flow) beside one phase-field step, same L.

    .venv/bin/python benchmarks/flow_solver.py > benchmarks/results/flow_solver.txt

Single-threaded. For L = 128, 256, 512 (Lx = L): the flow solve with a random force, without and
with an obstacle (a disc of radius L/16, chi = 1e4 eta, at mid-channel: since 0.2.1 the
capacitance path at L = 128, 256 and the sparse Cholesky at 512, beyond 2048 obstacle faces; the
results file predates 0.2.1: benchmarks/obstacle_solver.py compares the two), the one-off
setup (FFT plans + per-mode factors, or the sparse factorisation), and the engine's step on
the benchmark scene of the same L (rustdrops bench's: packing 0.67, d = 0.5, 1 thread).
Timings are medians of a few repeats on a shared machine; the whole script takes ~1 minute.
"""

from __future__ import annotations

import platform
import statistics
import time

import numpy as np
from rustdrops import Simulation, flow
from rustdrops.bench import bench_config


def phase_field_step_seconds(L: int, steps: int) -> tuple[float, int]:
    sim = Simulation(bench_config(L, 1))
    sim.step(2)  # warm
    ts = []
    for _ in range(3):
        t0 = time.perf_counter()
        sim.step(steps)
        ts.append((time.perf_counter() - t0) / steps)
    return statistics.median(ts), sim.n


def flow_seconds(L: int, obstacle: bool, repeat: int) -> tuple[float, float]:
    rng = np.random.default_rng(0)
    fx = rng.uniform(-1, 1, (L, L))
    fy = rng.uniform(-1, 1, (L + 1, L))
    ob = None
    if obstacle:
        y, x = np.mgrid[0:L, 0:L] + 0.5
        ob = np.where((x - L / 2) ** 2 + (y - L / 2) ** 2 <= (L / 16) ** 2, 1e4, 0.0)
    per = []
    setup = []
    for _ in range(3):
        _, s, p = flow.timed_solve(fx, fy, eta=1.0, G=1e-3, obstacle=ob, repeat=repeat)
        per.append(p)
        setup.append(s)
    return statistics.median(setup), statistics.median(per)


def main() -> None:
    print(f"# flow_solver.py  {time.strftime('%Y-%m-%d %H:%M')}  {platform.processor() or ''}")
    print("# seconds; single thread; flow = one solve after setup; step = one phase-field step")
    print(f"{'L':>5} {'N':>4} {'step s':>9} {'flow s':>9} {'flow/step':>9} "
          f"{'setup s':>8} {'obst flow s':>11} {'obst/step':>9} {'obst setup s':>12}")
    for L, steps, rep, rep_o in ((128, 20, 50, 20), (256, 5, 20, 5), (512, 2, 5, 2)):
        step, n = phase_field_step_seconds(L, steps)
        su, fl = flow_seconds(L, False, rep)
        suo, flo = flow_seconds(L, True, rep_o)
        print(f"{L:>5} {n:>4} {step:>9.2e} {fl:>9.2e} {fl / step:>9.3f} {su:>8.2e} "
              f"{flo:>11.2e} {flo / step:>9.3f} {suo:>12.2e}", flush=True)


if __name__ == "__main__":
    main()
