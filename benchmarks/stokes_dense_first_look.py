"""A first look at the dense default scene (L = 128, packing 0.67, d = 0.5) under
flow = "stokes" (default eta = 680) beside "imposed", at three Pe (Pe d = 0.4, 3.2, 12.8):
<V_par>/Pe-scale, gamma2, Q/Q0, wall stress and the fluid's centreline speed.

    python benchmarks/stokes_dense_first_look.py > benchmarks/results/stokes_dense_first_look.txt

One seed, t_relax = 5000, t_sim = 20000 (second half analysed): a first look, not a converged
study (issue 13 is the study).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import rustdrops
from rustdrops.observables import analyze, fluid_profile


def main() -> None:
    print("| Pe | Pe d | flow | V_par | gamma2 | Q/Q0 | wall stress / (G L/2) | "
          "fluid u(L/2) / (Pe V) |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for pe in (0.8, 6.4, 25.6):
            for flow in ("imposed", "stokes"):
                cfg = rustdrops.Config(L=128, packing_fraction=0.67, d=0.5, Pe=pe,
                                       t_relax=5000, t_sim=20000, sample_every=100,
                                       flow=flow, overlap_every=0, snapshot_every=0)
                d = Path(tmp) / f"{flow}-{pe}"
                rustdrops.run(cfg, d)
                r = analyze(d, max_neighbour_frames=50)
                y, u = fluid_profile(d, r["t_eq"])
                uc = float(u[len(u) // 2]) / (pe * cfg.V)
                print(f"| {pe:g} | {pe * 0.5:g} | {flow} | {r['V_par']:.4g} | "
                      f"{r['gamma2']:.3g} | {r['Q_rel']:.4f} | "
                      f"{r['wall_stress'] / r['wall_stress_empty']:.4f} | {uc:.4f} |",
                      flush=True)


if __name__ == "__main__":
    main()
