"""The error and the cost of solving the Stokes flow every `flow_every` steps (issue 11).

    python benchmarks/flow_every_error.py > benchmarks/results/flow_every_error.txt

The dense default scene (L = 128, packing 0.67, d = 0.5, default eta = 680, Table S1 dt) is
relaxed once under flow = "stokes" (flow_every = 1); from that state each flow_every in
FE runs T time units at Pe = 6.4 and 25.6 (Pe d = 3.2 and 12.8), beside flow = "imposed" from
the same state. Against flow_every = 1 it reports

* dx(t): the largest droplet-position difference (sites, minimum image) at t = T/10 and T,
  next to the same for "imposed" (the size of the whole hydrodynamic effect);
* <V_par>: the mean droplet x-velocity over [0, T] (in units of V), relative difference;
* Q/Q0: the mean relative flow rate of the samples (every T/20), absolute difference;
* the relative mass change of every droplet, and seconds per step (same process, same
  machine; the wall times are noisy while other work runs, the instruction counts in
  docs/hydrodynamics.md are not).
"""

from __future__ import annotations

import sys
import time

import numpy as np
import rustdrops

FE = (1, 2, 4, 8, 16, 32)
T = 10000.0
CHUNKS = 20


def q_rate(sim: rustdrops.Simulation) -> float:
    ux, _ = sim.velocity()
    return float(ux.mean(axis=1).sum())


def run(cfg: rustdrops.Config, state: bytes, q0: float) -> dict[str, object]:
    sim = rustdrops.Simulation(cfg)
    sim.load_fields(state)
    o = sim.observe()
    x0 = np.asarray(o["x"].to_numpy(), dtype=float)
    m0 = np.asarray(o["mass"].to_numpy(), dtype=float)
    lx = float(cfg.Lx_)
    unwrapped = x0.copy()
    last = x0.copy()
    xs, qs = [], []
    secs = 0.0
    for _ in range(CHUNKS):
        t = time.perf_counter()
        sim.advance(T / CHUNKS)
        secs += time.perf_counter() - t
        o = sim.observe()
        x = np.asarray(o["x"].to_numpy(), dtype=float)
        unwrapped += (x - last + lx / 2) % lx - lx / 2
        last = x
        xs.append(np.stack([x, np.asarray(o["y"].to_numpy(), dtype=float)]))
        qs.append(q_rate(sim) / q0)
    m = np.asarray(sim.observe()["mass"].to_numpy(), dtype=float)
    steps = T / cfg.dt_
    return dict(xs=xs, vpar=float((unwrapped - x0).mean() / T / sim.derived()["V"]),
                q=float(np.mean(qs)), dm=float(np.abs(m / m0 - 1).max()),
                sps=secs / steps)


def dpos(a: np.ndarray, b: np.ndarray, lx: float) -> float:
    dx = (a[0] - b[0] + lx / 2) % lx - lx / 2
    return float(np.hypot(dx, a[1] - b[1]).max())


def main() -> None:
    fes = tuple(int(v) for v in sys.argv[1:]) or FE
    base = rustdrops.Config(L=128, packing_fraction=0.67, d=0.5, Pe=6.4, flow="stokes",
                            t_relax=2000, seed=1)
    sim = rustdrops.Simulation(base)
    sim.relax()
    state = sim.state_bytes()
    print(f"L = 128, packing 0.67, d = 0.5, eta = {base.eta:g}, dt = {base.dt_:g}, "
          f"N = {sim.n}, relaxed {base.t_relax:g} under stokes; T = {T:g} per run")
    for pe in (6.4, 25.6):
        cfg = base.replace(Pe=pe)
        imp = rustdrops.Simulation(cfg.replace(flow="imposed"))
        q0 = q_rate(imp)
        ref = run(cfg, state, q0)
        rows = [("imposed", run(cfg.replace(flow="imposed"), state, q0))]
        rows += [(f"flow_every={fe}", run(cfg.replace(flow_every=fe), state, q0) if fe > 1
                  else ref) for fe in fes]
        print(f"\nPe = {pe:g} (Pe d = {pe * 0.5:g}, Ca = {imp.derived()['Ca']:.3f}); "
              f"reference flow_every = 1: <V_par>/V = {ref['vpar']:.5g}, Q/Q0 = {ref['q']:.5f}")
        print("| run | dx(T/10) | dx(T) | <V_par> rel. diff | Q/Q0 diff | max mass change "
              "| s/step |")
        print("|---|---|---|---|---|---|---|")
        lx = float(cfg.Lx_)
        for name, r in rows:
            print(f"| {name} | {dpos(r['xs'][1], ref['xs'][1], lx):.2e} | "
                  f"{dpos(r['xs'][-1], ref['xs'][-1], lx):.2e} | "
                  f"{(r['vpar'] - ref['vpar']) / ref['vpar']:+.2e} | {r['q'] - ref['q']:+.2e} | "
                  f"{r['dm']:.1e} | {r['sps']:.2e} |", flush=True)


if __name__ == "__main__":
    main()
