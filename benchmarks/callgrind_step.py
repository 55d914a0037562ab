"""The stepping of the bench scene (packing 0.67, d = 0.5, 1 thread) for instruction counts:

    valgrind --tool=callgrind --collect-atstart=no '--toggle-collect=*advance_steps*' \
        python benchmarks/callgrind_step.py 128 40 [flow=stokes flow_every=4 ...]

Extra KEY=VALUE arguments replace config keys (numbers are parsed as int, then float).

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
    extra: dict[str, object] = {}
    for kv in sys.argv[3:]:
        k, v = kv.split("=", 1)
        for cast in (int, float, str):
            try:
                extra[k] = cast(v)
                break
            except ValueError:
                continue
    sim = rustdrops.Simulation(bench_config(L, 1).replace(**extra))
    # no relaxation: every counted step is a drive step (the first one solves the flow)
    sim.step(steps)


if __name__ == "__main__":
    main()
