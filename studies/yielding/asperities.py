"""Rough walls must roughen, not block (issue 13, item "Rough walls"): Q/Q0 of the frozen
droplets alone (no mobile droplets) under flow = "stokes", for candidate asperities, to choose
the rough walls of the yielding study (docs/yielding.md). Extends
benchmarks/rough_wall_obstacles.py (same method) to one asperity per wall, the aligned and
staggered arrangements, and the finite-size channels L = 64, 96.

    python studies/yielding/asperities.py > studies/yielding/asperities.txt

Asperities are frozen droplets of the scene's radius R = 8 (the engine gives every droplet the
same R); a frozen droplet keeps its initial field, a sharp disc (phi = phi0 within R of its
centre), clipped by the wall when the centre is nearer to it than R. The centre height y_c is
its distance from the wall: 0 (half a disc sunk into the wall), R/4, R/2, R (whole disc touching
the wall). The flow of the state as placed is solved once (Simulation.velocity(), drive on, at
Pe = 6.4: Q/Q0 does not depend on the drive, the obstacles are linear); Q0 is the empty channel's
flux at the same drive (the imposed flow's faces). Also listed: the asperity's height above
the wall (rows holding body, phi > phi0/2) and the channel area it takes, and, for scale, Q/Q0
of a smooth channel narrowed on both walls by the mean asperity thickness n a / Lx,
(1 - 2 n a/(L Lx))^3, and by the whole asperity height h, (1 - 2 h/L)^3.
"""

from __future__ import annotations

import numpy as np
import rustdrops

R = 8.0


def wall_centers(L: int, lx: int, n: int, yc: float, stagger: bool = True) -> list[list[float]]:
    """n asperities per wall, evenly spaced; the upper wall's shifted by half a spacing."""
    out: list[list[float]] = []
    for k in range(n):
        x = (k + 0.5) * lx / n
        out += [[x, yc], [(x + (lx / (2 * n) if stagger else 0.0)) % lx, L - yc]]
    return out


def measure(L: int, lx: int, n: int, yc: float, stagger: bool = True) -> dict[str, float]:
    centers = wall_centers(L, lx, n, yc, stagger)
    cfg = rustdrops.Config(L=L, Lx=lx, Pe=6.4, flow="stokes", centers=centers,
                           frozen=list(range(len(centers))), t_relax=0, threads=1)
    sim = rustdrops.Simulation(cfg)
    imp = rustdrops.Simulation(cfg.replace(flow="imposed"))
    q0 = imp.velocity()[0].mean(axis=1).sum()
    q = sim.velocity()[0].mean(axis=1).sum()
    body = sim.field(0) > 1.0  # phi0 / 2 = 1
    rows = np.nonzero(body.any(axis=1))[0]
    area = float(body.sum())
    return {"Q_rel": float(q / q0), "height": float(rows.max() + 1), "area": area,
            "narrowed": float((1 - 2 * n * area / (L * lx)) ** 3),
            "narrowed_h": float((1 - 2 * (rows.max() + 1) / L) ** 3)}


def main() -> None:
    print("# Q/Q0 of the frozen asperities alone (no mobile droplets), flow = stokes, R = 8")
    print("| L | Lx | per wall | y_c | arrangement | height h above wall | body area a each | "
          "Q/Q0 | (1 - 2 n a/(L Lx))^3 | (1 - 2 h/L)^3 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows = [(48, 48, 2, 8.0, True)]
    rows += [(128, 128, n, yc, True) for n in (1, 2, 4, 8) for yc in (0.0, 2.0, 4.0, 8.0)]
    rows += [(128, 128, 1, yc, False) for yc in (0.0, 2.0, 4.0)]
    # finite-size channels: one asperity per wall per Lx = L, and per Lx = 128
    rows += [(L, lx, n, yc, True) for L in (64, 96) for (lx, n) in ((L, 1), (128, 1))
             for yc in (0.0, 2.0)]
    for L, lx, n, yc, st in rows:
        m = measure(L, lx, n, yc, st)
        print(f"| {L} | {lx} | {n} | {yc:g} | {'staggered' if st else 'aligned'} | "
              f"{m['height']:g} | {m['area']:g} | {m['Q_rel']:.4f} | {m['narrowed']:.4f} | "
              f"{m['narrowed_h']:.4f} |", flush=True)


if __name__ == "__main__":
    main()
