"""The scenes of the yielding study (docs/yielding.md), shared by make_sweeps.py and the
measurement scripts of studies/yielding/.

Rough walls (chosen in asperities.txt): one frozen droplet per wall, its centre on the wall
(y_c = 0: half a disc of radius R = 8 sunk into the wall, 8 sites high, the droplets' own
radius), the upper one shifted by Lx/2; Q/Q0 of the two obstacles alone is 0.902 at L = 128.
They are droplets 0 and 1 of every rough scene (frozen = [0, 1]); the mobile droplets follow,
N_mobile = round(Phi (L Lx - A_obst) / (pi R^2)) (Phi counted on the channel area the obstacles
leave free; A_obst = 2 x 104 sites), placed at random as the engine places them (uniform
centres with R <= y <= L - R, a minimum distance that starts at 2R and shrinks by 2% after 2000
failed tries in a row), the obstacles counting as placed droplets. The placement is made here
(numpy, from the seed) because a sweep can set `centers` only in [base]: one placement per
sweep file, hence one rough file per seed.
"""

from __future__ import annotations

import math

import numpy as np

R = 8.0
Y_C = 0.0  # asperity centre height above its wall
A_OBST = 104.0  # body sites (phi > phi0/2) of one half-disc asperity (asperities.txt)


def asperities(L: int, lx: int, per_wall: int = 1, yc: float = Y_C) -> list[list[float]]:
    """Centres of the frozen asperities: per_wall on each wall, the upper ones shifted by half
    a spacing."""
    out: list[list[float]] = []
    for k in range(per_wall):
        x = (k + 0.5) * lx / per_wall
        out += [[x, yc], [(x + lx / (2 * per_wall)) % lx, L - yc]]
    return out


def n_mobile(phi: float, L: int, lx: int, n_obst: int = 2) -> int:
    return round(phi * (L * lx - n_obst * A_OBST) / (math.pi * R * R))


def place(n: int, L: int, lx: int, seed: int, fixed: list[list[float]]) -> list[list[float]]:
    """n random centres avoiding each other and the `fixed` ones (periodic in x)."""
    rng = np.random.default_rng(seed)
    pts = [tuple(p) for p in fixed]
    out: list[list[float]] = []
    dmin = 2.0 * R
    while len(out) < n:
        for _ in range(2000):
            c = (rng.uniform() * lx, R + rng.uniform() * (L - 2.0 * R))
            ok = True
            for p in pts:
                dx = abs(p[0] - c[0])
                dx = min(dx, lx - dx)
                if dx * dx + (p[1] - c[1]) ** 2 < dmin * dmin:
                    ok = False
                    break
            if ok:
                pts.append(c)
                out.append([round(c[0], 3), round(c[1], 3)])
                break
        else:
            dmin *= 0.98
            if dmin < R:
                raise RuntimeError(f"placement failed: {len(out)} of {n} placed")
    return out


def rough_scene(phi: float, seed: int, L: int = 128, lx: int | None = None,
                mirror: bool = False) -> dict[str, list]:
    """`centers` and `frozen` of a rough-walled scene; `mirror`: the same placement reflected
    x -> Lx - x (to drive the same packing the other way: the engine has Pe >= 0)."""
    lx = L if lx is None else lx
    fixed = asperities(L, lx)
    mob = place(n_mobile(phi, L, lx), L, lx, seed, fixed)
    centers = fixed + mob
    if mirror:
        centers = [[round((lx - x) % lx, 3), y] for x, y in centers]
    return {"centers": centers, "frozen": list(range(len(fixed)))}
