"""Figures of one run (the paper's panels), snapshots of the droplet fields and movies.

All figures are drawn on their own Agg canvas (no pyplot, so importing this module leaves the
session's backend alone: inline plots in a notebook keep working) with fixed pixel sizes: panels
are ``PANEL_PX`` (640 x 480), snapshots and movie frames ``snapshot_size(cfg)`` (800 wide, height
a multiple of 16).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
from matplotlib.artist import setp
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .config import Config
from .errors import ConfigError
from .neighbours import delaunay_bonds
from .observables import analyze, load_config

PANEL_PX = (640, 480)
DPI = 100
PLOTS = ("velocity_timeseries", "velocity_pdf", "overlap", "chi", "momentum_profile", "psi6",
         "msd", "tracks")


def params_title(cfg: Config) -> str:
    return (f"L={cfg.L}, Lx={cfg.Lx_}, N={cfg.n_droplets}, d={cfg.d:g}, Pe={cfg.Pe:g}, "
            f"{cfg.dynamics}, seed={cfg.seed}")


def _figure(w_px: int, h_px: int) -> Figure:
    """A figure of w_px x h_px pixels on its own Agg canvas (not registered with pyplot)."""
    fig = Figure(figsize=(w_px / DPI, h_px / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _panel() -> tuple[Figure, Axes]:
    fig = _figure(*PANEL_PX)
    ax = fig.add_axes((0.13, 0.12, 0.82, 0.76))
    return fig, ax


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)  # no bbox_inches: keeps the pixel size fixed
    return path


def _read(d: Path, name: str) -> pl.DataFrame | None:
    f = d / f"{name}.parquet"
    return pl.read_parquet(f) if f.is_file() else None


def _needs_analysis(d: Path) -> bool:
    obs = d / "observables.parquet"
    traj = d / "trajectory.parquet"
    return not obs.is_file() or (traj.is_file() and traj.stat().st_mtime > obs.stat().st_mtime)


def plot_run(run_dir: str | Path, *, droplet: int = 0, t_eq: float | None = None,
             out_dir: str | Path | None = None) -> list[Path]:
    """Write the panels of one run to ``run_dir/plots/`` (analysing it first if needed)."""
    d = Path(run_dir)
    cfg = load_config(d)
    if t_eq is not None or _needs_analysis(d):
        analyze(d, t_eq)
    obs = pl.read_parquet(d / "observables.parquet").row(0, named=True)
    out = Path(out_dir) if out_dir is not None else d / "plots"
    out.mkdir(parents=True, exist_ok=True)
    title = params_title(cfg)
    t_eq_v = float(obs["t_eq"])
    written: list[Path] = []
    if not 0 <= droplet < cfg.n_droplets:
        raise ConfigError(f"droplet: must be in 0..{cfg.n_droplets - 1}, got {droplet}",
                          "droplet")

    # (a) velocity time series of one droplet, Fig 2a
    tr = pl.read_parquet(d / "trajectory.parquet", columns=["t", "droplet", "vx"]).filter(
        pl.col("droplet") == droplet).sort("t")
    ts = pl.read_parquet(d / "timeseries.parquet")
    fig, ax = _panel()
    ax.plot(tr["t"], tr["vx"].to_numpy() / cfg.V, lw=0.8, color="tab:orange",
            label=f"droplet {droplet}: $v_{{x}}/V$")
    ax.plot(ts["t"], ts["V_par"], lw=1.0, color="k", label=r"all droplets: $v_\parallel(t)$")
    ax.axvline(t_eq_v, color="grey", ls=":", lw=1, label=r"$t_{eq}$")
    ax.set_xlabel(r"time $t$ [$\Delta t$]")
    ax.set_ylabel(r"velocity $v_\parallel$ [$V = M\epsilon/L$]")
    ax.set_title(f"velocity time series\n{title}", fontsize=9)
    ax.legend(fontsize=8)
    written.append(_save(fig, out / "velocity_timeseries.png"))

    # (b) velocity PDF, Fig 2b
    pdf = pl.read_parquet(d / "velocity_pdf.parquet")
    fig, ax = _panel()
    for comp, lab, g in (("speed", r"$|\mathbf{v}|/V$", obs["gamma2"]),
                         ("vx", r"$v_x/V$", obs["gamma2_vx"])):
        p = pdf.filter(pl.col("component") == comp)
        ok = p["pdf"].to_numpy() > 0
        ax.semilogy(p["v"].to_numpy()[ok], p["pdf"].to_numpy()[ok], "o-", ms=2.5, lw=0.8,
                    label=rf"{lab}, $\gamma_2$ = {g:.2f}")
    ax.set_xlabel(r"droplet velocity $v$ [$V$]")
    ax.set_ylabel(r"PDF [$V^{-1}$]")
    ax.set_title(f"velocity PDF (t >= {t_eq_v:g})\n{title}", fontsize=9)
    ax.legend(fontsize=8)
    written.append(_save(fig, out / "velocity_pdf.png"))

    # (c, d) overlap kymograph and U_O(x), Fig 2c,d
    ky = _read(d, "overlap_kymograph")
    up = _read(d, "overlap_potential")
    fig = _figure(*PANEL_PX)
    a1 = fig.add_axes((0.13, 0.42, 0.70, 0.46))
    a2 = fig.add_axes((0.13, 0.09, 0.70, 0.24), sharex=a1)
    if ky is not None and up is not None and ky.height:
        O = np.asarray(ky["O"].to_list(), dtype=np.float64)
        t_o = ky["t"].to_numpy()
        im = a1.imshow(O, aspect="auto", origin="lower", cmap="magma",
                       extent=(0, O.shape[1], t_o[0], t_o[-1] if len(t_o) > 1 else t_o[0] + 1))
        cax = fig.add_axes((0.85, 0.42, 0.03, 0.46))
        fig.colorbar(im, cax=cax, label=r"$O(x,t;y_0)$ [$\epsilon$]")
        a2.plot(up["x"], up["U_O"], color="k", lw=1)
        a2.set_ylabel(r"$U_O(x)$ [$\epsilon$]")
        y0 = obs.get("overlap_y0", float("nan"))
        a1.set_title(f"overlap kymograph, slice y0={y0:g}..{y0 + 2 * cfg.R:g}\n{title}",
                     fontsize=9)
    else:
        a1.text(0.5, 0.5, "no overlap.parquet (overlap_every = 0)", ha="center",
                transform=a1.transAxes)
        a1.set_title(f"overlap kymograph\n{title}", fontsize=9)
    a1.set_ylabel(r"time $t$ [$\Delta t$]")
    a2.set_xlabel(r"$x$ [$\Delta x$]")
    setp(a1.get_xticklabels(), visible=False)
    written.append(_save(fig, out / "overlap.png"))

    # (e) chi(t), Fig 2e
    chi = pl.read_parquet(d / "chi.parquet")
    fig, ax = _panel()
    ax.plot(chi["lag"], chi["chi"], color="tab:blue", lw=1.2)
    ax.set_ylim(0, 1.05)
    ax.set_xlabel(r"lag $t$ [$\Delta t$]")
    ax.set_ylabel(r"$\chi(t)$ (out-of-lane neighbours kept)")
    ax.set_title(f"neighbour persistence, $\\delta_{{cross}} = R/2$\n{title}", fontsize=9)
    written.append(_save(fig, out / "chi.png"))

    # (f) P(y), Fig 2f
    mp = _read(d, "momentum_profile")
    fig, ax = _panel()
    ax.set_position((0.12, 0.12, 0.74, 0.76))  # room for the right-hand axis label
    if mp is not None:
        ax.plot(mp["y"], mp["P"], color="tab:green", lw=1.2, label="P(y)")
        yy = np.linspace(0, cfg.L, 200)
        ax.set_xlim(0, cfg.L)
        ax2 = ax.twinx()
        ax2.plot(yy, cfg.Pe * 4 * yy * (cfg.L - yy) / cfg.L**2, color="grey", ls="--", lw=0.8)
        ax2.set_ylabel(r"imposed flow $v_x(y)$ [$V$] (dashed)")
        ax2.set_ylim(bottom=0)
    ax.set_xlabel(r"$y$ [$\Delta x$]")
    ax.set_ylabel(r"momentum $P(y)$ [$\phi$]")
    ax.set_title(f"momentum profile (t >= {t_eq_v:g})\n{title}", fontsize=9)
    written.append(_save(fig, out / "momentum_profile.png"))

    # Psi_6(t), Fig S4b
    fig, ax = _panel()
    tsn = ts.filter(pl.col("Psi_6").is_not_nan())
    ax.plot(tsn["t"], tsn["Psi_6"], lw=0.9, color="tab:purple", label=r"$\Psi_6(t)$")
    ax.plot(tsn["t"], tsn["Psi_prime"], lw=0.7, color="tab:cyan", alpha=0.8,
            label=r"$|\Psi'(t)|$")
    ax.plot(ts["t"], ts["Psi_L"], lw=0.7, color="tab:brown", alpha=0.8, label=r"$\Psi_L(t)$")
    ax.set_ylim(0, 1.05)
    ax.set_xlabel(r"time $t$ [$\Delta t$]")
    ax.set_ylabel("order parameter [1]")
    ax.set_title(f"bond order $\\Psi_6$ = {obs['Psi_6']:.3f}, $\\Psi'$ = "
                 f"{obs['Psi_prime']:.3f}, $\\Psi_L$ = {obs['Psi_L']:.3f}\n{title}", fontsize=9)
    ax.legend(fontsize=8)
    written.append(_save(fig, out / "psi6.png"))

    # MSD, Fig S1a
    m = pl.read_parquet(d / "msd.parquet").filter(pl.col("lag") > 0)
    fig, ax = _panel()
    if m.height:
        lag, val = m["lag"].to_numpy(), m["MSD"].to_numpy()
        ax.loglog(lag, np.where(val > 0, val, np.nan), color="k", lw=1.2, label="MSD")
        ref = val[len(val) // 2] if val[len(val) // 2] > 0 else 1.0
        lm = lag[len(lag) // 2]
        ax.loglog(lag, ref * (lag / lm) ** 2, ls="--", color="tab:red", lw=0.8, label=r"$t^2$")
        ax.loglog(lag, ref * (lag / lm), ls=":", color="tab:blue", lw=0.8, label=r"$t$")
    ax.set_xlabel(r"lag $t$ [$\Delta t$]")
    ax.set_ylabel(r"MSD [$\Delta x^2$]")
    ax.set_title(f"mean square displacement (lab frame)\n{title}", fontsize=9)
    ax.legend(fontsize=8)
    written.append(_save(fig, out / "msd.png"))

    # transverse displacement and axis ratio of tracked droplets, Fig 3c,d
    tk = pl.read_parquet(d / "tracks.parquet")
    fig = _figure(*PANEL_PX)
    b1 = fig.add_axes((0.13, 0.50, 0.82, 0.38))
    b2 = fig.add_axes((0.13, 0.10, 0.82, 0.32), sharex=b1)
    for i in tk["droplet"].unique().sort().to_list():
        g = tk.filter(pl.col("droplet") == i)
        b1.plot(g["t"], g["dy"], lw=0.8, label=f"{i}")
        b2.plot(g["t"], g["axis_ratio"], lw=0.8)
    b1.set_ylabel(r"$y_i(t) - y_i(0)$ [$\Delta x$]")
    b2.set_ylabel("axis ratio [1]")
    b2.set_xlabel(r"time $t$ [$\Delta t$]")
    setp(b1.get_xticklabels(), visible=False)
    if tk.height:
        b1.legend(fontsize=7, ncol=4, title="droplet", title_fontsize=7)
    b1.set_title(f"transverse displacement / axis ratio of tracked droplets\n{title}",
                 fontsize=9)
    written.append(_save(fig, out / "tracks.png"))
    return written


# ----------------------------------------------------------------------------- snapshots


def snapshot_size(cfg: Config) -> tuple[int, int]:
    """(width, height) in pixels of a snapshot: 800 wide, both multiples of 16 (video)."""
    w = 800
    h = 16 * math.ceil((w * 0.88 * cfg.L / cfg.Lx_ + 110) / 16)
    return w, h


def _snapshot_rows(d: Path) -> tuple[np.ndarray, pl.DataFrame]:
    f = d / "snapshots.parquet"
    if not f.is_file():
        raise ConfigError(f"snapshot: {str(d)!r} holds no snapshots.parquet (run with "
                          "snapshot_every > 0)", "snapshot_every")
    df = pl.read_parquet(f, columns=["t"])
    if df.height == 0:
        raise ConfigError("snapshot: snapshots.parquet is empty", "snapshot_every")
    return df["t"].to_numpy(), df


def _snapshot_table(d: Path) -> pa.Table:
    return pq.read_table(d / "snapshots.parquet")


def _decode(table: pa.Table, row: int, cfg: Config) -> tuple[float, np.ndarray, np.ndarray]:
    tab = table.slice(row, 1)
    t = float(tab["t"][0].as_py())
    lab = np.asarray(tab["label"].combine_chunks().flatten().to_numpy(), dtype=np.int64)
    q = np.asarray(tab["phi"].combine_chunks().flatten().to_numpy(), dtype=np.float64)
    return t, lab.reshape(cfg.L, cfg.Lx_), (q / 255.0 * 2.0).reshape(cfg.L, cfg.Lx_)


def field_image(label: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """RGB image (L, Lx, 3): each droplet in its own colour with brightness phi / phi0, white
    background, black outlines where the droplet owning a body site (phi > 1) changes."""
    cmap = matplotlib.colormaps["tab20"]
    col = np.asarray(cmap((np.maximum(label, 0) * 7 % 20) / 19.999))[..., :3]
    a = np.clip(phi / 2.0, 0.0, 1.0)[..., None] * (label >= 0)[..., None]
    rgb = 1.0 - (1.0 - col) * a
    body = np.where(phi > 1.0, label, -1)
    edge = np.zeros(label.shape, dtype=bool)
    for ax in (0, 1):
        r = np.roll(body, 1, axis=ax)
        edge |= (body != r) & ((body >= 0) | (r >= 0))
    rgb[edge] = 0.0
    return rgb


def draw_snapshot(ax: Axes, table: pa.Table, cfg: Config, row: int,
                  positions: pl.DataFrame, droplet: int | None) -> float:
    """Draw snapshot ``row`` of the snapshots ``table`` (fields, outlines, Delaunay bonds,
    defects, reference droplet)."""
    t, lab, phi = _decode(table, row, cfg)
    ax.imshow(field_image(lab, phi), origin="lower", extent=(0, cfg.Lx_, 0, cfg.L),
              interpolation="nearest")
    times = positions["t"].unique().sort().to_numpy()
    tn = times[np.argmin(np.abs(times - t))]
    fr = positions.filter(pl.col("t") == tn).sort("droplet")
    x = fr["x"].to_numpy() % cfg.Lx_
    y = fr["y"].to_numpy()
    b = delaunay_bonds(x, y, cfg.Lx_, cfg.L, cutoff=4.0 * cfg.R)
    # bonds as one line collection (crossing the seam: drawn from i towards its image of j)
    from matplotlib.collections import LineCollection

    seg = np.stack([np.column_stack([x[b.i], y[b.i]]),
                    np.column_stack([x[b.i] + b.dx, y[b.i] + b.dy])], axis=1)
    ax.add_collection(LineCollection(seg, colors="0.35", linewidths=0.4, alpha=0.6))
    z = b.coordination
    inner = ~b.boundary
    # marker sizes follow the droplet size on screen (points^2; 72 points per inch)
    bbox = ax.get_window_extent()
    r_pt = cfg.R * bbox.width / cfg.Lx_ * 72.0 / ax.figure.dpi
    s_def = float(np.clip((1.0 * r_pt) ** 2, 9.0, 120.0))
    s_star = float(np.clip((2.2 * r_pt) ** 2, 60.0, 300.0))
    for k, mk, c, lb in ((5, "o", "tab:blue", "5-fold"), (7, "s", "tab:red", "7-fold")):
        s = inner & (z == k)
        ax.scatter(x[s], y[s], s=s_def, marker=mk, facecolors="none", edgecolors=c, lw=1.5,
                   label=lb)
    o = inner & (z != 5) & (z != 7) & (z != 6)
    if o.any():
        ax.scatter(x[o], y[o], s=s_def, marker="x", color="k", lw=1.2, label="other defect")
    if droplet is not None:
        ax.scatter([x[droplet]], [y[droplet]], s=s_star, marker="*", color="red",
                   edgecolors="k", lw=0.6, zorder=5, label=f"droplet {droplet}")
    ax.set_xlim(0, cfg.Lx_)
    ax.set_ylim(0, cfg.L)
    ax.set_xlabel(r"$x$ [$\Delta x$]")
    ax.set_ylabel(r"$y$ [$\Delta x$]")
    ax.set_title(f"{params_title(cfg)}\nt = {t:g} (flow +x); defects: interior droplets "
                 "with coordination != 6", fontsize=9)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8, ncol=4)
    return t


def _positions(d: Path) -> pl.DataFrame:
    return pl.read_parquet(d / "trajectory.parquet", columns=["t", "droplet", "x", "y"])


def snapshot(run_dir: str | Path, t: float, *, droplet: int | None = 0,
             out: str | Path | None = None) -> Path:
    """Draw the snapshot nearest to time ``t`` to a PNG (default DIR/plots/snapshot_t{T}.png)."""
    d = Path(run_dir)
    cfg = load_config(d)
    if droplet is not None and not 0 <= droplet < cfg.n_droplets:
        raise ConfigError(f"droplet: must be in 0..{cfg.n_droplets - 1}, got {droplet}",
                          "droplet")
    times, _ = _snapshot_rows(d)
    row = int(np.argmin(np.abs(times - t)))
    w, h = snapshot_size(cfg)
    fig = _figure(w, h)
    ax = fig.add_axes((0.08, 0.07, 0.88, 0.80))
    tt = draw_snapshot(ax, _snapshot_table(d), cfg, row, _positions(d), droplet)
    if out is None:
        (d / "plots").mkdir(exist_ok=True)
        out = d / "plots" / f"snapshot_t{tt:g}.png"
    return _save(fig, Path(out))


def movie(run_dir: str | Path, *, out: str | Path | None = None, fps: int = 10,
          max_frames: int = 300, droplet: int | None = 0, gif: bool = False) -> Path:
    """Write the snapshots as an MP4 (imageio-ffmpeg), or a GIF when ``gif`` is set or no
    ffmpeg is usable. At most ``max_frames`` frames (evenly strided)."""
    import imageio.v2 as iio

    d = Path(run_dir)
    cfg = load_config(d)
    times, _ = _snapshot_rows(d)
    rows = np.arange(len(times))[:: max(1, math.ceil(len(times) / max(1, max_frames)))]
    pos = _positions(d)
    table = _snapshot_table(d)
    w, h = snapshot_size(cfg)
    fig = _figure(w, h)
    ax = fig.add_axes((0.08, 0.07, 0.88, 0.80))

    def frames():
        for r in rows:
            ax.clear()
            draw_snapshot(ax, table, cfg, int(r), pos, droplet)
            fig.canvas.draw()
            yield np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

    target = Path(out) if out is not None else d / ("movie.gif" if gif else "movie.mp4")
    try:
        if gif or target.suffix.lower() == ".gif":
            raise RuntimeError("gif requested")
        with iio.get_writer(target, fps=fps, codec="libx264", quality=7,
                            macro_block_size=16) as wr:
            for f in frames():
                wr.append_data(f)
    except Exception as e:  # no ffmpeg: fall back to GIF
        if target.suffix.lower() != ".gif":
            target.unlink(missing_ok=True)
            target = target.with_suffix(".gif")
            if str(e) != "gif requested":
                print(f"movie: MP4 failed ({e}); writing {target}")
        iio.mimsave(target, list(frames()), duration=1000.0 / fps, loop=0)
    return target
