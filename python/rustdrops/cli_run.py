"""``rustdrops run``: run one scene to a directory."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .config import Config

DEFAULT_SCENE = """The default scene (no CONFIG): the paper's L = 128 channel at
packing fraction 0.67 (55 droplets, R = 8, xi = 2, eps = 0.05, M = 0.1), d = 0.5, Pe = 2
(Pe*d = 1, inside the paper's self-pinned range), Cahn-Hilliard dynamics, t_relax = 1e4 and
t_sim = 1e5 time units sampled every 100 (about a minute on 2 cores)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run",
        help="run one scene and write DIR/trajectory.parquet and DIR/config.toml",
        description="Run one scene. Writes DIR/trajectory.parquet (one row per droplet per "
        "sample), DIR/profiles.parquet, DIR/config.toml and, if enabled, overlap.parquet, "
        "snapshots.parquet, checkpoint.bin and final_state.bin.\n\n" + DEFAULT_SCENE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("config", nargs="?", help="TOML file with config keys (default: the "
                   "default scene)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override one config key (TOML value syntax; repeatable), "
                   "e.g. --set Pe=4 --set dynamics=allen-cahn")
    p.add_argument("--out", required=True, type=Path, help="run directory to write")
    p.add_argument("--resume", action="store_true",
                   help="continue from DIR/checkpoint.bin (needs checkpoint_every > 0)")
    p.add_argument("--start-from", type=Path, default=None, metavar="STATE",
                   help="start from a saved state instead of the config's placement: a run's "
                   "final_state.bin, a checkpoint.bin or a sweep's _relaxed/<hash>.bin (its "
                   "fields under this config's numerics and drive; the same droplets, box side "
                   "and channel; then t_relax, often 0, and t_sim)")
    p.add_argument("--keep-state", action="store_true",
                   help="write DIR/final_state.bin at the end (to continue with --start-from)")
    p.add_argument("--threads", type=int, default=None,
                   help="engine threads (overrides the config's 'threads'; 0 = all cores)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from .run import run

    cfg = Config.load(args.config) if args.config else Config()
    if args.threads is not None:
        args.overrides.append(f"threads={args.threads}")
    cfg = cfg.with_overrides(args.overrides)
    if not args.quiet:
        der = cfg.derived
        w, h = der["box"]
        steps = (cfg.t_relax + cfg.t_sim) / cfg.dt_
        dts = (f"dt chosen after relaxation for target_error = {cfg.target_error:g}"
               if cfg.target_error is not None else f"dt = {cfg.dt_}")
        fluid = (f"Stokes flow (eta = {cfg.eta:g}, Ca = {der['Ca']:.3g}), " if cfg.flow == "stokes"
                 else "")
        print(f"{cfg.n_droplets} droplets in {cfg.Lx_} x {cfg.L}, d = {cfg.d}, Pe = {cfg.Pe}, "
              f"{fluid}{cfg.dynamics}, {dts} (explicit bound {der['dt_bound']:.4g}), "
              f"boxes {w} x {h}, {cfg.n_droplets * w * h * steps:.2e} site-updates",
              file=sys.stderr)
    table = run(cfg, args.out, resume=args.resume, progress=None if not args.quiet else False,
                start=args.start_from, keep_state=args.keep_state)
    sel = args.out / "dt_selection.json"
    if cfg.target_error is not None and sel.is_file():
        from .timestep import DtChoice, describe

        print(describe(DtChoice.from_json(sel.read_text())), file=sys.stderr)
    print(f"wrote {args.out / 'trajectory.parquet'} ({table.num_rows} rows, "
          f"{cfg.n_droplets} droplets)")
    return 0
