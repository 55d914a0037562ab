"""The stepping of the bench scene (packing 0.67, d = 0.5, 1 thread) for instruction counts:

    valgrind --tool=callgrind --collect-atstart=no '--toggle-collect=*advance_steps*' \
        python benchmarks/callgrind_step.py 128 40

Instruction counts are repeatable whatever else the machine runs, unlike wall times; results in
benchmarks/results/ab_engine_core.txt.
"""

from __future__ import annotations

import sys

import rustdrops
from rustdrops.bench import bench_config


def main() -> None:
    L = int(sys.argv[1]) if len(sys.argv) > 1 else 128
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 40
    sim = rustdrops.Simulation(bench_config(L, 1))
    sim.relax(5)
    sim.step(steps)


if __name__ == "__main__":
    main()
