"""Summary of benchmarks/ab_bench.sh: median site-updates/s of each build per (L, threads) over
the interleaved rounds, and new/old.

    python benchmarks/ab_summary.py OUTDIR
"""

from __future__ import annotations

import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def main() -> None:
    out = Path(sys.argv[1])
    rates: dict[tuple[str, int, int], list[float]] = defaultdict(list)
    for f in sorted(out.glob("*.json")):
        build = f.stem.split("-")[0]
        for row in json.loads(f.read_text()):
            rates[(build, int(row["L"]), int(row["threads"]))].append(float(row["engine_sups"]))
    keys = sorted({(L, th) for (_, L, th) in rates})
    print("| L | threads | old site-upd/s | new site-upd/s | new/old | rounds |")
    print("|---|---|---|---|---|---|")
    for L, th in keys:
        o, n = rates[("old", L, th)], rates[("new", L, th)]
        mo, mn = statistics.median(o), statistics.median(n)
        print(f"| {L} | {th} | {mo:.3e} | {mn:.3e} | {mn / mo:.3f} | {len(n)} |")


if __name__ == "__main__":
    main()
