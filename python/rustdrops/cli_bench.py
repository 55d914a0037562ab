"""``rustdrops bench`` (whole-scene step rate beside a NumPy baseline and a tight reference
kernel, measured in the same run) and ``rustdrops stability`` (explicit-Euler dt bounds)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .config import Config, parse_value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="measure the engine's site-updates/s against NumPy and a reference kernel",
        description="Benchmark whole scenes (packing 0.67, d = 0.5 unless overridden) on each "
        "L and thread count. Reports site-updates/s (droplets x box sites x steps / wall "
        "time), wall seconds per simulated time unit, the explicit-Euler dt bound, the rate of "
        "a tight reference kernel (one explicit Cahn-Hilliard update given h) on the same boxes "
        "and the engine's fraction of it, and the time per unit of a straightforward full-grid "
        "NumPy implementation of the same equations (benchmarks/numpy_baseline.py; needs a "
        "source checkout) with the speed-up over it, and numerics = \"fast\" (9-point Laplacian "
        "at 0.9 of its dt bound) from the same state beside the config's own numerics. Engine, "
        "fast twin and reference are interleaved --repeat times and medians reported.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--L", dest="sizes", type=int, nargs="+", default=[128, 256, 512],
                   help="channel widths (default: 128 256 512)")
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                   help="thread counts (default: 1 2)")
    p.add_argument("--units", type=float, default=10.0,
                   help="simulated time units per timed repeat (default 10)")
    p.add_argument("--repeat", type=int, default=5, help="timed repeats (default 5)")
    p.add_argument("--no-numpy", action="store_true", help="skip the NumPy baseline")
    p.add_argument("--numpy-max-droplets", type=int, default=64,
                   help="NumPy steps at most this many droplets and scales by N/k (default 64)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config key of every scene (e.g. --set laplacian=9pt)")
    p.add_argument("--no-fast", action="store_true",
                   help='skip the numerics = "fast" twin (by default it is timed beside the '
                   "config's own numerics, from the same state)")
    p.add_argument("--json", type=Path, default=None, help="also write the rows as JSON")
    p.set_defaults(func=_bench)

    s = sub.add_parser(
        "stability",
        help="print the explicit-Euler stability bound of a config",
        description="Print dt, the explicit-Euler stability bound for the config's dynamics "
        "and Laplacian (CH: 2/(M lam (2 alpha + 8 eps + kappa lam)), AC: 2/(M (2 alpha + 8 eps "
        "+ kappa lam)), lam = 8 for 5pt, 16/3 for 9pt), the margin bound/dt, the bounds for the "
        "other dynamics/stencils, and the advective Courant number vmax dt.",
    )
    s.add_argument("config", nargs="?", help="TOML file (default: the default scene)")
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=_stability)


def _bench(args: argparse.Namespace) -> int:
    from .bench import HEADER, rows_to_dicts, run_bench

    overrides = {}
    for item in args.overrides:
        if "=" not in item:
            from .errors import ConfigError

            raise ConfigError(f"--set: expected key=value, got {item!r}", "--set")
        k, v = item.split("=", 1)
        overrides[k.strip()] = parse_value(v.strip())
    print("# shared machines give noisy timings: medians of --repeat interleaved runs")
    print(HEADER)
    sys.stdout.flush()
    rows = run_bench(
        sizes=tuple(args.sizes), threads=tuple(args.threads), units=args.units,
        repeats=args.repeat, numpy=not args.no_numpy,
        numpy_max_droplets=args.numpy_max_droplets, overrides=overrides, fast=not args.no_fast,
        log=lambda line: (print(line), sys.stdout.flush()),
    )
    if args.json is not None:
        args.json.write_text(json.dumps(rows_to_dicts(rows), indent=1))
        print(f"wrote {args.json}")
    return 0


def _stability(args: argparse.Namespace) -> int:
    from .bench import stability_report

    cfg = Config.load(args.config) if args.config else Config()
    cfg = cfg.with_overrides(args.overrides)
    rep = stability_report(cfg)
    if args.json:
        print(json.dumps(rep, indent=1))
        return 0
    print(f"dt = {rep['dt']:g} ({rep['dynamics']}, {rep['laplacian']} Laplacian)")
    print(f"explicit-Euler bound dt_max = {rep['dt_bound']:.5g}  (margin dt_max/dt = "
          f"{rep['margin']:.3g})")
    for k, v in rep["bounds"].items():
        print(f"  {k:<20} dt_max = {v:.5g}")
    print(f"advective Courant number vmax dt = {rep['courant']:.3g} (limit 0.1)")
    return 0
