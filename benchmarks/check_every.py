"""Cost and effect of the health-check / recentring interval (``check_every``) on the dense
default scene: relax 1000, then 2048 time units from the same state at check_every = 1, 2, 4,
8, 16 (1 thread); wall time and the differences from check_every = 1.

    python benchmarks/check_every.py | tee benchmarks/results/check_every.txt
"""

from __future__ import annotations

import time

import numpy as np
import rustdrops


def main() -> None:
    base = rustdrops.Config(t_relax=1000, threads=1)
    sim = rustdrops.Simulation(base)
    sim.relax()
    state = sim.state_bytes()
    res = {}
    for ce in (1, 2, 4, 8, 16):
        s = rustdrops.Simulation(base.replace(check_every=ce))
        s.load_fields(state)
        o = s.observe()
        x0, y0 = o.column("x").to_numpy(), o.column("y").to_numpy()
        t0 = time.perf_counter()
        s.advance(2048)
        wall = time.perf_counter() - t0
        o = s.observe()
        dx, dy = o.column("x").to_numpy() - x0, o.column("y").to_numpy() - y0
        area = np.array([np.sum(s.box_field(i)[0] ** 2) / 4 for i in range(s.n)])
        res[ce] = (dx, dy, area, wall)
    rx, ry, ra, _ = res[1]
    for ce, (dx, dy, a, wall) in res.items():
        dv = abs(dx.mean() - rx.mean()) / abs(rx.mean())
        dt = np.sqrt(np.mean((dx - rx) ** 2 + (dy - ry) ** 2))
        da = np.sqrt(np.mean(((a - ra) / ra) ** 2))
        print(f"check_every={ce:3d} wall {wall:.3f}s  <V_par> rel diff {dv:.2e}  "
              f"traj rms diff {dt:.2e} sites  area rms rel diff {da:.2e}")


if __name__ == "__main__":
    main()
