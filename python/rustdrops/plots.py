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
from .observables import analyze, empty_channel_profile, load_config

PANEL_PX = (640, 480)
DPI = 100
PLOTS = ("velocity_timeseries", "velocity_pdf", "overlap", "chi", "momentum_profile",
         "velocity_profiles", "psi6", "msd", "tracks")
#: what ``snapshot(..., flow=)`` and ``movie(..., flow=)`` draw of the fluid
FLOW_OVERLAYS = ("none", "speed", "streamlines")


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

    # fluid and droplet velocity profiles, with the empty channel as reference
    fig, ax = _panel()
    draw_velocity_profiles(ax, mp, cfg)
    ax.set_title(f"velocity profiles (t >= {t_eq_v:g}), {flow_title(cfg)}\n{title}", fontsize=9)
    written.append(_save(fig, out / "velocity_profiles.png"))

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


def flow_title(cfg: Config) -> str:
    """``flow = imposed`` or ``flow = stokes, eta = ..., Ca = ...`` (for titles)."""
    flow = str(getattr(cfg, "flow", "imposed"))
    if flow != "stokes":
        return f"flow = {flow}"
    ca = float(cfg.derived.get("Ca", float("nan")))
    return f"flow = stokes, $\\eta$ = {cfg.eta:g}, Ca = {ca:.3g}"


def droplet_velocity_profile(mp: pl.DataFrame, cfg: Config) -> tuple[np.ndarray, np.ndarray]:
    """(y, u_d(y)/V) from ``momentum_profile.parquet``: the droplets' mean x velocity per site
    row, each droplet's velocity weighted by its phi in that row,
    u_d(y) = sum_i v_i,x sum_x phi_i / sum_i sum_x phi_i = P(y) L_x / (phi0 density(y)).
    NaN in rows where the droplets' density is below 1e-3 of its largest value."""
    y = mp["y"].to_numpy()
    den = mp["density"].to_numpy()
    P = mp["P"].to_numpy()
    ok = den > 1e-3 * den.max() if den.size and den.max() > 0 else np.zeros(den.shape, bool)
    u = np.full(y.shape, np.nan)
    u[ok] = P[ok] * cfg.Lx_ / (2.0 * den[ok])  # phi0 = 2
    return y, u


def draw_velocity_profiles(ax: Axes, mp: pl.DataFrame | None, cfg: Config) -> None:
    """The droplets' and the fluid's mean u_x(y) in units of V on ``ax``, and the empty
    channel's profile at the same drive (Poiseuille; Brinkman under ``stokes`` with
    ``friction > 0``) as a thin dashed reference line. The
    fluid line needs the ``u_fluid`` column (runs before it have only the droplets')."""
    L = cfg.L
    yw = np.r_[0.0, np.arange(L) + 0.5, float(L)]
    uw = np.r_[0.0, empty_channel_profile(cfg) / cfg.V, 0.0]
    if mp is None:
        ax.text(0.5, 0.5, "no momentum_profile.parquet (no profiles.parquet)", ha="center",
                transform=ax.transAxes)
    else:
        if "u_fluid_over_V" in mp.columns:
            fluid = "solved Stokes flow" if getattr(cfg, "flow", "") == "stokes" else "imposed"
            ax.plot(np.r_[0.0, mp["y"].to_numpy(), float(L)],
                    np.r_[0.0, mp["u_fluid_over_V"].to_numpy(), 0.0], color="tab:blue",
                    lw=2.2, alpha=0.8, label=f"fluid $\\langle u_x\\rangle_x(y)$ ({fluid})")
        else:
            ax.text(0.5, 0.04, "fluid profile not recorded (profiles.parquet has no u_fluid)",
                    ha="center", fontsize=8, color="tab:blue", transform=ax.transAxes)
        y, u = droplet_velocity_profile(mp, cfg)
        ax.plot(y, u, color="tab:orange", lw=1.4,
                label=r"droplets $\langle v_x\rangle_\phi(y)$ ($\phi$-weighted)")
    brinkman = getattr(cfg, "flow", "") == "stokes" and getattr(cfg, "friction", 0.0) > 0
    ax.plot(yw, uw, color="k", ls="--", lw=0.7,
            label=f"empty channel ({'Brinkman' if brinkman else 'Poiseuille'})")
    ax.set_xlim(0, L)
    ax.set_ylim(bottom=0)
    ax.set_xlabel(r"$y$ [$\Delta x$]")
    ax.set_ylabel(r"velocity $u_x$ [$V = M\epsilon/L$]")
    ax.legend(fontsize=8, loc="lower center")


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


def _outlines(label: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Sites where the droplet owning a body site (phi > 1) changes."""
    body = np.where(phi > 1.0, label, -1)
    edge = np.zeros(label.shape, dtype=bool)
    for ax in (0, 1):
        r = np.roll(body, 1, axis=ax)
        edge |= (body != r) & ((body >= 0) | (r >= 0))
    return edge


def field_image(label: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """RGB image (L, Lx, 3): each droplet in its own colour with brightness phi / phi0, white
    background, black outlines where the droplet owning a body site (phi > 1) changes."""
    cmap = matplotlib.colormaps["tab20"]
    col = np.asarray(cmap((np.maximum(label, 0) * 7 % 20) / 19.999))[..., :3]
    a = np.clip(phi / 2.0, 0.0, 1.0)[..., None] * (label >= 0)[..., None]
    rgb = 1.0 - (1.0 - col) * a
    rgb[_outlines(label, phi)] = 0.0
    return rgb


def imposed_stream_function(cfg: Config) -> np.ndarray:
    """The streamfunction of the imposed flow (``flow = "imposed"``) at the cell corners,
    (L + 1) x Lx, entry ``[j, i]`` at (x = i, y = j), psi = 0 on the lower wall:
    psi(j) = (4 v_max / L^2) (L j^2 / 2 - j^3 / 3 + j / 12), the running sum of the face
    velocities u_x(j + 1/2) = 4 v_max (j + 1/2)(L - j - 1/2) / L^2 (so psi[j+1] - psi[j] is
    ``Simulation.velocity()``'s u_x exactly; the j/12 is the midpoint rule's correction to the
    continuum integral)."""
    L = cfg.L
    j = np.arange(L + 1, dtype=np.float64)
    psi = 4.0 * cfg.vmax / L**2 * (L * j**2 / 2.0 - j**3 / 3.0 + j / 12.0)
    return np.repeat(psi[:, None], cfg.Lx_, axis=1)


def snapshot_stream_function(table: pa.Table, row: int, cfg: Config) -> np.ndarray:
    """psi ((L + 1) x Lx, lattice units) of snapshot ``row``: the stored ``psi`` column of a
    ``flow = "stokes"`` run, the imposed profile's (:func:`imposed_stream_function`)
    otherwise."""
    if "psi" in table.column_names:
        tab = table.slice(row, 1)
        psi = np.asarray(tab["psi"].combine_chunks().flatten().to_numpy(), dtype=np.float64)
        return psi.reshape(cfg.L + 1, cfg.Lx_)
    if getattr(cfg, "flow", "imposed") == "stokes":
        raise ConfigError("snapshot: this stokes run's snapshots.parquet has no psi column "
                          "(written before snapshots stored the flow); use --flow none", "flow")
    return imposed_stream_function(cfg)


def site_velocity(psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u_x, u_y) at the sites (L x Lx, site ``[r, c]`` at (c + 1/2, r + 1/2)) from psi at the
    corners: the face velocities u_x = d_y psi, u_y = -d_x psi averaged over the two faces of
    each site (periodic in x; ``rustdrops.flow.faces_to_sites``)."""
    from .flow import faces_to_sites

    # u_x (L x Lx) at (i, j + 1/2), u_y ((L + 1) x Lx) at (i + 1/2, j)
    return faces_to_sites(psi[1:] - psi[:-1], psi - np.roll(psi, -1, axis=1))


def _draw_flow(ax: Axes, psi: np.ndarray, cfg: Config, flow: str, label: np.ndarray,
               phi: np.ndarray) -> None:
    """The fluid under (``speed``) or over (``streamlines``) the droplet picture."""
    L, Lx = cfg.L, cfg.Lx_
    if flow == "speed":
        ux, uy = site_velocity(psi)
        speed = np.hypot(ux, uy) / cfg.V
        top = 1.1 * cfg.Pe if cfg.Pe > 0 else max(float(speed.max()), 1e-300)
        im = ax.imshow(speed, origin="lower", extent=(0, Lx, 0, L), interpolation="nearest",
                       cmap="viridis", vmin=0.0, vmax=top)
        rgba = np.zeros((L, Lx, 4))
        rgba[_outlines(label, phi), 3] = 1.0      # black outlines, transparent elsewhere
        ax.imshow(rgba, origin="lower", extent=(0, Lx, 0, L), interpolation="nearest")
        cax = ax.inset_axes((1.012, 0.0, 0.015, 1.0))
        ax.figure.colorbar(im, cax=cax, extend="max", label=r"fluid speed $|u|$ [$V$]")
        return
    ax.imshow(field_image(label, phi), origin="lower", extent=(0, Lx, 0, L),
              interpolation="nearest")
    # psi at the corners x = 0..Lx (the column x = Lx is x = 0 again), y = 0..L
    pe = np.concatenate([psi, psi[:, :1]], axis=1)
    lo, hi = float(pe.min()), float(pe.max())
    if hi > lo:
        ax.contour(np.arange(Lx + 1), np.arange(L + 1), pe, levels=np.linspace(lo, hi, 18)[1:-1],
                   colors="navy", linewidths=0.7, linestyles="solid")


def draw_snapshot(ax: Axes, table: pa.Table, cfg: Config, row: int,
                  positions: pl.DataFrame, droplet: int | None, flow: str = "none") -> float:
    """Draw snapshot ``row`` of the snapshots ``table`` (fields, outlines, Delaunay bonds,
    defects, reference droplet); ``flow`` (one of :data:`FLOW_OVERLAYS`): ``"speed"`` draws
    the fluid speed |u|/V as the colour layer under the outlines (instead of the droplet
    colours), ``"streamlines"`` contour lines of the streamfunction psi (16 levels evenly
    spaced in psi: equal flux between neighbouring lines) over the fields."""
    t, lab, phi = _decode(table, row, cfg)
    if flow == "none":
        ax.imshow(field_image(lab, phi), origin="lower", extent=(0, cfg.Lx_, 0, cfg.L),
                  interpolation="nearest")
    else:
        _draw_flow(ax, snapshot_stream_function(table, row, cfg), cfg, flow, lab, phi)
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
    if flow == "none":
        ax.set_title(f"{params_title(cfg)}\nt = {t:g} (flow +x); defects: interior droplets "
                     "with coordination != 6", fontsize=9)
    else:
        what = "fluid speed" if flow == "speed" else "streamlines (contours of psi)"
        ax.set_title(f"{params_title(cfg)}\nt = {t:g}, {flow_title(cfg)}: {what}; defects: "
                     "coordination != 6", fontsize=9)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8, ncol=4)
    return t


def _positions(d: Path) -> pl.DataFrame:
    return pl.read_parquet(d / "trajectory.parquet", columns=["t", "droplet", "x", "y"])


def _check_flow(flow: str) -> None:
    if flow not in FLOW_OVERLAYS:
        raise ConfigError(f"flow: must be one of {', '.join(FLOW_OVERLAYS)}, got {flow!r}",
                          "flow")


def _snapshot_axes(fig: Figure, flow: str) -> Axes:
    # room on the right for the speed colour bar
    return fig.add_axes((0.07, 0.07, 0.82, 0.80) if flow == "speed" else
                        (0.08, 0.07, 0.88, 0.80))


def snapshot(run_dir: str | Path, t: float, *, droplet: int | None = 0,
             out: str | Path | None = None, flow: str = "none") -> Path:
    """Draw the snapshot nearest to time ``t`` to a PNG (default DIR/plots/snapshot_t{T}.png,
    DIR/plots/snapshot_t{T}_{flow}.png with a flow overlay; ``flow``: see
    :func:`draw_snapshot`)."""
    _check_flow(flow)
    d = Path(run_dir)
    cfg = load_config(d)
    if droplet is not None and not 0 <= droplet < cfg.n_droplets:
        raise ConfigError(f"droplet: must be in 0..{cfg.n_droplets - 1}, got {droplet}",
                          "droplet")
    times, _ = _snapshot_rows(d)
    row = int(np.argmin(np.abs(times - t)))
    w, h = snapshot_size(cfg)
    fig = _figure(w, h)
    ax = _snapshot_axes(fig, flow)
    tt = draw_snapshot(ax, _snapshot_table(d), cfg, row, _positions(d), droplet, flow)
    if out is None:
        (d / "plots").mkdir(exist_ok=True)
        tail = "" if flow == "none" else f"_{flow}"
        out = d / "plots" / f"snapshot_t{tt:g}{tail}.png"
    return _save(fig, Path(out))


def movie(run_dir: str | Path, *, out: str | Path | None = None, fps: int = 10,
          max_frames: int = 300, droplet: int | None = 0, gif: bool = False,
          flow: str = "none") -> Path:
    """Write the snapshots as an MP4 (imageio-ffmpeg), or a GIF when ``gif`` is set or no
    ffmpeg is usable. At most ``max_frames`` frames (evenly strided); ``flow``: see
    :func:`draw_snapshot` (the speed colour scale is fixed, 0 to 1.1 Pe)."""
    import imageio.v2 as iio

    _check_flow(flow)
    d = Path(run_dir)
    cfg = load_config(d)
    times, _ = _snapshot_rows(d)
    rows = np.arange(len(times))[:: max(1, math.ceil(len(times) / max(1, max_frames)))]
    pos = _positions(d)
    table = _snapshot_table(d)
    w, h = snapshot_size(cfg)
    fig = _figure(w, h)
    ax = _snapshot_axes(fig, flow)

    def frames():
        for r in rows:
            ax.clear()
            draw_snapshot(ax, table, cfg, int(r), pos, droplet, flow)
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
