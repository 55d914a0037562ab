"""The yielding study's rough-walled scene (Phi = 0.9, 74 boxes of which 2 frozen, L = 128,
stokes, fast numerics) relaxed T time units with the fluid on, for instruction counts of the
stepping with obstacles and overlapping boxes (the flow's per-box force pass, the obstacle
solve), which the bench scene (dilute, no obstacles) does not exercise:

    RAYON_NUM_THREADS=1 valgrind --tool=callgrind python benchmarks/callgrind_rough.py [T]
    callgrind_annotate --inclusive=yes callgrind.out.* | grep rustdrops_core

Against another build: PYTHONPATH=DIR holding a copy of python/rustdrops with that build's
extension. Results: benchmarks/results/callgrind_rough.txt.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import rustdrops

SCENE = Path(__file__).parent.parent / "studies/yielding/stage5_rough_stokes_phi0.9_s0.toml"


def main() -> None:
    t = float(sys.argv[1]) if len(sys.argv) > 1 else 520.0
    b = tomllib.loads(SCENE.read_text())["base"]
    b.update(t_relax=t, t_sim=0, Pe=0.4)
    for k in ("overlap_every", "snapshot_every"):
        b.pop(k, None)
    rustdrops.Simulation(rustdrops.Config(**b)).relax()


if __name__ == "__main__":
    main()
