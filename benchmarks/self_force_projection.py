"""The projection of each droplet's own net x-force (issue 11 follow-up; docs/hydrodynamics.md,
"A moving droplet's lattice net force"): one droplet on the centreline and one 28 sites from
the wall of L = 128, Lx = 256 (d = 0.5, Pe = 100, eta = 13.65: Ca = 0.1, flow_every = 1),
Q0/Q - 1 every 1000 time units after a 2000-unit relaxation, and the droplet's displacement.

    python benchmarks/self_force_projection.py > benchmarks/results/self_force_projection.txt

Run with an engine built before the projection (a8dbed0) and after it (3a7fcb8) for the
table in the docs.
"""

from __future__ import annotations

import rustdrops


def main() -> None:
    for y0 in (64.0, 28.0):
        cfg = rustdrops.Config(L=128, Lx=256, d=0.5, Pe=100, M=0.1, flow="stokes", eta=13.65,
                               flow_every=1, centers=[(128.0, y0)], t_relax=2000)
        imp = rustdrops.Simulation(cfg.replace(flow="imposed"))
        q0 = imp.velocity()[0].mean(axis=1).sum()
        s = rustdrops.Simulation(cfg)
        s.relax()
        o0 = s.observe().to_pylist()[0]
        out = []
        for _ in range(4):
            s.advance(1000)
            out.append(q0 / s.velocity()[0].mean(axis=1).sum() - 1)
        o = s.observe().to_pylist()[0]
        print(f"y0 = {y0:g}: Q0/Q - 1 at t = 1000..4000: " + " ".join(f"{q:.3e}" for q in out)
              + f"; dx = {o['x'] - o0['x']:.5f}, dy = {o['y'] - o0['y']:.5f}", flush=True)


if __name__ == "__main__":
    main()
