"""A moving droplet's net capillary force on the lattice (found with issue 11 item 9).

    python benchmarks/droplet_net_force.py > benchmarks/results/droplet_net_force.txt

f = -phi grad mu is the divergence of the Korteweg stress, so in the continuum its integral
along x over a droplet's subdomain vanishes for any phi (x periodic inside the box; at the
walls and mirrored box edges the share kappa d_x phi d_y phi is zero). The engine's lattice
force does not: a droplet carried by the flow has a net F_x of about -1.5 % of sum |f_x|. The
engine removes the domain mean of the summed force, so -F_x / (L Lx) is spread over the fluid:
a uniform push along the flow where the droplet's own F_x pulls back. Both change Q; for one
droplet on the centreline that is the whole of Q0/Q - 1 (benchmarks/dilute_viscosity.py).

The force here is computed in NumPy the way the engine does (benchmarks/dilute_viscosity.py
force_moments: the droplet's subdomain, x periodic inside it, mirrored y edges, central
differences; it reproduces the engine's Q - Q0 to 1e-4 relative). One droplet on the
centreline of L = 128, Lx = 256, d = 0.5, relaxed 2000 time units, then driven; F_x at
t = 1000 ... 4000. The force of a state does not depend on eta or on the flow model (the
imposed flow is used except where `flow` says stokes); it is proportional to the droplet's
speed (Pe) over the mobility M, and it falls >10x when R, xi and L are doubled at the same d
and Pe (the same continuum problem on a lattice twice as fine): a discretisation error.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import rustdrops

sys.path.insert(0, str(Path(__file__).resolve().parent))
from dilute_viscosity import force_moments  # noqa: E402


def case(label: str, scale: int = 1, **kw: object) -> None:
    L = int(kw.pop("L", 128))  # type: ignore[call-overload]
    base: dict[str, object] = dict(L=L, Lx=2 * L, R=8.0, xi=2.0, d=0.5, Pe=100.0, M=0.1,
                                   flow="imposed", eta=13.65, centers=[(float(L), L / 2)],
                                   t_relax=2000 * scale * scale, threads=1)
    base.update(kw)
    cfg = rustdrops.Config(**base)  # type: ignore[arg-type]
    s = rustdrops.Simulation(cfg)
    s.relax()
    out = []
    for _ in range(4):
        s.advance(1000 * scale * scale)
        m0 = force_moments(s)[0][0]
        p, _ = s.box_field(0)
        pad = np.pad(p, ((1, 1), (0, 0)), mode="edge")
        lap = pad[:-2] + pad[2:] + np.roll(p, 1, 1) + np.roll(p, -1, 1) - 4 * p
        mu = cfg.alpha * p * (p * p - 3 * p + 2) - cfg.kappa * lap
        fabs = float(np.abs(p * 0.5 * (np.roll(mu, -1, 1) - np.roll(mu, 1, 1))).sum())
        out.append((m0, fabs))
    o = s.observe().to_pylist()[0]
    u = (o["x"] - cfg.L) / s.t
    print(f"| {label} | {cfg.L} | {cfg.R:g} | {cfg.xi:g} | {cfg.Pe:g} | {cfg.M:g} | "
          f"{cfg.dt_:g} | {cfg.L_sub_} | {cfg.flow} | {u:.3e} | "
          + " ".join(f"{a:+.3e}" for a, _ in out) + " | "
          + " ".join(f"{a / b:+.2e}" for a, b in out) + f" | {out[-1][0] * cfg.M / u:+.3f} |",
          flush=True)


def main() -> None:
    t0 = time.time()
    print("| case | L | R | xi | Pe | M | dt | L_sub | flow | droplet speed | F_x at t = 1k..4k "
          "| F_x / sum abs(f_x) | F_x M / speed |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    case("reference")
    case("Pe 50", Pe=50.0)
    case("Pe 200", Pe=200.0)
    case("M 0.05, Pe 200 (same speed)", M=0.05, Pe=200.0)
    case("dt / 2", dt=0.25)
    case("L_sub 48", L_sub=48)
    case("stokes, eta 13.65 (Ca 0.1)", flow="stokes")
    case("L 64, Lx 128", L=64)
    case("L 128, R 16, xi 4: the L 64 case on a lattice x2 finer (times x4)", scale=2,
         R=16.0, xi=4.0)
    print(f"\nwall time {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
