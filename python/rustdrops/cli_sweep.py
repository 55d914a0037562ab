"""``rustdrops sweep`` and ``rustdrops phase-diagram``."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from .errors import ConfigError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a grid of configurations on Dask (local cores, a scheduler, or SLURM)",
        description="Run every point of SWEEP.toml, each in DIR/key=value/.../ (hive layout: "
        "polars.scan_parquet('DIR/**/observables.parquet', hive_partitioning=True) reads the "
        "sweep as one table). Sections: [base] config keys; [grid] key = [values] (cartesian "
        "product); [[points]] sub-grids (each combined with every [grid] combination); "
        "[analysis] t_eq; [sweep] layout, checkpoint_every, threads; [cluster] SLURM "
        "(type, queue, cores, memory, walltime, jobs, account, job_extra_directives; needs "
        "pip install 'rustdrops[slurm]'). Re-running skips finished points (observables."
        "parquet present) and resumes killed ones from their checkpoint. A failed point "
        "leaves DIR/.../error.txt and a row in DIR/sweep_status.parquet; the others go on.",
    )
    p.add_argument("sweep", type=Path, help="sweep definition (TOML)")
    p.add_argument("--out", required=True, type=Path, help="sweep directory")
    p.add_argument("--dry-run", action="store_true",
                   help="list the points, their state and estimated wall time, from a short "
                   "measured rate of each point's own numerics (points grouped into classes of "
                   "equal cost per step: dt, box, droplets, stencil, integrator, flow; each "
                   "class timed once on one thread, about 0.6 s) and the wall time on --workers "
                   "(longest points first); run nothing")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="join a running Dask scheduler (e.g. tcp://host:8786) instead of "
                   "starting a local cluster")
    p.add_argument("--workers", type=int, default=None,
                   help="local cluster size (default: all cores; one single-threaded "
                   "simulation per worker)")
    p.add_argument("--reanalyse", action="store_true",
                   help="recompute observables.parquet of finished points (no re-running)")
    p.set_defaults(func=_sweep)

    q = sub.add_parser(
        "phase-diagram",
        help="phase boundaries, Pe*d, Pe*(d) and a (d, Pe) diagram from a sweep directory",
        description="SI 'Phase Diagram Construction': for each d, the Pe where an observable "
        "crosses a threshold, by linear interpolation between the two points nearest to the "
        "threshold; error bars from bootstrap resamples over runs (seeds). Writes "
        "DIR/phase_boundaries.parquet, DIR/phase_diagram.png and DIR/Pe_star.png; prints the "
        "mean Pe*d of each boundary (paper: 0.39 yielding, 3.55 string-like).",
    )
    q.add_argument("dir", type=Path, help="sweep directory (holds */observables.parquet), or a "
                   "Parquet table with one row per run and columns d, Pe and the observables "
                   "(e.g. studies/yielding/analyse.py's control-subtracted points.parquet)")
    q.add_argument("--yield-observable", default="V_par", help="default: V_par")
    q.add_argument("--yield-threshold", type=float, default=2.5e-3, help="default: 2.5e-3")
    q.add_argument("--string-observable", default="gamma2", help="default: gamma2")
    q.add_argument("--string-threshold", type=float, default=1.0, help="default: 1")
    q.add_argument("--bootstrap", type=int, default=500, help="resamples (default 500)")
    q.add_argument("--seed", type=int, default=0, help="bootstrap RNG seed")
    q.add_argument("--out", type=Path, default=None,
                   help="where to write the table and figures (default: DIR, or the table's "
                   "folder)")
    q.add_argument("--select", action="append", default=[], metavar="KEY=VALUE",
                   help="use only the runs with this value of a column (repeatable), e.g. "
                   "--select L=128; all runs at one (d, Pe) are otherwise treated as seeds")
    q.add_argument("--fss", action="store_true",
                   help="also fit the finite-size-scaling collapse of Psi_prime over L "
                   "(needs several L at one d)")
    q.add_argument("--fss-d", type=float, default=None, help="the d of the FSS fit")
    q.set_defaults(func=_phase)


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import SweepSpec, dry_run, run_sweep

    spec = SweepSpec.load(args.sweep)
    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers: must be >= 1", "--workers")
    if args.dry_run:
        dry_run(spec, args.out, workers=args.workers)
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    if args.sweep.resolve() != (args.out / "sweep.toml").resolve():
        shutil.copyfile(args.sweep, args.out / "sweep.toml")  # how this directory was made
    res = run_sweep(spec, args.out, scheduler=args.scheduler, workers=args.workers,
                    reanalyse=args.reanalyse)
    return 1 if any(r["status"] == "failed" for r in res.values()) else 0


def _phase(args: argparse.Namespace) -> int:
    from .phase import phase_diagram_command

    return phase_diagram_command(args)
