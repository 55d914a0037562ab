"""Packing and vapour of the yielding study's scenes (issue 13, "Packing"): for packing
fraction Phi = 0.67, 0.8, 0.9 at L = 128 (smooth walls, Lx = L), relax the random placement at
Pe = 0 for 2e4 time units and report the droplet count N, the nominal packing N pi R^2/(L Lx),
and two effective packings: the body of sum(phi^2)/phi0^2 over the droplets (the paper's
area measure) and the area with phi > phi0/2 (the engine's `area`), each over the channel
area L Lx, at t = 5e3, 1e4, 2e4; the mass fraction left in the vapour; the largest overlap;
and any failure (placement at Phi = 0.9, EscapeError, BlowupError).

    python studies/yielding/packing.py > studies/yielding/packing.txt

Runs: d = 0.5 with the paper's numerics (Table S1 dt, 5-point Laplacian) and with
numerics = "fast" (9-point Laplacian at 0.9 of its bound), for the fast-numerics check; d = 0.1
and d = 2 with both too. flow = "imposed" (the relaxation is at Pe = 0, a pure Cahn-Hilliard
relaxation); one stokes relaxation at d = 0.5, Phi = 0.8 for comparison (the fluid on: the
droplets' own forces drive flow). One thread, seed 0.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import rustdrops

PHI0 = 2.0
L = 128
CHECKS = (5000.0, 10000.0, 20000.0)


def measure(sim: rustdrops.Simulation) -> dict[str, float]:
    area_ch = sim.config.L * sim.config.Lx_
    s2 = a_half = mass = body_mass = 0.0
    for i in range(sim.n):
        f, _ = sim.box_field(i)
        s2 += float((f * f).sum()) / PHI0**2
        a_half += float((f > PHI0 / 2).sum())
        mass += float(f.sum()) / PHI0
        body_mass += float(f[f > 0.1 * PHI0].sum()) / PHI0
    ov = sim.overlap_density()
    return {"phi2": s2 / area_ch, "half": a_half / area_ch,
            "vapour": 1.0 - body_mass / mass, "ov_max": float(ov.max())}


def case(d: float, phi: float, numerics: str, flow: str = "imposed") -> list[str]:
    cfg = rustdrops.Config(L=L, d=d, Pe=0.0, packing_fraction=phi, numerics=numerics,
                           flow=flow, seed=0, threads=1, t_relax=0)
    t0 = time.perf_counter()
    rows = []
    try:
        sim = rustdrops.Simulation(cfg)
    except Exception as e:  # placement
        return [f"| {d} | {phi} | {numerics} | {flow} | - | - | - | failed: "
                f"{type(e).__name__}: {e} | | | | |"]
    n = sim.n
    nominal = n * np.pi * cfg.R**2 / (L * cfg.Lx_)
    done = 0.0
    for t in CHECKS:
        try:
            sim.relax(t - done)
        except Exception as e:
            rows.append(f"| {d} | {phi} | {numerics} | {flow} | {n} | {nominal:.4f} | "
                        f"{t:g} | failed: {type(e).__name__}: {str(e)[:120]} | | | | |")
            return rows
        done = t
        m = measure(sim)
        rows.append(f"| {d} | {phi} | {numerics} | {flow} | {n} | {nominal:.4f} | {t:g} | "
                    f"{m['phi2']:.4f} | {m['half']:.4f} | {m['vapour']:.4f} | "
                    f"{m['ov_max']:.3g} | {time.perf_counter() - t0:.0f} |")
    return rows


def main() -> None:
    print("| d | Phi | numerics | flow | N | nominal N pi R^2/(L Lx) | t | "
          "sum phi^2/phi0^2 / (L Lx) | area phi > phi0/2 / (L Lx) | vapour mass fraction | "
          "max overlap density | wall s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    cases = [(0.5, p, num, "imposed") for p in (0.67, 0.8, 0.9) for num in ("paper", "fast")]
    cases += [(0.5, 0.8, "paper", "stokes")]
    cases += [(d, p, num, "imposed") for d in (2.0, 0.1) for p in (0.67, 0.8, 0.9)
              for num in ("fast", "paper")]
    only = sys.argv[1:]
    for c in cases:
        if only and str(c[0]) not in only:
            continue
        for r in case(*c):
            print(r, flush=True)


if __name__ == "__main__":
    main()
