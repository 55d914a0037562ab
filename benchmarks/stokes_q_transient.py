"""Is Q/Q0 of the dense default scene under flow = "stokes" steady within the first look's
window? Q/Q0 every 2000 time units over 2e4 units of drive at Pe = 6.4 (Pe d = 3.2), default
eta and flow_every, for two seeds and two relaxation times.

    python benchmarks/stokes_q_transient.py > benchmarks/results/stokes_q_transient.txt
    python benchmarks/stokes_q_transient.py long >> benchmarks/results/stokes_q_transient.txt

`long`: seed 0 (relaxed 5000) for 2e5 units, Q/Q0 every 1e4: where the transient ends.
"""

from __future__ import annotations

import sys

import rustdrops


def long() -> None:
    cfg = rustdrops.Config(L=128, packing_fraction=0.67, d=0.5, Pe=6.4, flow="stokes",
                           t_relax=5000, seed=0)
    imp = rustdrops.Simulation(cfg.replace(flow="imposed"))
    q0 = imp.velocity()[0].mean(axis=1).sum()
    s = rustdrops.Simulation(cfg)
    s.relax()
    print(f"\nlong: seed 0, t_relax 5000, flow_every = {cfg.flow_every_} | Q/Q0 at t = 1e4, "
          "2e4, ..., 2e5")
    qs = []
    for _ in range(20):
        s.advance(10000)
        qs.append(s.velocity()[0].mean(axis=1).sum() / q0)
    print(" ".join(f"{q:.4f}" for q in qs), flush=True)


def main() -> None:
    if sys.argv[1:] == ["long"]:
        long()
        return
    print("seed t_relax | Q/Q0 at t = 2000, 4000, ..., 20000")
    for seed, tr in ((0, 5000), (1, 2000), (1, 5000)):
        cfg = rustdrops.Config(L=128, packing_fraction=0.67, d=0.5, Pe=6.4, flow="stokes",
                               t_relax=tr, seed=seed)
        imp = rustdrops.Simulation(cfg.replace(flow="imposed"))
        q0 = imp.velocity()[0].mean(axis=1).sum()
        s = rustdrops.Simulation(cfg)
        s.relax()
        qs = []
        for _ in range(10):
            s.advance(2000)
            qs.append(s.velocity()[0].mean(axis=1).sum() / q0)
        print(f"{seed} {tr} | " + " ".join(f"{q:.4f}" for q in qs), flush=True)


if __name__ == "__main__":
    main()
