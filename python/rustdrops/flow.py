"""Standalone Stokes (optionally Brinkman) flow solver of the channel (Rust: ``stokes.rs``).

Solves ``0 = eta lap(u) - friction u - obstacle u - grad p + f + G x``, ``div u = 0``, periodic in
x, no slip ``u = 0`` at the walls ``y = 0`` and ``y = L``, on the engine's lattice (unit spacing;
the phase-field site ``[r, c]`` sits at ``(x, y) = (c + 1/2, r + 1/2)``).

Grid positions (row index ``j`` is y, column index ``i`` is x):

======================  ==============  ==========================================
array                   shape           entry ``[j, i]`` sits at
======================  ==============  ==========================================
``fx``, ``u_x``         ``(L, Lx)``     vertical face ``(x, y) = (i, j + 1/2)``
``fy``, ``u_y``         ``(L + 1, Lx)`` horizontal face ``(i + 1/2, j)``; rows 0, L are walls
``psi``                 ``(L + 1, Lx)`` corner ``(i, j)``; ``psi[0] = 0``, ``psi[L] = Q``
``obstacle``            ``(L, Lx)``     site ``(i + 1/2, j + 1/2)`` (averaged to the faces)
======================  ==============  ==========================================

``u_x = dpsi/dy``, ``u_y = -dpsi/dx`` as differences of corner values, so the discrete divergence
at every site vanishes to round-off; ``Q = psi[L, 0] = u_x.sum(axis=0)[i]`` (any column) is the
flux. See docs/hydrodynamics.md for the discretisation and its validation.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from . import _rustdrops
from .errors import ConfigError

Array = npt.NDArray[np.float64]


def _float_array(name: str, a: object) -> Array:
    try:
        out = np.ascontiguousarray(a, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{name}: not a numeric array ({e})", name) from None
    if out.ndim != 2:
        raise ConfigError(f"{name}: must be a 2-D array, got {out.ndim} dimensions", name)
    if not np.all(np.isfinite(out)):
        raise ConfigError(f"{name}: must be finite everywhere", name)
    return out


def _number(name: str, v: object) -> float:
    try:
        x = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a number, got {v!r}", name) from None
    if not np.isfinite(x):
        raise ConfigError(f"{name}: must be finite, got {x}", name)
    return x


def _checked(fx, fy, eta, friction, G, obstacle):
    fx_a = _float_array("fx", fx)
    fy_a = _float_array("fy", fy)
    L, Lx = fx_a.shape
    if L < 2 or Lx < 2:
        raise ConfigError(f"fx: shape {fx_a.shape}, need L >= 2 rows and Lx >= 2 columns", "fx")
    if fy_a.shape != (L + 1, Lx):
        raise ConfigError(
            f"fy: shape {fy_a.shape}, expected {(L + 1, Lx)} (the u_y faces, walls included)", "fy"
        )
    eta_f = _number("eta", eta)
    if eta_f <= 0.0:
        raise ConfigError(f"eta: must be > 0, got {eta_f}", "eta")
    fr = _number("friction", friction)
    if fr < 0.0:
        raise ConfigError(f"friction: must be >= 0, got {fr}", "friction")
    g = _number("G", G)
    ob = None
    if obstacle is not None:
        ob = _float_array("obstacle", obstacle)
        if ob.shape != (L, Lx):
            raise ConfigError(
                f"obstacle: shape {ob.shape}, expected {(L, Lx)} (one value per site)", "obstacle"
            )
        if np.any(ob < 0.0):
            raise ConfigError("obstacle: must be >= 0 everywhere", "obstacle")
    return fx_a, fy_a, eta_f, fr, g, ob


METHODS = ("auto", "sparse")


def _method(method: str) -> str:
    if method not in METHODS:
        raise ConfigError(f"method: must be one of {METHODS}, got {method!r}", "method")
    return method


def solve(
    fx: npt.ArrayLike,
    fy: npt.ArrayLike,
    *,
    eta: float,
    friction: float = 0.0,
    G: float = 0.0,
    obstacle: npt.ArrayLike | None = None,
    method: str = "auto",
) -> tuple[Array, Array, Array]:
    """Flow driven by the face forces ``fx``, ``fy`` and the pressure gradient ``G``.

    Parameters
    ----------
    fx : (L, Lx) array
        x-force density on the vertical faces, ``fx[j, i]`` at ``(x, y) = (i, j + 1/2)``.
    fy : (L + 1, Lx) array
        y-force density on the horizontal faces, ``fy[j, i]`` at ``(i + 1/2, j)``; rows 0 and L
        lie on the walls and are ignored. Use :func:`sites_to_faces` for a force given at the
        sites.
    eta : float > 0
        Viscosity.
    friction : float >= 0
        Brinkman (Hele-Shaw) friction coefficient gamma.
    G : float
        Uniform driving force density along x (pressure gradient). Empty channel with
        ``friction = 0``: ``u_x = G y (L - y) / (2 eta)`` exactly; :func:`g_for_centreline`.
    obstacle : (L, Lx) array >= 0, optional
        Brinkman penalty chi at the sites ``[r, c]`` at ``(c + 1/2, r + 1/2)`` (large inside
        obstacles: ~1e4 eta holds the fluid to 1e-4 of the centreline speed inside a disc of
        radius 8). The obstacle enters as a correction on the faces where chi > 0 (capacitance:
        a dense factor of their number k, built on every call; k <= 2048), or, beyond that k or
        with ``method = "sparse"``, the full 2-D system is factored (sparse Cholesky).
    method : "auto" or "sparse"
        ``"sparse"`` forces the sparse Cholesky path (a cross-check of the default).

    Returns
    -------
    u_x : (L, Lx) array
        at ``(i, j + 1/2)`` (the site rows, between sites ``c = i - 1`` and ``c = i``).
    u_y : (L + 1, Lx) array
        at ``(i + 1/2, j)``; rows 0 and L (walls) are zero.
    psi : (L + 1, Lx) array
        streamfunction at the corners ``(i, j)``; ``psi[0] = 0``, ``psi[L]`` = the flux Q.

    Raises
    ------
    rustdrops.errors.ConfigError
        for a wrong shape, a non-finite value, ``eta <= 0``, ``friction < 0``, a negative
        obstacle or an unknown ``method``; ``.key`` names the argument.
    """
    ux, uy, psi, _, _ = _rustdrops.flow_solve(
        *_checked(fx, fy, eta, friction, G, obstacle), method=_method(method)
    )
    return ux, uy, psi


def timed_solve(
    fx: npt.ArrayLike,
    fy: npt.ArrayLike,
    *,
    eta: float,
    friction: float = 0.0,
    G: float = 0.0,
    obstacle: npt.ArrayLike | None = None,
    repeat: int = 10,
    method: str = "auto",
) -> tuple[tuple[Array, Array, Array], float, float]:
    """:func:`solve` with timings: ``((u_x, u_y, psi), setup_seconds, seconds_per_solve)``.

    The solver is built (FFT plans and per-mode factors, the obstacle's capacitance factor, or the
    sparse Cholesky factor) once and
    the solve repeated ``repeat`` times inside Rust (single-threaded).
    """
    if int(repeat) < 1:
        raise ConfigError(f"repeat: must be >= 1, got {repeat}", "repeat")
    ux, uy, psi, setup, per = _rustdrops.flow_solve(
        *_checked(fx, fy, eta, friction, G, obstacle), repeat=int(repeat), method=_method(method)
    )
    return (ux, uy, psi), setup, per


def sites_to_faces(fx_sites: npt.ArrayLike, fy_sites: npt.ArrayLike) -> tuple[Array, Array]:
    """Average a force given at the sites (both ``(L, Lx)``, ``[r, c]`` at ``(c + 1/2, r + 1/2)``)
    to the faces: ``fx[j, i] = (f_x[j, i - 1] + f_x[j, i]) / 2`` (periodic) of shape ``(L, Lx)``,
    ``fy[j, i] = (f_y[j - 1, i] + f_y[j, i]) / 2`` of shape ``(L + 1, Lx)`` with zero wall rows.
    """
    ax = _float_array("fx", fx_sites)
    ay = _float_array("fy", fy_sites)
    if ax.shape != ay.shape:
        raise ConfigError(f"fy: shape {ay.shape} differs from fx's {ax.shape}", "fy")
    fx = 0.5 * (np.roll(ax, 1, axis=1) + ax)
    fy = np.zeros((ax.shape[0] + 1, ax.shape[1]))
    fy[1:-1] = 0.5 * (ay[:-1] + ay[1:])
    return fx, fy


def faces_to_sites(u_x: npt.ArrayLike, u_y: npt.ArrayLike) -> tuple[Array, Array]:
    """Average the face velocities back to the sites: both returned arrays are ``(L, Lx)``."""
    ux = np.asarray(u_x, dtype=np.float64)
    uy = np.asarray(u_y, dtype=np.float64)
    return 0.5 * (ux + np.roll(ux, -1, axis=1)), 0.5 * (uy[:-1] + uy[1:])


def g_for_centreline(L: int, eta: float, u_c: float, friction: float = 0.0) -> float:
    """G giving the empty channel the centreline speed ``u_c`` (continuum profile).

    ``friction = 0``: ``8 eta u_c / L**2``, exact for the discrete solution (the parabola).
    ``friction > 0``: ``friction u_c / (1 - 1/cosh(k L/2))``, ``k = sqrt(friction/eta)``; the
    discrete centreline then differs from ``u_c`` by O(1/L**2).
    """
    if friction == 0.0:
        return 8.0 * eta * u_c / L**2
    c = np.cosh(np.sqrt(friction / eta) * L / 2.0)
    return float(friction * u_c / ((c - 1.0) / c))
