"""Interactive access to the engine: a Simulation can be relaxed, stepped, sampled and
inspected (fields as numpy arrays)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyarrow as pa

from . import _rustdrops
from .config import Config
from .errors import BlowupError, EscapeError

#: A blow-up of the relaxation after this many steps is not the placement's transient.
WARMUP_WINDOW = 1000
#: Steps of the config's dt that the warm-up (at dt / 4) stands for.
WARMUP_STEPS = 5


class Simulation:
    """One scene: N droplet fields on co-moving subdomains in a Poiseuille channel.

    The constructor places the droplets (sharp discs at ``config.centers`` or at random from
    ``config.seed``); call :meth:`relax` for the Pe = 0 relaxation, then :meth:`advance` or
    :meth:`sample`. Time ``t`` counts from the moment the flow is switched on.
    """

    def __init__(self, config: Config | None = None, **overrides: Any) -> None:
        cfg = config if config is not None else Config()
        if overrides:
            cfg = cfg.replace(**overrides)
        self.config = cfg
        self._e = _rustdrops.Engine(
            cfg.engine_params(),
            list(cfg.centers) if cfg.centers is not None else [],
            list(cfg.frozen),
            cfg.packing_fraction,
            cfg.seed,
            cfg.threads,
        )
        self._e.set_check_every(cfg.check_every)
        # the fields are this config's own placement (or a state of its path, load_state):
        # a relaxation that runs away may start again from it (relax)
        self._own_placement = True

    # ------------------------------------------------------------------ state
    @property
    def n(self) -> int:
        """Number of droplets."""
        return self._e.n

    @property
    def t(self) -> float:
        """Time since the flow was switched on (time units)."""
        return self._e.time

    @property
    def step_count(self) -> int:
        return self._e.step

    @property
    def threads(self) -> int:
        return self._e.threads

    @property
    def flow_seconds(self) -> float:
        """Wall seconds spent solving the flow (the FlowSolve phase: force gather, transforms,
        solves) since this simulation was built; 0 under ``flow = "imposed"``."""
        return self._e.flow_seconds

    @property
    def box_shape(self) -> tuple[int, int]:
        """(rows, columns) of every droplet's subdomain."""
        return self._e.box_shape

    def derived(self) -> dict[str, Any]:
        """alpha, kappa, sigma, V, vmax, dt_bound (explicit Euler), dt_bound_integrator (the
        chosen integrator's: etd1 / etdrk2 have their own, imex / imex2 none) and the box size."""
        return dict(self._e.derived())

    # ------------------------------------------------------------------ time stepping
    def relax(self, t: float | None = None) -> None:
        """Relax at Pe = 0 for ``t`` time units (default ``config.t_relax``).

        The placement's sharp, overlapping discs can run away in the first steps at a dt
        near the explicit bound (``numerics = "fast"`` on a dense random scene) although
        the relaxed fields are stable at it: a relaxation that blows up (or whose run-away
        first reaches a box's edge, an ``EscapeError``) within its first
        :data:`WARMUP_WINDOW` steps starts again from the placement with a warm-up
        (:meth:`_warm_up`) and goes on to the same step. Scenes that do not blow up are
        stepped exactly as before; the path taken depends only on the config.
        """
        t = self.config.t_relax if t is None else float(t)
        dt = float(self.config.dt_)
        target = self._e.relax_steps + round(t / dt)
        try:
            self._e.relax(t)
        except (BlowupError, EscapeError):  # a run-away can first show as a box's edge
            if (self.t != 0 or self._e.relax_steps > WARMUP_WINDOW
                    or not self._own_placement):
                raise  # not the placement's transient (or fields set by hand)
            small = 1.0 / math.ceil(4.0 / dt) if dt < 4.0 else 1.0
            try:
                self._warm_up(min(WARMUP_STEPS, target), small)
                self._e.relax((target - self._e.relax_steps) * dt)
            except BlowupError as e:
                raise BlowupError(f"{e}; also after a warm-up at dt = {small:g}: the "
                                  "placement overlaps too deeply for this dt (lower dt, or "
                                  "packing_fraction)") from None
            except EscapeError as e:
                raise EscapeError(f"{e} (also after a warm-up at dt = {small:g})") from None

    def _warm_up(self, steps: int, small: float) -> None:
        """Relax the placement for ``steps`` of this dt at the step ``small`` (dt / 4, or the
        largest legal step below it) and take those fields as that many relaxation steps."""
        twin = Simulation(self.config.replace(dt=small, threads=1))
        twin._e.relax(steps * float(self.config.dt_))
        self._e.load_fields(twin.state_bytes(), relax_steps=steps)

    def advance(self, t: float) -> None:
        """Advance ``t`` time units with the flow on."""
        self._e.advance(float(t))

    def step(self, n: int = 1) -> None:
        """Advance ``n`` time steps of size dt with the flow on."""
        self._e.advance_steps(int(n))

    def set_Pe(self, Pe: float) -> None:
        self._e.set_pe(float(Pe))
        self.config = self.config.replace(Pe=float(Pe))

    def sample(self, count: int = 1, every: int | None = None) -> pa.Table:
        """Take ``count`` trajectory samples ``every`` time units apart (default
        ``config.sample_every``); the state ends at the sample time after the last one."""
        every = self.config.sample_every if every is None else int(every)
        rb, _ = self._e.run_samples(int(count), every, 0, 1)
        return pa.Table.from_batches([rb])

    def sample_with_profiles(
        self, count: int, every: int, overlap_stride: int = 0, overlap_dy: int = 2,
        tail: bool = True,
    ) -> tuple[pa.RecordBatch, dict[str, np.ndarray]]:
        """As :meth:`sample`, also returning the momentum/density profiles and, every
        ``overlap_stride`` samples, the overlap profiles. ``tail=False``: stop one velocity
        window (one time unit) after the last sample instead of a whole interval."""
        rb, extra = self._e.run_samples(int(count), int(every), int(overlap_stride),
                                        int(overlap_dy), bool(tail))
        return rb, dict(extra)

    # ------------------------------------------------------------------ inspection
    def observe(self) -> pa.Table:
        """Centre of mass (body-weighted), mass, area and shape moments of every droplet now."""
        return pa.Table.from_batches([self._e.observe()])

    def box_field(self, i: int) -> tuple[np.ndarray, tuple[int, int]]:
        """Droplet ``i``'s subdomain field (rows = y) and its origin (ox, oy) in lattice sites;
        ``ox`` is unwrapped (continuous across the periodic seam)."""
        return self._e.box_field(int(i))

    def set_box_field(self, i: int, data: np.ndarray) -> None:
        self._own_placement = False  # a relaxation that runs away is not retried
        a = np.ascontiguousarray(data, dtype=np.float64)
        if a.shape != self.box_shape:
            raise ValueError(f"field must have shape {self.box_shape}, got {a.shape}")
        self._e.set_box_field(int(i), a.ravel().tolist())

    def field(self, i: int) -> np.ndarray:
        """Droplet ``i``'s field on the global (L, Lx) grid, zero outside its subdomain."""
        return self._e.global_field(int(i))

    def fields(self) -> np.ndarray:
        """All droplet fields on the global grid, shape (N, L, Lx)."""
        return np.stack([self.field(i) for i in range(self.n)])

    def h(self) -> np.ndarray:
        """h = sum_i phi_i^2 on the global grid."""
        return self._e.h_q()[0]

    def overlap_density(self) -> np.ndarray:
        """eps * sum_{i<j} phi_i^2 phi_j^2 on the global grid."""
        h, q = self._e.h_q()
        return 0.5 * self.config.eps * (h * h - q)

    def composite(self) -> tuple[np.ndarray, np.ndarray]:
        """(label, phi_max): index of the dominant droplet per site (-1: none) and its phi."""
        return self._e.composite()

    def velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """The fluid velocity now: ``u_x`` (L x Lx) on the vertical faces, entry ``[j, i]`` at
        (x = i, y = j + 1/2), and ``u_y`` ((L + 1) x Lx) on the horizontal faces, entry
        ``[j, i]`` at (x = i + 1/2, y = j) (zero on the walls, rows 0 and L). Under
        ``flow = "imposed"`` the Poiseuille profile on the faces; under ``"stokes"`` the last
        solved flow."""
        return self._e.velocity()

    def stream_function(self) -> np.ndarray:
        """The streamfunction psi at the cell corners ((L + 1) x Lx, entry ``[j, i]`` at
        (x = i, y = j)), psi = 0 on the lower wall: u_x = d_y psi, u_y = -d_x psi."""
        return self._e.stream_function()

    def net_force(self) -> tuple[float, float] | None:
        """The mobile droplets' net force on the fluid in the state now, (F_x, F_y), the force
        density -sum_i phi_i grad mu_i summed over the channel before the solve removes its
        mean (``mean_force``: removed without frozen droplets by default, where it is a lattice
        error; kept with them, where it is the push the obstacles take). Under
        ``flow = "stokes"`` only (a fresh diagnostic solve); None under ``"imposed"``."""
        return self._e.net_force()

    def frozen(self) -> list[bool]:
        return list(self._e.frozen())

    # ------------------------------------------------------------------ checkpoints
    def state_bytes(self) -> bytes:
        return self._e.to_bytes()

    def load_state(self, data: bytes) -> None:
        self._e.load_bytes(data)

    def load_relaxed(self, data: bytes) -> None:
        """Start from the :meth:`state_bytes` of a simulation that has only relaxed (no flow
        time) and whose config differs from this one at most in ``Pe``: the fields, boxes,
        clocks and flow state, exactly as if this simulation had relaxed itself (the
        relaxation has no drive, so it does not read Pe). Refused (``CheckpointError``) for
        another config or a state with flow time."""
        self._e.load_relaxed(data)

    def load_fields(self, data: bytes) -> None:
        """Load the fields and box positions of a state saved by :meth:`state_bytes` under other
        numerics (dt, laplacian, advection, ...; same droplets, boxes of the state's size or
        larger: each field is then re-embedded where it was) and reset the clocks to zero:
        restart one relaxed state with several integrators, or give it room for a stronger
        drive."""
        self._own_placement = False  # a relaxation that runs away is not retried
        self._e.load_fields(data)
