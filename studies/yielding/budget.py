"""The cost of every sweep file of the yielding study, from `rustdrops sweep --dry-run
--workers 2` (a short measured rate of each point's own numerics), with the study's numerics
("fast", the files in studies/yielding/) and with the paper's (the same files written by
`make_sweeps.py --numerics paper --dir /tmp/yielding_paper`):

    python studies/yielding/make_sweeps.py --numerics paper --dir /tmp/yielding_paper
    python studies/yielding/budget.py > studies/yielding/budget.txt       # every file
    python studies/yielding/budget.py stage1_ >> studies/yielding/budget.txt  # names starting so

The rough, control_rough, mirror and fss families have one file per placement seed; their
seeds have the same droplet count, boxes and numerics, hence the same cost classes: only the
seed-0 file of each is dry-run and its estimate used for seeds 1 and 2 (marked "= s0").
One dry run at a time (about 3-10 s each: one class timed ~1 s).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
PAPER = Path("/tmp/yielding_paper")
PAT = re.compile(r"(\d+) points, (\d+) to run: .*?about ([\d.e+]+) core-s = .*?, "
                 r"([\d.e+]+) s \([^)]*\) on 2 worker")


def dry(path: Path) -> tuple[int, float, float]:
    """(points, core-hours, wall hours on 2 workers)."""
    r = subprocess.run([sys.executable, "-m", "rustdrops.cli", "sweep", str(path), "--out",
                        "/tmp/yielding_dry", "--dry-run", "--workers", "2"],
                       capture_output=True, text=True, check=True)
    m = PAT.search(r.stdout.replace("\n", " "))
    if not m:
        raise RuntimeError(f"{path}: no estimate in\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    return int(m.group(1)), float(m.group(3)) / 3600, float(m.group(4)) / 3600


def main() -> None:
    names = (HERE / "files.txt").read_text().split()
    if sys.argv[1:]:
        names = [n for n in names if n.startswith(tuple(sys.argv[1:]))]
    else:  # the stage-1 files repeat points of the full families: not counted twice
        names = [n for n in names if not n.startswith("stage1_")]
    print("| file | points | fast: core-h | fast: wall h on 2 workers | paper: core-h | "
          "paper: wall h on 2 workers |")
    print("|---|---|---|---|---|---|")
    tot = {"fast": [0.0, 0.0], "paper": [0.0, 0.0]}
    groups: dict[str, dict[str, list[float]]] = {}
    npts = 0
    for n in names:
        s0 = re.sub(r"_s[12]$", "_s0", n)
        cells = []
        for num, d in (("fast", HERE), ("paper", PAPER)):
            key = (num, s0)
            if key not in dry.__dict__:
                dry.__dict__[key] = dry(d / f"{s0}.toml")
            pts, ch, wh = dry.__dict__[key]
            tot[num][0] += ch
            tot[num][1] += wh
            fam = re.sub(r"_s\d$", "", n)
            g = groups.setdefault(fam, {"fast": [0.0, 0.0], "paper": [0.0, 0.0]})
            g[num][0] += ch
            g[num][1] += wh
            mark = " (= s0)" if s0 != n else ""
            cells += [f"{ch:.2f}{mark}", f"{wh:.2f}"]
        npts += pts
        print(f"| {n} | {pts} | " + " | ".join(cells) + " |", flush=True)
    print(f"| **total** | {npts} | {tot['fast'][0]:.1f} | {tot['fast'][1]:.1f} | "
          f"{tot['paper'][0]:.1f} | {tot['paper'][1]:.1f} |")
    print("\n# by family (seeds summed)\n")
    print("| family | fast: core-h | fast: wall h (2 workers) | paper: core-h | "
          "paper: wall h |")
    print("|---|---|---|---|---|")
    for fam, g in groups.items():
        print(f"| {fam} | {g['fast'][0]:.1f} | {g['fast'][1]:.1f} | {g['paper'][0]:.1f} | "
              f"{g['paper'][1]:.1f} |")


if __name__ == "__main__":
    main()
