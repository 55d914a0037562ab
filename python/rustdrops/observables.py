"""Observables of the seed paper (SI "Dynamical Observables", "Structural Observables",
"Nearest-Neighbour Correlation") computed from a run directory.

Velocities are in units of ``V = M eps / L`` (``Config.V``). Averages ``<...>`` are over the
steady state ``t >= t_eq`` (default: the second half of the run) and, with
:func:`average_runs`, over runs. Definitions, normalisations and the choices the paper leaves
open are written out in docs/observables.md.

>>> from rustdrops.observables import analyze
>>> res = analyze("runs/demo")            # writes runs/demo/observables.parquet and friends
>>> res["V_par"], res["gamma2"], res["yielded"]
"""

from __future__ import annotations

import json
import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq

from .config import Config
from .errors import ConfigError
from .neighbours import Bonds, delaunay_bonds

YIELD_THRESHOLD = 2.5e-3  # <V_par> at and above which a run counts as yielded (paper)
STRING_THRESHOLD = 1.0  # gamma_2 below which a yielded run is string-like (paper)

# ----------------------------------------------------------------------------- loading


@dataclass
class Trajectory:
    """A trajectory as (T, N) arrays (frame-major, droplets in index order)."""

    cfg: Config
    t: np.ndarray
    droplet: np.ndarray
    x: np.ndarray  # unwrapped
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    area: np.ndarray
    mass: np.ndarray
    Ixx: np.ndarray
    Ixy: np.ndarray
    Iyy: np.ndarray

    @property
    def n_frames(self) -> int:
        return len(self.t)

    @property
    def n(self) -> int:
        return len(self.droplet)


_COLS = ("x", "y", "vx", "vy", "area", "mass", "Ixx", "Ixy", "Iyy")


def trajectory_from_frame(df: pl.DataFrame, cfg: Config) -> Trajectory:
    """Pivot a trajectory table (one row per droplet per sample) to (T, N) arrays; frames that
    do not hold every droplet (a run cut short mid-sample) are dropped."""
    if df.height == 0:
        raise ConfigError("trajectory: the table is empty", "trajectory")
    ids = np.unique(df["droplet"].to_numpy())
    n = len(ids)
    if df.height % n == 0:
        # fast path: the engine writes complete frames in (t, droplet) order
        T = df.height // n
        tt = df["t"].to_numpy().reshape(T, n)
        dd = df["droplet"].to_numpy().reshape(T, n)
        if ((dd == ids[None, :]).all() and (tt == tt[:, :1]).all()
                and (np.diff(tt[:, 0]) > 0).all()):
            arrs = {c: df[c].to_numpy().astype(np.float64, copy=False).reshape(T, n)
                    for c in _COLS}
            return Trajectory(cfg=cfg, t=tt[:, 0].astype(np.float64), droplet=ids, **arrs)
    df = df.sort(["t", "droplet"])
    counts = df.group_by("t", maintain_order=True).len()
    full = counts.filter(pl.col("len") == n)["t"]
    if len(full) < counts.height:
        df = df.filter(pl.col("t").is_in(full.implode()))
    t = full.to_numpy().astype(np.float64)
    arrs = {c: df[c].to_numpy().astype(np.float64).reshape(len(t), n) for c in _COLS}
    return Trajectory(cfg=cfg, t=t, droplet=ids, **arrs)


def mobile_only(tr: Trajectory, frozen: list[int]) -> Trajectory:
    """The trajectory of the droplets that move: frozen droplets (held fields with zero
    velocity, the rough walls' asperities) left out, so that velocity statistics, laning and
    neighbours describe the suspension, not its walls."""
    keep = ~np.isin(tr.droplet, np.asarray(frozen, dtype=np.int64))
    if keep.all():
        return tr
    return Trajectory(cfg=tr.cfg, t=tr.t, droplet=tr.droplet[keep],
                      **{c: getattr(tr, c)[:, keep] for c in _COLS})


def load_config(run_dir: str | Path) -> Config:
    p = Path(run_dir)
    if not p.is_dir():
        raise ConfigError(f"run_dir: {str(p)!r} is not a directory", "run_dir")
    if not (p / "config.toml").is_file():
        raise ConfigError(f"run_dir: {str(p)!r} holds no config.toml (not a run directory)",
                          "run_dir")
    return Config.load(p / "config.toml")


def load_trajectory(run_dir: str | Path, cfg: Config | None = None) -> Trajectory:
    p = Path(run_dir)
    cfg = load_config(p) if cfg is None else cfg
    f = p / "trajectory.parquet"
    if not f.is_file():
        raise ConfigError(f"run_dir: {str(p)!r} holds no trajectory.parquet", "run_dir")
    return trajectory_from_frame(pl.read_parquet(f, columns=["t", "droplet", *_COLS]), cfg)


def default_t_eq(t: np.ndarray) -> float:
    """Second half of the run: t_eq = (t_first + t_last) / 2."""
    return 0.5 * (float(t[0]) + float(t[-1]))


def steady(t: np.ndarray, t_eq: float) -> np.ndarray:
    """Mask of the steady-state frames t >= t_eq (at least the last frame)."""
    m = np.asarray(t) >= t_eq
    if not m.any():
        m = np.zeros(len(t), dtype=bool)
        m[-1] = True
    return m


# ----------------------------------------------------------------------------- velocities


def centre_of_mass_velocity(vx: np.ndarray, vy: np.ndarray, V: float
                            ) -> tuple[np.ndarray, np.ndarray]:
    """(V_par(t), V(t)): mean over droplets of v_x and of |v|, in units of V. Arrays (T, N)."""
    return vx.mean(axis=1) / V, np.hypot(vx, vy).mean(axis=1) / V


def is_yielded(v_par_mean: float, threshold: float = YIELD_THRESHOLD) -> bool:
    """The paper's yield test <V_par> >= 2.5e-3 (for one parameter point)."""
    return bool(v_par_mean >= threshold)


def excess_kurtosis(v: np.ndarray) -> float:
    """gamma_2 = mu_4 / sigma^4 - 3 (population moments of the sample); NaN if sigma = 0."""
    v = np.asarray(v, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if len(v) < 2:
        return float("nan")
    c = v - v.mean()
    m2 = float(np.mean(c * c))
    if m2 <= 0.0:
        return float("nan")
    return float(np.mean(c**4) / (m2 * m2) - 3.0)


def kurtosis_stderr(n: int) -> float:
    """Sampling standard error of gamma_2 for n independent normal values, sqrt(24/n)."""
    return math.sqrt(24.0 / n) if n > 0 else float("nan")


def velocity_pdf(v: np.ndarray, bins: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """(bin centres, probability density) of a velocity sample."""
    v = np.asarray(v, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return np.zeros(0), np.zeros(0)
    lo, hi = float(v.min()), float(v.max())
    if hi <= lo:
        hi = lo + 1e-12 * max(1.0, abs(lo)) + 1e-300
    pdf, edges = np.histogram(v, bins=bins, range=(lo, hi), density=True)
    return 0.5 * (edges[1:] + edges[:-1]), pdf


# ----------------------------------------------------------------------------- MSD


def msd(x: np.ndarray, y: np.ndarray, chunk: int = 64) -> np.ndarray:
    """MSD(k) = < |r_i(tau + k) - r_i(tau)|^2 >_{i, tau} for lags k = 0..T-1 (in frames), from
    (T, N) lab-frame positions (x unwrapped); every tau with tau + k in the run is used
    (FFT autocorrelation, O(N T log T))."""
    T, n = x.shape
    out = np.zeros(T)
    nfft = 1 << (2 * T - 1).bit_length()
    for s in range(0, n, chunk):
        acc = np.zeros(T)
        for c in (x[:, s : s + chunk], y[:, s : s + chunk]):
            c = c - c.mean(axis=0)  # MSD does not depend on a shift; keeps round-off small
            d2 = c * c
            cs = np.concatenate([np.zeros((1, c.shape[1])), np.cumsum(d2, axis=0)])
            k = np.arange(T)
            s1 = cs[T - k] + (cs[T] - cs[k])
            f = np.fft.rfft(c, n=nfft, axis=0)
            s2 = np.fft.irfft(f * np.conj(f), n=nfft, axis=0)[:T]
            acc += ((s1 - 2.0 * s2) / (T - k)[:, None]).sum(axis=1)
        out += acc
    return np.maximum(out / n, 0.0)


# ----------------------------------------------------------------------------- laning


def laning(y: np.ndarray, n_lane: float, delta: float = 1.0) -> np.ndarray:
    """Psi_L(t) = 1/N sum_i sum_{j != i} Theta(delta - |y_ij|) / (n - 1) per frame, for (T, N)
    centre heights ``y``; ``n_lane`` = n = 2 R N / L (droplets in a perfect lane)."""
    y = np.atleast_2d(y)
    T, n = y.shape
    ys = np.sort(y, axis=1)
    span = float(np.nanmax(np.abs(ys))) * 2.0 + 4.0 * delta + 1.0
    flat = (ys + span * np.arange(T)[:, None]).ravel()
    hi = np.searchsorted(flat, flat + delta, side="left")  # strict |y_ij| < delta
    lo = np.searchsorted(flat, flat - delta, side="right")
    cnt = (hi - lo - 1).reshape(T, n)
    return cnt.sum(axis=1) / (n * (n_lane - 1.0))


# ----------------------------------------------------------------------------- shape


def axis_ratio(Ixx: np.ndarray, Ixy: np.ndarray, Iyy: np.ndarray) -> np.ndarray:
    """Semi-major / semi-minor axis ratio sqrt(lambda_max / lambda_min) of the central second
    moment tensor [[Ixx, Ixy], [Ixy, Iyy]] (elementwise)."""
    tr = 0.5 * (Ixx + Iyy)
    r = np.sqrt((0.5 * (Ixx - Iyy)) ** 2 + Ixy**2)
    lmin = tr - r
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lmin > 0, np.sqrt((tr + r) / np.where(lmin > 0, lmin, 1.0)), np.inf)


# ----------------------------------------------------------------------------- neighbours


def bond_order(b: Bonds) -> np.ndarray:
    """psi_{6,j} = 1/N_nn,j sum_k exp(6 i theta_jk) per droplet (0 for a droplet without
    bonds); theta_jk is the bond angle to the x axis (exp(6 i theta) is the same both ways)."""
    z = np.exp(6j * np.arctan2(b.dy, b.dx))
    s = np.bincount(b.i, z.real, b.n) + np.bincount(b.j, z.real, b.n) + 1j * (
        np.bincount(b.i, z.imag, b.n) + np.bincount(b.j, z.imag, b.n))
    return np.where(b.coordination > 0, s / np.maximum(b.coordination, 1), 0.0)


def velocity_alignment(b: Bonds, vx: np.ndarray, vy: np.ndarray) -> complex:
    """1/N sum_j 1/N_nn,j sum_{k in nn_j} exp(i phi_jk) for one frame; phi_jk is the angle from
    v_j to v_k. Droplets at rest (|v| = 0) have no direction and are left out (as j and as k);
    the mean runs over droplets with at least one moving neighbour."""
    w = vx + 1j * vy
    a = np.abs(w)
    u = np.where(a > 0, w / np.where(a > 0, a, 1.0), 0.0)
    ok = (a[b.i] > 0) & (a[b.j] > 0)
    i, j = b.i[ok], b.j[ok]
    zij = u[j] * np.conj(u[i])  # exp(i phi_ij) seen from i
    n = b.n
    s = (np.bincount(i, zij.real, n) + np.bincount(j, zij.real, n)
         + 1j * (np.bincount(i, zij.imag, n) - np.bincount(j, zij.imag, n)))
    cnt = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    has = cnt > 0
    if not has.any():
        return complex("nan")
    return complex(np.mean(s[has] / cnt[has]))


def defects(b: Bonds) -> tuple[np.ndarray, int]:
    """(mask of defect droplets, number of five-seven pairs): interior droplets (Voronoi cell
    not touching a wall) whose Delaunay coordination is not 6, and bonds joining an interior
    5-fold to an interior 7-fold droplet."""
    z = b.coordination
    interior = ~b.boundary
    mask = interior & (z != 6)
    zi, zj = z[b.i], z[b.j]
    both = interior[b.i] & interior[b.j]
    n57 = int(np.sum(both & (((zi == 5) & (zj == 7)) | ((zi == 7) & (zj == 5)))))
    return mask, n57


def neighbour_persistence(keys: list[np.ndarray], max_lag: int | None = None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """chi(k) for lags k = 0..max_lag (in analysed frames) from per-frame sets of bond keys:
    the fraction of the bonds present at a start frame t0 that are present at every frame
    t0, t0 + 1, ..., t0 + k, averaged over bonds and t0 (each t0 with t0 + k in the data).
    Returns (chi, n_persist): n_persist(k) = surviving bonds per droplet-frame numerator count.
    """
    F = len(keys)
    if F == 0:
        return np.zeros(0), np.zeros(0)
    K = F - 1 if max_lag is None else min(max_lag, F - 1)
    nb = np.array([len(k) for k in keys], dtype=np.float64)
    allk = np.concatenate(keys) if nb.sum() else np.zeros(0, dtype=np.int64)
    fr = np.repeat(np.arange(F), nb.astype(np.int64))
    o = np.lexsort((fr, allk))
    allk, fr = allk[o], fr[o]
    if len(allk):
        start = np.ones(len(allk), dtype=bool)
        start[1:] = (allk[1:] != allk[:-1]) | (fr[1:] != fr[:-1] + 1)
        idx = np.flatnonzero(start)
        runs = np.diff(np.append(idx, len(allk)))
        h = np.bincount(runs, minlength=F + 1).astype(np.float64)
    else:
        h = np.zeros(F + 1)
    ell = np.arange(F + 1, dtype=np.float64)
    # S(k) = sum over runs of max(0, l - k) = C1(k) - k C0(k), sums over l > k
    c0 = np.cumsum(h[::-1])[::-1]
    c1 = np.cumsum((ell * h)[::-1])[::-1]
    k = np.arange(K + 1)
    S = c1[k + 1] - k * c0[k + 1]
    D = np.cumsum(nb)[F - 1 - k]
    with np.errstate(invalid="ignore", divide="ignore"):
        chi = np.where(D > 0, S / D, np.nan)
    return chi, S


@dataclass
class NeighbourResult:
    frames: np.ndarray  # indices into the trajectory's frames
    psi6: np.ndarray  # complex, 1/N sum_j psi_6j per analysed frame
    psi_prime: np.ndarray  # complex, per analysed frame
    n_defects: np.ndarray
    n_57: np.ndarray
    mean_coordination: np.ndarray
    keys: list[np.ndarray]  # out-of-lane bond keys i * N + j per analysed frame
    first_defects: np.ndarray  # droplet indices of the defects in the first analysed frame


def neighbour_frames(T: int, max_frames: int | None) -> np.ndarray:
    """Uniformly strided frame indices (stride ceil(T / max_frames)) for the Delaunay-based
    observables."""
    if not max_frames or T <= max_frames:
        return np.arange(T)
    return np.arange(0, T, math.ceil(T / max_frames))


def neighbour_observables(tr: Trajectory, frames: np.ndarray, *, cutoff: float | None = None,
                          delta_cross: float | None = None, threads: int = 0
                          ) -> NeighbourResult:
    """Delaunay bonds for each frame in ``frames`` and the bond-based observables."""
    cfg = tr.cfg
    cutoff = 4.0 * cfg.R if cutoff is None else cutoff
    delta_cross = 0.5 * cfg.R if delta_cross is None else delta_cross
    n = tr.n
    F = len(frames)
    psi6 = np.zeros(F, dtype=complex)
    psip = np.zeros(F, dtype=complex)
    nd = np.zeros(F, dtype=np.int64)
    n57 = np.zeros(F, dtype=np.int64)
    zc = np.zeros(F)
    keys: list[np.ndarray] = []
    first = np.zeros(0, dtype=np.int64)

    def bonds(f: int) -> Bonds:
        return delaunay_bonds(tr.x[f], tr.y[f], cfg.Lx_, cfg.L, cutoff=cutoff)

    # qhull runs outside the GIL for part of its work: a few threads help a little
    workers = max(1, min(threads if threads else (os.cpu_count() or 1), 8))
    with ThreadPoolExecutor(workers) as ex:
        all_bonds = ex.map(bonds, [int(f) for f in frames])
        for m, (f, b) in enumerate(zip(frames, all_bonds, strict=True)):
            psi6[m] = bond_order(b).mean()
            psip[m] = velocity_alignment(b, tr.vx[f], tr.vy[f])
            dmask, n57[m] = defects(b)
            nd[m] = int(dmask.sum())
            zc[m] = b.coordination.mean()
            out = np.abs(b.dy) > delta_cross
            keys.append(b.i[out] * n + b.j[out])
            if m == 0:
                first = np.flatnonzero(dmask)
    return NeighbourResult(np.asarray(frames), psi6, psip, nd, n57, zc, keys, first)


# ----------------------------------------------------------------------------- overlap


def load_overlap(run_dir: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(t (To,), bin lower rows y0 (nb,), O (To, nb, Lx)) from overlap.parquet, or None."""
    f = Path(run_dir) / "overlap.parquet"
    if not f.is_file():
        return None
    tab = pq.read_table(f).sort_by([("t", "ascending"), ("y0", "ascending")])
    if tab.num_rows == 0:
        return None
    t = tab["t"].to_numpy()
    y0 = tab["y0"].to_numpy()
    col = tab["O"].combine_chunks()
    vals = np.asarray(col.flatten().to_numpy(zero_copy_only=False), dtype=np.float64)
    lx = len(vals) // tab.num_rows
    ut = np.unique(t)
    ub = np.unique(y0)
    if len(ut) * len(ub) != tab.num_rows:
        raise ConfigError("overlap.parquet: not one row per (t, y0)", "overlap")
    return ut, ub, vals.reshape(len(ut), len(ub), lx)


def overlap_profile(bins_y0: np.ndarray, O: np.ndarray, y0: float, R: float) -> np.ndarray:
    """O(x, t; y0) = 1/(2R) * (sum of the bins whose lower row lies in [y0, y0 + 2R)).
    ``O``: (To, nb, Lx) bin integrals eps * sum_rows sum_{i<j} phi_i^2 phi_j^2."""
    sel = (bins_y0 >= y0) & (bins_y0 < y0 + 2.0 * R)
    return O[:, sel, :].sum(axis=1) / (2.0 * R)


def lane_bottom(y: np.ndarray, L: int, R: float, dy: int) -> int:
    """Default y0 of the overlap slice: the bottom (centre - R) of the most populated lane, the
    peak of the histogram of droplet-centre heights (1-site bins, smoothed over 3 sites),
    rounded down to a multiple of ``overlap_dy`` and kept inside the channel."""
    h, edges = np.histogram(np.asarray(y).ravel(), bins=int(L), range=(0, L))
    h = np.convolve(h, np.ones(3) / 3, mode="same")
    yc = 0.5 * (edges[int(np.argmax(h))] + edges[int(np.argmax(h)) + 1])
    y0 = int(np.floor((yc - R) / dy)) * dy
    return int(min(max(y0, 0), max(int(L - 2 * R) // dy * dy, 0)))


# ----------------------------------------------------------------------------- profiles


def momentum_profile(run_dir: str | Path, cfg: Config, t_eq: float
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(y, P(y), density(y)) averaged over t >= t_eq, P(y) = 1/(L V) int dx sum_i phi_i v_ix
    with L the box length in x (= the paper's L for its square boxes); None without
    profiles.parquet."""
    g = _steady_profiles(run_dir, t_eq)
    if g is None:
        return None
    y = g["y"].to_numpy()
    P = g["momentum"].to_numpy() / (cfg.Lx_ * cfg.V)
    return y, P, g["density"].to_numpy()


def _steady_profiles(run_dir: str | Path, t_eq: float) -> pl.DataFrame | None:
    f = Path(run_dir) / "profiles.parquet"
    if not f.is_file():
        return None
    df = pl.read_parquet(f)
    if df.height == 0:
        return None
    tmax = float(df["t"].max())
    df = df.filter(pl.col("t") >= min(t_eq, tmax))
    cols = [pl.col(c).mean() for c in ("momentum", "density", "u_fluid") if c in df.columns]
    return df.group_by("y").agg(cols).sort("y")


def fluid_profile(run_dir: str | Path, t_eq: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(y, u_x(y)): the fluid's mean velocity on the site rows over t >= t_eq (lattice units);
    None for runs written before profiles.parquet had ``u_fluid``."""
    g = _steady_profiles(run_dir, t_eq)
    if g is None or "u_fluid" not in g.columns:
        return None
    return g["y"].to_numpy(), g["u_fluid"].to_numpy()


def empty_channel_profile(cfg: Config) -> np.ndarray:
    """u_x(y) of the empty channel at the same drive (site rows): the imposed profile, which is
    also the discrete Stokes solution with no friction; with friction, the solver's own."""
    L = cfg.L
    y = np.arange(L) + 0.5
    if getattr(cfg, "flow", "imposed") == "stokes" and getattr(cfg, "friction", 0.0) > 0:
        from . import flow

        d = cfg.derived
        z = np.zeros((L, cfg.Lx_))
        ux, _, _ = flow.solve(z, np.zeros((L + 1, cfg.Lx_)), eta=cfg.eta,
                              friction=cfg.friction, G=float(d["G"]))
        return ux.mean(axis=1)
    return 4.0 * cfg.vmax * y * (L - y) / L**2


def flow_rate_and_wall_stress(y: np.ndarray, u: np.ndarray, cfg: Config
                              ) -> tuple[float, float, float]:
    """(Q/Q0, mean wall shear stress, the empty channel's wall stress G L / 2): Q = sum_y u_x
    (flux per unit length; Q0 of the empty channel at the same drive; Q0/Q is the relative
    apparent viscosity); the wall stress eta du/dy at y = 0 and L from the quadratic through
    the wall value 0 and the first two rows, (9 u_0 - u_1) / 3, averaged over both walls."""
    u0 = empty_channel_profile(cfg)
    q_rel = float(u.sum() / u0.sum()) if u0.sum() != 0 else float("nan")
    eta = float(getattr(cfg, "eta", float("nan")))
    lo = (9.0 * u[0] - u[1]) / 3.0
    hi = (9.0 * u[-1] - u[-2]) / 3.0
    tau = eta * 0.5 * (lo + hi)
    G = float(cfg.derived.get("G", float("nan"))) if hasattr(cfg, "derived") else float("nan")
    return q_rel, float(tau), G * cfg.L / 2.0


# ----------------------------------------------------------------------------- analysis


def _config_columns(cfg: Config) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in cfg.to_dict().items():
        out[k] = json.dumps(v) if isinstance(v, list | tuple) else v
    # derived keys resolved, so every run has the same columns
    out.update(Lx=cfg.Lx_, dt=cfg.dt_, L_sub=cfg.L_sub_, overlap_every=cfg.overlap_every_,
               snapshot_every=cfg.snapshot_every_)
    out.setdefault("centers", "")
    out["n_droplets"] = cfg.n_droplets
    out["V_unit"] = cfg.V
    return out


def _write(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(pa.table(data), tmp, compression="zstd")
    tmp.replace(path)


def analyze(
    run_dir: str | Path,
    t_eq: float | None = None,
    *,
    max_neighbour_frames: int | None = 2000,
    cutoff: float | None = None,
    y0: float | None = None,
    track: list[int] | None = None,
) -> dict[str, Any]:
    """Compute every observable of a run directory and write, in ``run_dir``:

    * ``observables.parquet``: one row, the config keys and the scalars (``V_par``, ``V``,
      ``gamma2``, ``gamma2_vx``, ``Psi_prime``, ``Psi_L``, ``Psi_6``, ``MSD_final``, ``t_eq``,
      ``yielded``, ...);
    * ``timeseries.parquet`` (per sample), ``msd.parquet``, ``chi.parquet``,
      ``velocity_pdf.parquet``, ``momentum_profile.parquet``, ``overlap_potential.parquet``,
      ``overlap_kymograph.parquet``, ``tracks.parquet``.

    ``t_eq``: start of the steady state (default: the second half of the run).
    ``max_neighbour_frames``: Delaunay-based observables use every k-th sample with
    k = ceil(T / max_neighbour_frames) (None: every sample). ``cutoff``: longest bond (default
    4 R). ``y0``: lower edge of the overlap slice (default :func:`lane_bottom`). ``track``:
    droplets for the transverse-displacement / axis-ratio tracks (default: the defects of the
    first sample, at most 8). Returns the scalar row as a dict.
    """
    t_start = time.perf_counter()
    d = Path(run_dir)
    cfg = load_config(d)
    tr = load_trajectory(d, cfg)
    V = cfg.V
    if t_eq is None:
        t_eq = default_t_eq(tr.t)
    t_eq = float(t_eq)
    if not math.isfinite(t_eq):
        raise ConfigError(f"t_eq: must be finite, got {t_eq}", "t_eq")
    st = steady(tr.t, t_eq)
    res: dict[str, Any] = _config_columns(cfg)
    frozen = sorted({int(i) for i in cfg.frozen})
    tr = mobile_only(tr, frozen)  # every droplet statistic below is of the mobile droplets
    if tr.n == 0:
        raise ConfigError(f"frozen: every droplet of {str(d)!r} is frozen; nothing moves to "
                          "analyse", "frozen")
    res.update(n_mobile=tr.n, n_frozen=len(frozen))
    nan = float("nan")
    # columns that some runs cannot fill stay NaN, so every run has the same schema
    res.update(chi_tau=nan, chi_final=nan, P_max=nan, overlap_y0=nan, U_O_mean=nan,
               U_O_rough=nan, Q_rel=nan, wall_stress=nan, wall_stress_empty=nan)

    # --- velocities
    vpar_t, v_t = centre_of_mass_velocity(tr.vx, tr.vy, V)
    speed = np.hypot(tr.vx[st], tr.vy[st]) / V
    vx_st = tr.vx[st] / V
    n_v = speed.size
    res.update(
        t_eq=t_eq, n_samples=tr.n_frames, n_steady=int(st.sum()),
        V_par=float(vpar_t[st].mean()), V_par_std=float(vpar_t[st].std()),
        V=float(v_t[st].mean()),
        V_par_lattice=float(vpar_t[st].mean() * V),  # the same in lattice units / time unit
        gamma2=excess_kurtosis(speed), gamma2_vx=excess_kurtosis(vx_st),
        gamma2_stderr=kurtosis_stderr(n_v),
    )
    res["yielded"] = is_yielded(res["V_par"])
    res["string_like"] = bool(res["yielded"] and res["gamma2"] < STRING_THRESHOLD)
    cs, ps = velocity_pdf(speed)
    cx, px = velocity_pdf(vx_st)
    _write(d / "velocity_pdf.parquet", {
        "component": ["speed"] * len(cs) + ["vx"] * len(cx),
        "v": np.concatenate([cs, cx]), "pdf": np.concatenate([ps, px])})

    # --- MSD (lab frame, unwrapped x, all time origins of the run)
    m = msd(tr.x, tr.y)
    lag = tr.t - tr.t[0]
    _write(d / "msd.parquet", {"lag": lag, "MSD": m})
    res["MSD_final"] = float(m[-1])

    # --- laning, shapes
    n_lane = 2.0 * cfg.R * tr.n / cfg.L
    psiL_t = laning(tr.y, n_lane, 1.0) if n_lane > 1 else np.full(tr.n_frames, np.nan)
    res["Psi_L"] = float(np.mean(psiL_t[st]))
    ar = axis_ratio(tr.Ixx, tr.Ixy, tr.Iyy)
    ar_t = np.nanmean(np.where(np.isfinite(ar), ar, np.nan), axis=1)
    res["axis_ratio"] = float(np.nanmean(ar_t[st]))
    res["dy_rms_final"] = float(np.sqrt(np.mean((tr.y[-1] - tr.y[0]) ** 2)))

    # --- Delaunay-based: Psi_6, Psi', defects, chi
    frames = neighbour_frames(tr.n_frames, max_neighbour_frames)
    nr = neighbour_observables(tr, frames, cutoff=cutoff)
    fst = st[frames]
    res["neighbour_stride"] = int(frames[1] - frames[0]) if len(frames) > 1 else 1
    res["Psi_6"] = float(abs(nr.psi6[fst].mean()))
    res["Psi_6_t_mean"] = float(np.abs(nr.psi6[fst]).mean())
    pp = nr.psi_prime[fst]
    pp = pp[np.isfinite(pp)]
    res["Psi_prime"] = float(abs(pp.mean())) if len(pp) else float("nan")
    res["n_defects"] = float(nr.n_defects[fst].mean())
    res["n_57_pairs"] = float(nr.n_57[fst].mean())
    res["coordination"] = float(nr.mean_coordination[fst].mean())
    st_keys = [k for k, s in zip(nr.keys, fst, strict=True) if s]
    chi, surv = neighbour_persistence(st_keys)
    dt_n = res["neighbour_stride"] * cfg.sample_every
    n_t0 = np.maximum(len(st_keys) - np.arange(len(chi)), 1)  # start frames per lag
    _write(d / "chi.parquet", {"lag": np.arange(len(chi)) * float(dt_n), "chi": chi,
                               "bonds_per_droplet": surv / n_t0 / tr.n})
    if len(chi) > 1:
        # lag at which chi first drops below 1/e (NaN if it never does)
        below = np.flatnonzero(chi < math.exp(-1))
        res["chi_tau"] = float(below[0] * dt_n) if len(below) else float("nan")
        res["chi_final"] = float(chi[-1])

    cols = {k: np.full(tr.n_frames, np.nan)
            for k in ("Psi_6", "Psi_prime", "n_defects", "n_57_pairs")}
    cols["Psi_6"][frames] = np.abs(nr.psi6)
    cols["Psi_prime"][frames] = np.abs(nr.psi_prime)
    cols["n_defects"][frames] = nr.n_defects
    cols["n_57_pairs"][frames] = nr.n_57
    _write(d / "timeseries.parquet", {"t": tr.t, "V_par": vpar_t, "V": v_t, "Psi_L": psiL_t,
                                      "axis_ratio": ar_t, **cols})

    # --- tracks of chosen droplets: transverse displacement and axis ratio
    n_all = tr.n + len(frozen)
    if track is not None:
        pos = {int(i): k for k, i in enumerate(tr.droplet)}
        for i in track:
            if not 0 <= i < n_all:
                raise ConfigError(f"track: droplet indices must be in 0..{n_all - 1}, got {i}",
                                  "track")
            if i not in pos:
                raise ConfigError(f"track: droplet {i} is frozen (frozen = {frozen}); track a "
                                  "mobile one", "track")
        chosen = np.asarray([pos[int(i)] for i in track], dtype=np.int64)
    else:
        chosen = np.asarray(nr.first_defects[:8], dtype=np.int64)
    _write(d / "tracks.parquet", {
        "t": np.repeat(tr.t, len(chosen)),
        "droplet": np.tile(tr.droplet[chosen], tr.n_frames).astype(np.int32),
        "dy": (tr.y[:, chosen] - tr.y[0, chosen]).ravel(),
        "axis_ratio": ar[:, chosen].ravel(),
        "v_par": (tr.vx[:, chosen] / V).ravel()})

    # --- P(y)
    mp = momentum_profile(d, cfg, t_eq)
    if mp is not None:
        cols = {"y": mp[0], "P": mp[1], "density": mp[2]}
        fp = fluid_profile(d, t_eq)
        if fp is not None:
            cols["u_fluid"] = fp[1]
            cols["u_fluid_over_V"] = fp[1] / V
            res["Q_rel"], res["wall_stress"], res["wall_stress_empty"] = (
                flow_rate_and_wall_stress(fp[0], fp[1], cfg))
        _write(d / "momentum_profile.parquet", cols)
        res["P_max"] = float(np.max(mp[1]))

    # --- overlap O(x, t; y0) and U_O(x)
    ov = load_overlap(d)
    if ov is not None:
        to, by0, O = ov
        y0v = lane_bottom(tr.y[st], cfg.L, cfg.R, cfg.overlap_dy) if y0 is None else y0
        prof = overlap_profile(by0, O, float(y0v), cfg.R)
        ost = steady(to, t_eq)
        U = prof[ost].mean(axis=0)
        xs = np.arange(O.shape[2]) + 0.5
        _write(d / "overlap_potential.parquet", {"x": xs, "U_O": U})
        _write(d / "overlap_kymograph.parquet", {
            "t": to, "O": pa.FixedSizeListArray.from_arrays(
                pa.array(prof.astype(np.float32).ravel()), prof.shape[1])})
        res["overlap_y0"] = float(y0v)
        res["U_O_mean"] = float(U.mean())
        res["U_O_rough"] = float(U.std() / U.mean()) if U.mean() > 0 else float("nan")

    res["analysis_seconds"] = time.perf_counter() - t_start
    _write(d / "observables.parquet", {k: [v] for k, v in res.items()})
    return res


def average_runs(run_dirs: list[str | Path], t_eq: float | None = None,
                 recompute: bool = False) -> dict[str, tuple[float, float]]:
    """Mean and standard error over runs of each numeric scalar observable, as
    ``{name: (mean, stderr)}`` (``yielded`` is re-tested on the run-averaged ``V_par``).
    Runs without observables.parquet (or with ``recompute``) are analysed first."""
    rows = []
    for r in run_dirs:
        f = Path(r) / "observables.parquet"
        if recompute or not f.is_file():
            analyze(r, t_eq)
        rows.append(pl.read_parquet(f))
    df = pl.concat(rows, how="diagonal_relaxed")
    out: dict[str, tuple[float, float]] = {}
    for c in df.columns:
        if df[c].dtype.is_numeric():
            v = df[c].cast(pl.Float64).to_numpy()
            v = v[np.isfinite(v)]
            if len(v):
                se = float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else float("nan")
                out[c] = (float(v.mean()), se)
    if "V_par" in out:
        out["yielded"] = (float(is_yielded(out["V_par"][0])), float("nan"))
    return out
