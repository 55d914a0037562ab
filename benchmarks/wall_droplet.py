"""Issue 11 item 8, a first look: one droplet near a wall under flow = "stokes" beside the same
scene under "imposed" -- deformation, tilt, lag behind the imposed-flow droplet, lateral drift
-- and the same at Pe = 0 (a neutral-wetting wall beside a droplet drives a capillary flow).

    python benchmarks/wall_droplet.py > benchmarks/results/wall_droplet.txt

L = 64, d = 2, R = 8, the droplet's centre 12 sites from the lower wall; Pe d = 50 (Pe = 25);
eta chosen for Ca = 0.1 and 0.3 (Ca = 6 eta Pe d M R / (L^2 xi)).
"""

from __future__ import annotations

import math

import numpy as np
import rustdrops


def shape(o: dict) -> tuple[float, float]:
    """(axis ratio, tilt in degrees) from the second moments."""
    a, b, c = o["Ixx"], o["Ixy"], o["Iyy"]
    tr, det = a + c, a * c - b * b
    disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
    l1, l2 = tr / 2 + disc, tr / 2 - disc
    return math.sqrt(l1 / max(l2, 1e-300)), 0.5 * math.degrees(math.atan2(2 * b, a - c))


def run(flow: str, Pe: float, eta: float, T: float) -> dict:
    cfg = rustdrops.Config(L=64, d=2.0, Pe=Pe, centers=[(32.0, 12.0)], t_relax=1000,
                           flow=flow, eta=eta)
    s = rustdrops.Simulation(cfg)
    s.relax()
    o0 = s.observe().to_pylist()[0]
    s.advance(T)
    o = s.observe().to_pylist()[0]
    ar, tilt = shape(o)
    ux, uy = s.velocity()
    return dict(x=o["x"] - o0["x"], y=o["y"] - o0["y"], ar=ar, tilt=tilt,
                umax=float(max(np.abs(ux).max(), np.abs(uy).max())), Ca=s.derived()["Ca"],
                V=s.derived()["V"])


def main() -> None:
    T = 2000.0
    L, ped, M, R, xi = 64, 50.0, 0.1, 8.0, 2.0
    for Ca in (0.1, 0.3):
        eta = Ca * L * L * xi / (6 * ped * M * R)
        imp = run("imposed", 25.0, eta, T)
        sto = run("stokes", 25.0, eta, T)
        print(f"Pe d = 50, Ca = {sto['Ca']:.3f} (eta = {eta:.3g}), {T:g} time units from y0 = 12:")
        for name, r in (("imposed", imp), ("stokes", sto)):
            print(f"  {name:8s} dx = {r['x']:8.3f}  dy = {r['y']:+.4f}  axis ratio = "
                  f"{r['ar']:.4f}  tilt = {r['tilt']:+6.2f} deg")
        print(f"  lag of the stokes droplet behind the imposed one: {imp['x'] - sto['x']:.3f} "
              f"sites ({(imp['x'] - sto['x']) / imp['x'] * 100:.2f} % of its path)")
    for eta in (6.8, 680.0):
        imp = run("imposed", 0.0, eta, T)
        sto = run("stokes", 0.0, eta, T)
        print(f"Pe = 0, eta = {eta:g}: dy imposed {imp['y']:+.2e}, stokes {sto['y']:+.2e}; "
              f"stokes max|u| = {sto['umax']:.2e}")


if __name__ == "__main__":
    main()
