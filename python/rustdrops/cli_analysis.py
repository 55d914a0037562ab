"""``rustdrops analyze | plot | snapshot | movie``: observables and pictures of a run."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .errors import ConfigError

#: the --flow overlays of snapshot and movie (rustdrops.plots.FLOW_OVERLAYS; not imported
#: from there to keep matplotlib out of the CLI's start-up)
FLOW_CHOICES = ("none", "speed", "streamlines")


def _droplets(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        return [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"--track: expected comma-separated droplet indices, got {text!r}",
                          "track") from None


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "analyze", help="compute the paper's observables of a run (DIR/observables.parquet)",
        description="Compute every observable of a run directory (velocities, gamma_2, MSD, "
        "Psi', Psi_L, Psi_6, chi, defects, overlap potential, P(y)) and write "
        "DIR/observables.parquet (one row: config keys + scalars) plus timeseries.parquet, "
        "msd.parquet, chi.parquet, velocity_pdf.parquet, momentum_profile.parquet, "
        "overlap_potential.parquet, overlap_kymograph.parquet, tracks.parquet. "
        "See docs/observables.md.")
    p.add_argument("dir", type=Path, help="run directory (config.toml, trajectory.parquet)")
    p.add_argument("--t-eq", type=float, default=None,
                   help="start of the steady state (time units; default: half the run)")
    p.add_argument("--max-neighbour-frames", type=int, default=2000,
                   help="Delaunay observables on at most this many evenly strided samples "
                   "(0 = every sample; default 2000)")
    p.add_argument("--track", default=None, metavar="I,J,...",
                   help="droplets to track (transverse displacement, axis ratio); default: "
                   "the defects of the first sample")
    p.set_defaults(func=_analyze)

    p = sub.add_parser("plot", help="PNG panels of a run (DIR/plots/*.png)",
                       description="Write the paper's panels for one run to DIR/plots/: "
                       "velocity time series, velocity PDF, overlap kymograph and U_O(x), "
                       "chi(t), P(y), the fluid's and the droplets' velocity profiles u_x(y) "
                       "(velocity_profiles.png), Psi_6(t), MSD, tracked droplets. Runs "
                       "'analyze' first if needed.")
    p.add_argument("dir", type=Path)
    p.add_argument("--droplet", type=int, default=0, help="droplet of the velocity time series")
    p.add_argument("--t-eq", type=float, default=None, help="re-analyse with this t_eq")
    p.set_defaults(func=_plot)

    p = sub.add_parser("snapshot", help="draw the droplet fields at time T (PNG)",
                       description="Draw the stored field snapshot nearest to time T: droplet "
                       "fields with outlines, Delaunay bonds, defects (interior droplets with "
                       "coordination != 6) and a reference droplet (red star); with --flow, "
                       "the fluid too (the stored streamfunction of a stokes run, the "
                       "Poiseuille profile of an imposed one).")
    p.add_argument("dir", type=Path)
    p.add_argument("--t", type=float, required=True, help="time (nearest snapshot is used)")
    p.add_argument("--droplet", type=int, default=0, help="reference droplet (red star)")
    p.add_argument("--out", type=Path, default=None,
                   help="PNG path (default DIR/plots/snapshot_t<T>.png, "
                   "snapshot_t<T>_<FLOW>.png with --flow)")
    p.add_argument("--flow", choices=FLOW_CHOICES, default="none",
                   help="fluid overlay: none (default), speed (|u| as the colour layer under "
                   "the outlines) or streamlines (contour lines of the streamfunction)")
    p.set_defaults(func=_snapshot)

    p = sub.add_parser("movie", help="MP4 (or GIF) of the field snapshots",
                       description="Render every stored snapshot (at most --max-frames) as a "
                       "movie: MP4 via imageio-ffmpeg, GIF if that is unavailable or --gif.")
    p.add_argument("dir", type=Path)
    p.add_argument("--out", type=Path, default=None, help="default DIR/movie.mp4")
    p.add_argument("--fps", type=int, default=10)
    p.add_argument("--max-frames", type=int, default=300)
    p.add_argument("--droplet", type=int, default=0, help="reference droplet (red star)")
    p.add_argument("--gif", action="store_true", help="write a GIF instead of an MP4")
    p.add_argument("--flow", choices=FLOW_CHOICES, default="none",
                   help="fluid overlay, as for 'snapshot' (speed colour scale 0 to 1.1 Pe)")
    p.set_defaults(func=_movie)


def _analyze(args: argparse.Namespace) -> int:
    from .observables import analyze

    if args.t_eq is not None and not math.isfinite(args.t_eq):
        raise ConfigError(f"--t-eq: must be finite, got {args.t_eq}", "t_eq")
    if args.max_neighbour_frames < 0:
        raise ConfigError("--max-neighbour-frames: must be >= 0", "max_neighbour_frames")
    r = analyze(args.dir, args.t_eq, max_neighbour_frames=args.max_neighbour_frames or None,
                track=_droplets(args.track))
    keys = ("V_par", "V", "gamma2", "gamma2_vx", "Psi_prime", "Psi_L", "Psi_6", "MSD_final",
            "n_defects", "n_57_pairs", "chi_final", "axis_ratio")
    print(f"{args.dir}: t_eq = {r['t_eq']:g}, {r['n_steady']} of {r['n_samples']} samples, "
          f"yielded = {r['yielded']}, string_like = {r['string_like']}")
    print("  " + ", ".join(f"{k} = {r[k]:.4g}" for k in keys if k in r))
    print(f"wrote {args.dir / 'observables.parquet'} ({r['analysis_seconds']:.1f} s)")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from .plots import plot_run

    files = plot_run(args.dir, droplet=args.droplet, t_eq=args.t_eq)
    print(f"wrote {len(files)} figures to {files[0].parent}")
    return 0


def _snapshot(args: argparse.Namespace) -> int:
    from .plots import snapshot

    print(f"wrote {snapshot(args.dir, args.t, droplet=args.droplet, out=args.out, flow=args.flow)}")
    return 0


def _movie(args: argparse.Namespace) -> int:
    from .plots import movie

    if args.fps < 1 or args.max_frames < 1:
        raise ConfigError("--fps and --max-frames must be >= 1", "fps")
    path = movie(args.dir, out=args.out, fps=args.fps, max_frames=args.max_frames,
                 droplet=args.droplet, gif=args.gif, flow=args.flow)
    print(f"wrote {path}")
    return 0
