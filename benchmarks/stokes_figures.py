"""The example figures of the flow outputs in docs/hydrodynamics.md ("Outputs"):
docs/figures/stokes_snapshot_streamlines.png and docs/figures/stokes_velocity_profiles.png.

    python benchmarks/stokes_figures.py [RUN_DIR]     # about 10 s; RUN_DIR default: a temporary one

It runs these three commands and copies the two pictures to docs/figures/:

    rustdrops run --set L=64 --set d=0.5 --set Pe=6.4 --set flow=stokes --set eta=170 \\
        --set t_relax=2000 --set t_sim=10000 --set snapshot_every=1000 --out RUN_DIR
    rustdrops plot RUN_DIR                                   # plots/velocity_profiles.png
    rustdrops snapshot RUN_DIR --t 10000 --flow streamlines  # plots/snapshot_t10000_streamlines.png

L = 64 with the default packing (0.67, 14 droplets), d = 0.5, Pe = 6.4 (Pe d = 3.2); eta = 170 is
the default 680 scaled by (64/128)^2, the same Ca as the default scene at L = 128 (Ca = 0.33). One
seed, 1e4 time units, the second half analysed: a picture, not a measurement.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from rustdrops.cli import main as cli

FIGURES = Path(__file__).resolve().parent.parent / "docs" / "figures"
SETTINGS = ("L=64", "d=0.5", "Pe=6.4", "flow=stokes", "eta=170", "t_relax=2000", "t_sim=10000",
            "snapshot_every=1000")


def make(run_dir: Path) -> list[Path]:
    """Run the scene into ``run_dir``, draw it and copy the two figures to docs/figures/."""
    sets = [a for s in SETTINGS for a in ("--set", s)]
    for argv in (["run", *sets, "--out", str(run_dir)], ["plot", str(run_dir)],
                 ["snapshot", str(run_dir), "--t", "10000", "--flow", "streamlines"]):
        print("rustdrops", " ".join(argv), flush=True)
        if cli(argv) != 0:
            raise SystemExit(f"rustdrops {argv[0]} failed")
    out = []
    for src, name in (("velocity_profiles.png", "stokes_velocity_profiles.png"),
                      ("snapshot_t10000_streamlines.png", "stokes_snapshot_streamlines.png")):
        dst = FIGURES / name
        shutil.copyfile(run_dir / "plots" / src, dst)
        print(f"wrote {dst} ({dst.stat().st_size // 1024} kB)")
        out.append(dst)
    return out


if __name__ == "__main__":
    if len(sys.argv) > 1:
        make(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as tmp:
            make(Path(tmp) / "run")
