"""The error and the cost of solving the Stokes flow every `flow_every` steps (issue 11).

    python benchmarks/flow_every_error.py > benchmarks/results/flow_every_error.txt
    python benchmarks/flow_every_error.py wall >> benchmarks/results/flow_every_error.txt
    python benchmarks/flow_every_error.py firstlook >> benchmarks/results/flow_every_error.txt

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

`wall`: the hard case of a fast capillary flow, one droplet 12 sites from a wall at a small
viscosity (benchmarks/wall_droplet.py: L = 64, d = 2, eta = 3.4, Ca = 0.1 at Pe d = 50; and
Pe = 0 at eta = 6.8, where the capillary flow alone moves it), 2000 time units after a
1000-unit relaxation, each flow_every against flow_every = 1.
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


def wall() -> None:
    import math

    print("\nOne droplet near a wall (L = 64, d = 2, R = 8, centre 12 sites from the wall), "
          "2000 time units after a 1000-unit relaxation, against flow_every = 1:")
    print("| case | flow_every | dx | dy | axis ratio | |d(dx)| | |d(dy)| | |d(axis ratio)| |")
    print("|---|---|---|---|---|---|---|---|")
    for name, pe, eta in (("Pe d = 50, eta = 3.4", 25.0, 3.4), ("Pe = 0, eta = 6.8", 0.0, 6.8)):
        ref = None
        for fe in (1, 8, 32):
            cfg = rustdrops.Config(L=64, d=2.0, Pe=pe, centers=[(32.0, 12.0)], t_relax=1000,
                                   flow="stokes", eta=eta, flow_every=fe)
            sim = rustdrops.Simulation(cfg)
            sim.relax()
            o0 = sim.observe().to_pylist()[0]
            sim.advance(2000.0)
            o = sim.observe().to_pylist()[0]
            a, b, c = o["Ixx"], o["Ixy"], o["Iyy"]
            disc = math.sqrt(max((a - c) ** 2 / 4 + b * b, 0.0))
            ar = math.sqrt(((a + c) / 2 + disc) / ((a + c) / 2 - disc))
            r = (o["x"] - o0["x"], o["y"] - o0["y"], ar)
            ref = ref or r
            print(f"| {name} | {fe} | {r[0]:.6f} | {r[1]:+.3e} | {r[2]:.6f} | "
                  f"{abs(r[0] - ref[0]):.1e} | {abs(r[1] - ref[1]):.1e} | "
                  f"{abs(r[2] - ref[2]):.1e} |", flush=True)


def firstlook() -> None:
    """The long run of benchmarks/stokes_dense_first_look.py at Pe = 6.4, both flow_every."""
    import tempfile
    from pathlib import Path

    from rustdrops.observables import analyze

    print("\nThe first-look run (Pe = 6.4: t_relax 5000, t_sim 20000, second half analysed):")
    with tempfile.TemporaryDirectory() as tmp:
        for fe in (1, 8):
            cfg = rustdrops.Config(L=128, packing_fraction=0.67, d=0.5, Pe=6.4, t_relax=5000,
                                   t_sim=20000, sample_every=100, flow="stokes", flow_every=fe,
                                   overlap_every=0, snapshot_every=0)
            rustdrops.run(cfg, Path(tmp) / f"fe{fe}")
            r = analyze(Path(tmp) / f"fe{fe}", max_neighbour_frames=50)
            print(f"flow_every = {fe}: V_par = {r['V_par']:.6f}, Q/Q0 = {r['Q_rel']:.6f}",
                  flush=True)


def main() -> None:
    if sys.argv[1:] == ["wall"]:
        wall()
        return
    if sys.argv[1:] == ["firstlook"]:
        firstlook()
        return
    fes = tuple(int(v) for v in sys.argv[1:]) or FE
    # L_sub = 36 (the automatic box at Pe d = 12.8) for both Pe, so that one relaxed state
    # serves every run
    base = rustdrops.Config(L=128, packing_fraction=0.67, d=0.5, Pe=6.4, flow="stokes",
                            t_relax=2000, seed=1, L_sub=36, flow_every=1)
    sim = rustdrops.Simulation(base)
    sim.relax()
    state = sim.state_bytes()
    print(f"L = 128, packing 0.67, d = 0.5, eta = {base.eta:g}, dt = {base.dt_:g}, "
          f"L_sub = 36, N = {sim.n}, relaxed {base.t_relax:g} under stokes; T = {T:g} per run")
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
