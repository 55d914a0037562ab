"""Median site-updates/s per variant and scene from benchmarks/results/savings.txt."""

from __future__ import annotations

import re
import statistics
import sys
from collections import defaultdict

vals: dict[tuple[str, str], list[float]] = defaultdict(list)
variant = ""
for line in open(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/savings.txt"):
    m = re.match(r"\[(.*)\]", line.strip())
    if m:
        variant = m.group(1)
        continue
    m = re.search(r"packing=([\d.]+) N=(\d+).*: ([\d.e+]+) site", line)
    if m:
        vals[(variant, f"packing {m.group(1)} (N={m.group(2)})")].append(float(m.group(3)))
print(f"{'variant':<50} {'scene':<22} {'median sup/s':>12} {'rounds':>6}")
for (v, sc), xs in vals.items():
    print(f"{v:<50} {sc:<22} {statistics.median(xs):>12.3e} {len(xs):>6}")
