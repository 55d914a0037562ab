"""Rough walls must roughen, not block (issue 13): Q/Q0 of the frozen droplets alone, without
mobile droplets, under flow = "stokes" (the frozen droplets are Brinkman obstacles), for
asperities of radius R = 8 sunk into both walls to a centre height y_c (0: half a disc, 8: a
whole disc touching the wall) and n per wall, evenly spaced.

    python benchmarks/rough_wall_obstacles.py > benchmarks/results/rough_wall_obstacles.txt

The flow of the initial state (the frozen discs as placed) is solved once; Q from
Simulation.velocity(), Q0 of the empty channel at the same drive. The first row repeats the
issue's small-channel check (L = 48, two R = 8 discs touching each wall).
"""

from __future__ import annotations

import rustdrops


def q_rel(L: int, lx: int, n: int, yc: float) -> float:
    centers = []
    for k in range(n):
        x = (k + 0.5) * lx / n
        centers += [(x, yc), (x + lx / (2 * n), L - yc)]
    cfg = rustdrops.Config(L=L, Lx=lx, Pe=6.4, flow="stokes", centers=centers,
                           frozen=list(range(len(centers))), t_relax=0)
    sim = rustdrops.Simulation(cfg)
    imp = rustdrops.Simulation(cfg.replace(flow="imposed"))
    q0 = imp.velocity()[0].mean(axis=1).sum()
    return float(sim.velocity()[0].mean(axis=1).sum() / q0)


def main() -> None:
    print("| L | Lx | per wall | centre height y_c | Q/Q0 |")
    print("|---|---|---|---|---|")
    print(f"| 48 | 48 | 2 | 8 | {q_rel(48, 48, 2, 8.0):.4f} |", flush=True)
    for n in (2, 4, 8):
        for yc in (0.0, 4.0, 8.0):
            print(f"| 128 | 128 | {n} | {yc:g} | {q_rel(128, 128, n, yc):.4f} |", flush=True)


if __name__ == "__main__":
    main()
