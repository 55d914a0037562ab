"""SHA-256 of the engine state (every droplet's field and box origin, and the step counters; not
the checkpoint header, whose format is not physics) after a short relax + flow run, for the
configurations below (CH 5pt/9pt with central2/central4, AC penalty and Lagrange, noflux and
Dirichlet boxes, the four implicit/exponential integrators, flow = "stokes" at flow_every 1 and
13), on 1 and 2 threads. Used to check that
an optimisation leaves every bit unchanged: run it before and after and diff the outputs.

    python benchmarks/state_hashes.py > before.txt

`--dump DIR` also saves each configuration's fields (1 thread) to DIR/NAME.npy; `--compare DIR`
prints max |delta phi| against such a dump (where a change moves the last bits on purpose).
"""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path
from typing import Any

import numpy as np
import rustdrops

CASES: dict[str, dict[str, Any]] = {
    "ch5c2": dict(),
    "ch9c4": dict(laplacian="9pt", advection="central4", dt=0.25),
    "acpen": dict(dynamics="allen-cahn"),
    "aclag": dict(dynamics="allen-cahn", area_constraint="lagrange", laplacian="9pt"),
    "noflux": dict(subdomain_bc="noflux", L=64, packing_fraction=0.5),
    "dirich": dict(subdomain_bc="dirichlet", L=64, packing_fraction=0.5, L_sub=40),
    "imex": dict(integrator="imex", dt=1.0),
    "imex2": dict(integrator="imex2", dt=1.0),
    "etd1": dict(integrator="etd1", dt=1.0),
    "etdrk2": dict(integrator="etdrk2", dt=1.0),
    "stokes": dict(flow="stokes", eta=50.0, L=64, packing_fraction=0.67),
    "stokes13": dict(flow="stokes", L=64, packing_fraction=0.67),
}


def state_digest(s: rustdrops.Simulation) -> str:
    """SHA-256 over the step counters and, per droplet, the box origin and the field's bytes."""
    h = hashlib.sha256()
    h.update(np.array([s.step_count, s._e.relax_steps], dtype=np.int64).tobytes())
    for i in range(s.n):
        f, (ox, oy) = s.box_field(i)
        h.update(np.array([ox, oy], dtype=np.int64).tobytes())
        h.update(np.ascontiguousarray(f, dtype=np.float64).tobytes())
    return h.hexdigest()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dump", type=Path, help="save the 1-thread fields to DIR/NAME.npy")
    ap.add_argument("--compare", type=Path, help="max |delta phi| against a --dump DIR")
    args = ap.parse_args()
    for name, kw in CASES.items():
        res = []
        fields = None
        for th in (1, 2):
            s = rustdrops.Simulation(rustdrops.Config(t_relax=20, threads=th, Pe=4.0, **kw))
            s.relax()
            s.advance(30)
            res.append(state_digest(s))
            if th == 1:
                fields = np.stack([s.box_field(i)[0] for i in range(s.n)])
        line = f"{name} {res[0][:16]} same for 1 and 2 threads: {res[0] == res[1]}"
        if args.dump:
            args.dump.mkdir(parents=True, exist_ok=True)
            np.save(args.dump / f"{name}.npy", fields)
        if args.compare:
            ref = np.load(args.compare / f"{name}.npy")
            line += f"  max|dphi| = {np.abs(fields - ref).max():.3e}"
        print(line)


if __name__ == "__main__":
    main()
