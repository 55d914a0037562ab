"""Choosing the time step by a target error (``target_error``) instead of by ``dt``.

The error that decides the physics of a run is that of the droplets' mean velocity along the
flow, <V_par>. Its time-discretisation error is estimated on the scene itself: from the
relaxed state, the same window is run at a ladder of steps dt_max, dt_max / 2, ... (dt_max the
largest power of two under the integrator's stability limits), the mean x-displacement of the
droplets is extrapolated to dt -> 0 from the two finest runs (Richardson, with the integrator's
order), and each run's relative error against that limit is measured. The largest step whose
error is at most ``target_error`` is chosen (the largest power of two below the fitted error
law if none of the ladder meets it). The ladder, the estimated errors and the choice are
written to ``dt_selection.json`` in the run directory and into the Parquet metadata.

Costs a few hundred steps per level on the full scene (about 0.3 s for the default scene).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .config import Config
from .errors import ConfigError
from .simulation import Simulation

# nominal order of each integrator; the order used for the extrapolation is the one observed
# on the scene between the three finest levels, clamped to [1, nominal] (imex2 and etdrk2
# are second order for a lone droplet but first order in <V_par> in dense scenes, where the
# other droplets' fields are frozen over a step: docs/performance.md section 6)
ORDER = {"euler": 1, "imex": 1, "imex2": 2, "etd1": 1, "etdrk2": 2}
COURANT = 0.1  # vmax dt limit of the advection (engine)
# the bounds are for the worst lattice mode with one overlapping neighbour; keep 10 % for sites
# where several overlap (a triple junction raises the overlap stiffness)
SAFETY = 0.9
DT_FLOOR = 2.0**-12


@dataclass
class Level:
    dt: float
    steps: int
    displacement: float
    err_vpar: float
    err_traj: float
    err_area: float
    wall_s: float


@dataclass
class DtChoice:
    """The outcome of a dt selection (see the module docstring)."""

    target_error: float
    dt: float
    estimated_error: float
    window: float
    order: float
    limited_by: str
    levels: list[Level] = field(default_factory=list)

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=1)

    @classmethod
    def from_json(cls, text: str) -> DtChoice:
        d = json.loads(text)
        d["levels"] = [Level(**x) for x in d["levels"]]
        return cls(**d)


def dt_max(cfg: Config) -> tuple[float, str]:
    """The largest power-of-two step at most 0.9 of the integrator's stability bound and within
    the Courant limit vmax dt <= 0.1, and which of the two set it ("stability", "courant")."""
    lim, what = math.inf, "courant"
    bound = cfg.derived.get("dt_bound_integrator", cfg.derived["dt_bound"])
    if math.isfinite(bound):
        lim, what = SAFETY * bound, "stability"
    vmax = cfg.vmax
    if vmax > 0 and COURANT / vmax < lim:
        lim, what = COURANT / vmax, "courant"
    lim = min(lim, 64.0)
    dt = 2.0 ** math.floor(math.log2(lim))
    if dt > lim * (1 - 1e-12):
        dt /= 2
    return dt, what


def _positions(sim: Simulation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroids (unwrapped) and body areas A = sum phi^2 / phi0^2 of all droplets."""
    obs = sim.observe()
    area = np.array([float(np.sum(sim.box_field(i)[0] ** 2)) / 4.0 for i in range(sim.n)])
    return obs.column("x").to_numpy(), obs.column("y").to_numpy(), area


def select_dt(sim: Simulation, cfg: Config, target: float, *, window: float = 128.0,
              levels: int = 4) -> DtChoice:
    """Choose dt for ``cfg`` (its ``dt`` is ignored) from the state of ``sim`` (relaxed)."""
    if not cfg.Pe > 0:
        raise ConfigError("target_error: bounds the relative error of <V_par> and needs Pe > 0, "
                          f"got Pe = {cfg.Pe}; give dt instead", "target_error")
    top, limited_by = dt_max(cfg)
    nominal = ORDER.get(cfg.integrator, 1)
    state = sim.state_bytes()
    window = max(window, 4 * top)
    window = math.ceil(window / top) * top
    runs = []
    for k in range(levels):
        dt = top / 2**k
        s = Simulation(cfg.replace(dt=dt, target_error=None))
        s.load_fields(state)
        x0, y0, _ = _positions(s)
        t0 = time.perf_counter()
        s.advance(window)
        wall = time.perf_counter() - t0
        x1, y1, a1 = _positions(s)
        runs.append((dt, int(round(window / dt)), x1 - x0, y1 - y0, a1, wall))
    # observed order of the mean displacement from the three finest levels
    m = [float(np.mean(r[2])) for r in runs[-3:]]
    p = 1.0
    if abs(m[1] - m[2]) > 0 and abs(m[0] - m[1]) > 0:
        p = min(max(math.log2(abs(m[0] - m[1]) / abs(m[1] - m[2])), 1.0), float(nominal))
    # Richardson limit from the two finest levels
    (_, _, dxc, dyc, ac, _), (_, _, dxf, dyf, af, _) = runs[-2], runs[-1]
    f = 1.0 / (2**p - 1)
    dx_lim, dy_lim, a_lim = dxf + f * (dxf - dxc), dyf + f * (dyf - dyc), af + f * (af - ac)
    disp = float(np.mean(dx_lim))
    if not abs(disp) > 0:
        raise ConfigError("target_error: the droplets do not move in the pilot window; give dt "
                          "instead", "target_error")
    lv = []
    for dt, steps, dx, dy, a, wall in runs:
        lv.append(Level(
            dt=dt, steps=steps, displacement=float(np.mean(dx)),
            err_vpar=float(abs(np.mean(dx) - disp) / abs(disp)),
            err_traj=float(np.sqrt(np.mean((dx - dx_lim) ** 2 + (dy - dy_lim) ** 2))),
            err_area=float(np.sqrt(np.mean(((a - a_lim) / a_lim) ** 2))),
            wall_s=wall,
        ))
    ok = [x for x in lv if x.err_vpar <= target]
    if ok:
        best = max(ok, key=lambda x: x.dt)
        chosen, est = best.dt, best.err_vpar
        if best.dt < top:
            limited_by = "target_error"
    else:
        # below the ladder: the fitted error law err = C dt^p from the finest level
        fin = lv[-1]
        c = fin.err_vpar / fin.dt**p
        dt = (target / c) ** (1 / p) if c > 0 else fin.dt
        chosen = max(2.0 ** math.floor(math.log2(dt)), DT_FLOOR)
        est, limited_by = c * chosen**p, "target_error (extrapolated below the ladder)"
    return DtChoice(target_error=target, dt=chosen, estimated_error=est, window=window, order=p,
                    limited_by=limited_by, levels=lv)


def describe(choice: DtChoice) -> str:
    return (f"dt = {choice.dt:g} chosen for target_error = {choice.target_error:g} "
            f"(estimated <V_par> error {choice.estimated_error:.2g}, limited by "
            f"{choice.limited_by})")


def selection_metadata(choice: DtChoice | None) -> dict[bytes, bytes]:
    """The selection for the Parquet metadata, without wall times (same bytes every run)."""
    if choice is None:
        return {}
    d = asdict(choice)
    for lv in d["levels"]:
        lv.pop("wall_s")
    return {b"rustdrops.dt_selection": json.dumps(d).encode()}

