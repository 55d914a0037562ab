"""The dt ladder of ``target_error`` on the default scene after 500, 1000 and 2000 units of
relaxation (Euler), and the dt chosen for a few targets (docs/performance.md section 8).

    python benchmarks/target_error_ladder.py | tee benchmarks/results/target_error_ladder.txt
"""

from __future__ import annotations

import rustdrops
from rustdrops.timestep import describe, select_dt


def main() -> None:
    for t_relax in (500, 1000, 2000):
        cfg = rustdrops.Config(t_relax=t_relax)
        sim = rustdrops.Simulation(cfg)
        sim.relax()
        for target in (1e-3, 3e-5, 1e-6):
            ch = select_dt(sim, cfg, target)
            print(f"t_relax={t_relax} {describe(ch)}")
        print(f"t_relax={t_relax} ladder " + ", ".join(
            f"dt={lv.dt:g}: {lv.err_vpar:.3g}" for lv in ch.levels))


if __name__ == "__main__":
    main()
