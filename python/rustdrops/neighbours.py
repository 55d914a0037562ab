"""Nearest neighbours of droplet centres in the channel geometry (periodic in x, walls in y).

Neighbours are Delaunay bonds (``scipy.spatial.Delaunay``), as in the paper, with three
geometric rules the paper leaves implicit (see docs/observables.md):

* **periodic in x**: centres within a strip of width ``strip`` (default ``1.5 * cutoff``) of either
  end are copied to the other side before triangulating; a bond is kept if at least one end is
  an original centre, mapped back to the original pair and counted once;
* **walls in y**: centres within ``strip`` of a wall are mirrored in it before triangulating;
  bonds to mirror images are discarded (so no bond passes through a wall), but the mirrors
  make the triangulation's hull follow the walls, so the long spurious bonds a bare convex
  hull draws along a wall between droplets set back from it never form. A droplet bonded to
  its own mirror image has a Voronoi cell touching the wall: it is a *boundary* droplet;
* **cutoff**: bonds longer than ``cutoff`` are dropped as well (a safety net for large voids;
  the analysis uses ``4 R``, about 1.7 droplet spacings at packing fraction 0.67).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import Delaunay


@dataclass
class Bonds:
    """Undirected bonds ``i < j`` of one frame.

    ``dx, dy``: the bond vector from ``i`` to ``j`` (minimum image across the seam);
    ``coordination``: bonds per droplet; ``boundary``: droplets on the convex hull (next to a
    wall), whose coordination is not expected to be 6.
    """

    i: np.ndarray
    j: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    coordination: np.ndarray
    boundary: np.ndarray

    @property
    def n(self) -> int:
        return len(self.coordination)


def delaunay_bonds(
    x: np.ndarray,
    y: np.ndarray,
    Lx: float,
    L: float,
    *,
    cutoff: float,
    strip: float | None = None,
) -> Bonds:
    """Delaunay bonds of centres ``(x, y)`` (``x`` may be unwrapped) in a channel periodic in x
    with period ``Lx`` and walls at ``y = 0`` and ``y = L``. See the module docstring."""
    x = np.asarray(x, dtype=np.float64) % Lx
    y = np.asarray(y, dtype=np.float64)
    n = len(x)
    empty = np.zeros(0, dtype=np.int64)
    none = Bonds(empty, empty, empty * 1.0, empty * 1.0, np.zeros(n, dtype=np.int64),
                 np.ones(n, dtype=bool))
    if n < 2:
        return none
    w = min(1.5 * cutoff if strip is None else strip, Lx)
    left = np.flatnonzero(x < w)
    right = np.flatnonzero(x >= Lx - w)
    px = np.concatenate([x, x[left] + Lx, x[right] - Lx])
    py = np.concatenate([y, y[left], y[right]])
    orig = np.concatenate([np.arange(n), left, right])
    # mirror images in both walls (only near them): they make the hull follow the walls
    lo = np.flatnonzero(py < w)
    hi = np.flatnonzero(py > L - w)
    m0 = len(px)
    mx = np.concatenate([px, px[lo], px[hi]])
    my = np.concatenate([py, -py[lo], 2.0 * L - py[hi]])
    morig = np.concatenate([orig, orig[lo], orig[hi]])
    mirror_of = np.concatenate([np.full(m0, -1), np.arange(m0)[lo], np.arange(m0)[hi]])
    pts = np.column_stack([mx, my])
    try:
        tri = Delaunay(pts)
    except Exception:  # degenerate input (e.g. fewer than 3 distinct centres)
        return none
    s = tri.simplices
    a = np.concatenate([s[:, 0], s[:, 1], s[:, 2]])
    b = np.concatenate([s[:, 1], s[:, 2], s[:, 0]])
    # a droplet whose Voronoi cell touches a wall is bonded to its own mirror image
    boundary = np.zeros(n, dtype=bool)
    for p, q in ((a, b), (b, a)):
        own = (p < n) & (q >= m0)
        own[own] = mirror_of[q[own]] == p[own]
        boundary[p[own]] = True
    # bonds between droplets (no mirror end, so none through a wall), one end an original
    keep = (a < m0) & (b < m0) & ((a < n) | (b < n))
    a, b = a[keep], b[keep]
    ddx = mx[b] - mx[a]
    ddy = my[b] - my[a]
    oa, ob = morig[a], morig[b]
    ok = (oa != ob) & (ddx * ddx + ddy * ddy <= cutoff * cutoff)
    oa, ob, ddx, ddy = oa[ok], ob[ok], ddx[ok], ddy[ok]
    flip = oa > ob
    ii = np.where(flip, ob, oa)
    jj = np.where(flip, oa, ob)
    ddx = np.where(flip, -ddx, ddx)
    ddy = np.where(flip, -ddy, ddy)
    _, first = np.unique(ii * n + jj, return_index=True)
    ii, jj, ddx, ddy = ii[first], jj[first], ddx[first], ddy[first]
    coord = np.bincount(ii, minlength=n) + np.bincount(jj, minlength=n)
    return Bonds(ii.astype(np.int64), jj.astype(np.int64), ddx, ddy, coord, boundary)


def triangular_lattice(
    nx: int, ny: int, a: float, *, x0: float = 0.0, y0: float | None = None
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """A perfect triangular lattice of ``nx`` x ``ny`` sites with spacing ``a`` (rows along x),
    commensurate with the period ``Lx = nx * a``; returns ``(x, y, Lx, L)`` with the rows a
    distance ``y0`` (default ``a/2``) from the walls. For tests and examples."""
    h = a * np.sqrt(3.0) / 2.0
    y0 = a / 2.0 if y0 is None else y0
    k, m = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    x = (x0 + m * a + (k % 2) * a / 2.0) % (nx * a)
    y = y0 + k * h
    L = 2 * y0 + (ny - 1) * h
    return x.ravel(), y.ravel(), nx * a, L
