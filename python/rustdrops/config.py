"""The run configuration: the paper's parameters (Table S1) plus run control, validated on
construction, round-tripping to TOML with the same keys."""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import tomli_w

from . import _rustdrops
from .errors import ConfigError

DYNAMICS = ("cahn-hilliard", "allen-cahn")
AREA_CONSTRAINTS = ("penalty", "lagrange", "none")
SUBDOMAIN_BCS = ("periodic", "noflux", "dirichlet")
LAPLACIANS = ("5pt", "9pt")
ADVECTIONS = ("central2", "central4")
INTEGRATORS = ("euler", "imex", "imex2", "etd1", "etdrk2")


# Measured deformation of droplets in the dense scene (benchmarks/deformation.py; L = 128,
# packing 0.67, R = 8, xi = 2, boxes of 48, one seed; results/deformation*.csv): the largest
# half-width of the phi >= phi0/4 region about a droplet's centroid, minus its relaxed value,
# divided by R, at Pe*d = 0.4, 1.6 (2000 time units of flow), 6.4, 12.8 (25000 units), the
# maximum over d = 0.1, 0.5, 1.0.
_PED = (0.4, 1.6, 6.4, 12.8)
_GROWTH = (0.09, 0.09, 0.38, 0.42)


def deformation_growth(Ped: float) -> float:
    """Relative growth of a droplet's half-width in shear at Pe*d (measured table, linear in
    log2(Pe*d) between its points, extended beyond 12.8 with the slope of the last doubling)."""
    if Ped <= _PED[0]:
        return _GROWTH[0]
    lx = [math.log2(p) for p in _PED]
    x = math.log2(Ped)
    for k in range(len(_PED) - 1):
        if x <= lx[k + 1]:
            f = (x - lx[k]) / (lx[k + 1] - lx[k])
            return _GROWTH[k] + f * (_GROWTH[k + 1] - _GROWTH[k])
    slope = (_GROWTH[-1] - _GROWTH[-2]) / (lx[-1] - lx[-2])
    return _GROWTH[-1] + slope * (x - lx[-1])


def auto_l_sub(R: float, xi: float, Ped: float = 0.0) -> int:
    """Default subdomain side: the larger of (a) the droplet diameter plus a margin of 4 xi on
    each side for the interface tail (2R + 8 xi: 32 for R = 8, xi = 2), and (b) twice the
    sheared half-width R + xi + R g(Pe*d) (g = ``deformation_growth``) plus 4 sites on each
    side for the recentring offset (up to 2 sites) and excursions beyond the measured maximum;
    rounded up to an even number. For R = 8, xi = 2: 32 up to Pe*d of about 4, 34-36 above
    (a 32-site box let a droplet escape at Pe*d = 12.8, d = 0.1)."""
    tail = 2 * R + 8 * xi
    sheared = 2 * (R + xi + R * deformation_growth(Ped)) + 8
    n = math.ceil(max(tail, sheared) - 1e-9)
    return n + (n % 2)


@dataclass
class Config:
    """All parameters of one run. Keys follow the paper's symbols.

    ``None`` means "derive it": ``Lx = L``, ``dt`` from Table S1 (or the largest stable power of
    two for an untabulated ``d``), ``L_sub`` from ``auto_l_sub(R, xi, Pe * d)``. ``target_error``
    (instead of ``dt``) makes ``run`` choose dt on the relaxed scene so that the estimated
    relative time error of <V_par> is at most this (``rustdrops.timestep``).
    """

    # --- channel and droplets (Table S1)
    L: int = 128
    Lx: int | None = None
    R: float = 8.0
    xi: float = 2.0
    eps: float = 0.05
    M: float = 0.1
    d: float = 0.5
    Pe: float = 2.0
    packing_fraction: float = 0.67
    # --- numerics
    dt: float | None = None
    L_sub: int | None = None
    dynamics: str = "cahn-hilliard"
    area_constraint: str = "penalty"
    mu_area: float | None = None
    subdomain_bc: str = "periodic"
    laplacian: str = "5pt"
    advection: str = "central2"
    integrator: str = "euler"
    target_error: float | None = None
    # --- run control (time units)
    t_relax: float = 1e4
    t_sim: float = 1e5
    sample_every: int = 100
    seed: int = 0
    centers: list[tuple[float, float]] | None = None
    frozen: list[int] = field(default_factory=list)
    threads: int = 0
    check_every: int = 1
    # --- outputs
    overlap_every: int | None = None
    overlap_dy: int = 2
    snapshot_every: int | None = None
    flush_every: int = 100
    checkpoint_every: int = 0

    def __post_init__(self) -> None:
        self._check_types()
        self._check_ranges()

    # ------------------------------------------------------------------ checks
    def _check_types(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            kind = _KINDS[f.name]
            optional = f.name in _OPTIONAL
            if v is None:
                if optional:
                    continue
                raise ConfigError(f"{f.name}: must be given ({_DESC[kind]})", f.name)
            if kind == "int":
                if isinstance(v, bool) or not isinstance(v, int):
                    if isinstance(v, float) and v.is_integer() and math.isfinite(v):
                        v = int(v)
                        setattr(self, f.name, v)
                    else:
                        raise ConfigError(f"{f.name}: must be an integer, got {v!r}", f.name)
                if abs(v) > 2**62:
                    raise ConfigError(f"{f.name}: must be below 2**62 in magnitude, got {v}",
                                      f.name)
            elif kind == "float":
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise ConfigError(f"{f.name}: must be a number, got {v!r}", f.name)
                setattr(self, f.name, float(v))
                if not math.isfinite(float(v)):
                    raise ConfigError(f"{f.name}: must be finite, got {v}", f.name)
            elif kind == "str":
                if not isinstance(v, str):
                    raise ConfigError(f"{f.name}: must be a string, got {v!r}", f.name)
            elif kind == "centers":
                try:
                    pts = [(float(p[0]), float(p[1])) for p in v]
                    bad = any(len(p) != 2 for p in v)
                except (TypeError, ValueError, IndexError, KeyError):
                    bad = True
                if bad or isinstance(v, str | bytes):
                    raise ConfigError("centers: must be a list of [x, y] pairs", "centers")
                if not all(math.isfinite(c) for p in pts for c in p):
                    raise ConfigError("centers: coordinates must be finite", "centers")
                self.centers = pts
            elif kind == "intlist":
                if isinstance(v, str | bytes) or not hasattr(v, "__iter__"):
                    raise ConfigError("frozen: must be a list of droplet indices", "frozen")
                vals = list(v)
                if not all(isinstance(i, int) and not isinstance(i, bool) for i in vals):
                    raise ConfigError("frozen: must be a list of integers", "frozen")
                if any(i < 0 for i in vals):
                    raise ConfigError("frozen: indices must be >= 0", "frozen")
                self.frozen = sorted(set(vals))

    def _check_ranges(self) -> None:
        # checks that must precede anything derived (divisions, unsigned engine types)
        for key in ("R", "xi", "eps", "M", "d"):
            v = getattr(self, key)
            if not v > 0:
                raise ConfigError(f"{key}: must be finite and > 0, got {v}", key)
        for key in ("R", "xi"):
            v = getattr(self, key)
            if v > 1e4:
                raise ConfigError(f"{key}: must be <= 1e4 lattice units, got {v}", key)
        for key in ("L", "Lx", "L_sub"):
            v = getattr(self, key)
            if v is not None and not 1 <= v <= 65536:
                raise ConfigError(f"{key}: must be in [1, 65536], got {v}", key)
        if self.Pe < 0:
            raise ConfigError(f"Pe: must be finite and >= 0, got {self.Pe}", "Pe")
        for key, allowed in (
            ("dynamics", DYNAMICS),
            ("area_constraint", AREA_CONSTRAINTS),
            ("subdomain_bc", SUBDOMAIN_BCS),
            ("laplacian", LAPLACIANS),
            ("advection", ADVECTIONS),
            ("integrator", INTEGRATORS),
        ):
            v = getattr(self, key)
            if v not in allowed:
                alts = ", ".join(f'"{a}"' for a in allowed)
                raise ConfigError(f"{key}: got {v!r}, allowed: {alts}", key)
        if not 0.0 < self.packing_fraction < 0.91:
            raise ConfigError(
                f"packing_fraction: must be in (0, 0.91) (hexagonal close packing of discs), "
                f"got {self.packing_fraction}",
                "packing_fraction",
            )
        if self.t_relax < 0:
            raise ConfigError(f"t_relax: must be >= 0, got {self.t_relax}", "t_relax")
        if self.sample_every < 1:
            raise ConfigError(
                f"sample_every: must be a whole number of time units >= 1, got {self.sample_every}",
                "sample_every",
            )
        if self.t_sim < 0 or not float(self.t_sim / self.sample_every).is_integer():
            raise ConfigError(
                f"t_sim: must be >= 0 and a multiple of sample_every = {self.sample_every}, "
                f"got {self.t_sim}",
                "t_sim",
            )
        if self.seed < 0 or self.seed >= 2**63:
            raise ConfigError(f"seed: must be in [0, 2**63), got {self.seed}", "seed")
        if not 1 <= self.check_every <= 1_000_000:
            raise ConfigError(f"check_every: must be in [1, 1000000] time units, got "
                              f"{self.check_every}", "check_every")
        if not 0 <= self.threads <= 1024:
            raise ConfigError(f"threads: must be in [0, 1024] (0 = all cores), got {self.threads}",
                              "threads")
        for key in ("overlap_every", "snapshot_every", "checkpoint_every"):
            v = getattr(self, key + "_") if key != "checkpoint_every" else self.checkpoint_every
            if v < 0 or (v > 0 and v % self.sample_every):
                raise ConfigError(
                    f"{key}: must be 0 (off) or a positive multiple of sample_every = "
                    f"{self.sample_every}, got {v}",
                    key,
                )
        if not 1 <= self.overlap_dy <= self.L:
            raise ConfigError(f"overlap_dy: must be in [1, L = {self.L}], got {self.overlap_dy}",
                              "overlap_dy")
        if self.flush_every < 1:
            raise ConfigError(f"flush_every: must be >= 1 sample, got {self.flush_every}",
                              "flush_every")
        if self.d <= 0:
            raise ConfigError(f"d: must be finite and > 0, got {self.d}", "d")
        if self.mu_area is not None and self.mu_area < 0:
            raise ConfigError(f"mu_area: must be >= 0, got {self.mu_area}", "mu_area")
        if self.dt is not None and self.dt <= 0:
            raise ConfigError(f"dt: must be > 0, got {self.dt}", "dt")
        if self.target_error is not None:
            if not 0 < self.target_error <= 0.5:
                raise ConfigError(f"target_error: must be in (0, 0.5] (relative error of "
                                  f"<V_par>), got {self.target_error}", "target_error")
            if self.dt is not None:
                raise ConfigError(f"target_error: give dt or target_error, not both (dt = "
                                  f"{self.dt})", "target_error")
            if not self.Pe > 0:
                raise ConfigError("target_error: bounds the relative error of <V_par> and needs "
                                  "Pe > 0; give dt instead", "target_error")
        if self.L_sub is not None and self.L_sub < 1:
            raise ConfigError(f"L_sub: must be >= 1, got {self.L_sub}", "L_sub")
        if self.centers is not None and len(self.centers) == 0:
            raise ConfigError("centers: must not be empty (omit it for random placement)",
                              "centers")
        n = self.n_droplets
        if self.frozen and self.frozen[-1] >= n:
            raise ConfigError(f"frozen: index {self.frozen[-1]} out of range 0..{n - 1}", "frozen")
        if self.centers is not None:
            for i, (_, y) in enumerate(self.centers):
                if not 0 <= y <= self.L:
                    raise ConfigError(f"centers: centre {i} has y = {y}, must be in [0, L = "
                                      f"{self.L}]", "centers")
        # physics ranges, stability bound and subdomain size live in the engine (one source)
        self.derived = _rustdrops.validate(self.engine_params())

    # ------------------------------------------------------------------ derived values
    @property
    def Lx_(self) -> int:
        return self.L if self.Lx is None else self.Lx

    @property
    def overlap_every_(self) -> int:
        """Overlap profiles every this many time units (default 10 samples; 0 = off)."""
        return 10 * self.sample_every if self.overlap_every is None else self.overlap_every

    @property
    def snapshot_every_(self) -> int:
        """Field snapshots every this many time units (default 10 samples; 0 = off)."""
        return 10 * self.sample_every if self.snapshot_every is None else self.snapshot_every

    @property
    def mu_area_(self) -> float:
        """Area-penalty strength; default 2000 alpha, which holds A_i = sum phi^2/phi0^2 of an
        isolated Allen-Cahn droplet within about 1% of pi R^2 at every d (deficit ~ 17 alpha /
        mu_area, measured; see docs/model.md)."""
        return 2000.0 * self.alpha if self.mu_area is None else self.mu_area

    @property
    def dt_(self) -> float:
        if self.dt is not None:
            return self.dt
        return _rustdrops.default_dt(self.d, self.dynamics, self.eps, self.xi, self.M,
                                     self.laplacian)

    @property
    def L_sub_(self) -> int:
        if self.L_sub is not None:
            return self.L_sub
        return auto_l_sub(self.R, self.xi, self.Pe * self.d)

    @property
    def n_droplets(self) -> int:
        if self.centers is not None:
            return len(self.centers)
        return round(self.packing_fraction * self.Lx_ * self.L / (math.pi * self.R**2))

    @property
    def alpha(self) -> float:
        return self.eps / self.d

    @property
    def kappa(self) -> float:
        return self.alpha * self.xi**2 / 2

    @property
    def V(self) -> float:
        """Velocity unit V = M eps / L."""
        return self.M * self.eps / self.L

    @property
    def vmax(self) -> float:
        return self.Pe * self.V

    def engine_params(self) -> dict[str, Any]:
        return {
            "L": self.L, "Lx": self.Lx_, "R": self.R, "xi": self.xi, "eps": self.eps,
            "M": self.M, "d": self.d, "Pe": self.Pe, "dt": self.dt_, "L_sub": self.L_sub_,
            "dynamics": self.dynamics, "area_constraint": self.area_constraint,
            "mu_area": self.mu_area_, "subdomain_bc": self.subdomain_bc,
            "laplacian": self.laplacian, "advection": self.advection,
            "integrator": self.integrator,
        }

    # ------------------------------------------------------------------ (de)serialisation
    def to_dict(self) -> dict[str, Any]:
        """Only the user-facing keys (None values omitted, as TOML has no null)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            if f.name == "centers":
                v = [list(p) for p in v]
            out[f.name] = v
        return out

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_toml())

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        names = [f.name for f in fields(cls)]
        for k in data:
            if k not in names:
                close = difflib.get_close_matches(k, names, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(f"{k}: unknown config key{hint}", k)
        return cls(**data)

    @classmethod
    def from_toml(cls, text: str) -> Config:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"config: not valid TOML: {e}", "config") from None
        return cls.from_dict(data)

    @classmethod
    def load(cls, path: str | Path) -> Config:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"config: file {str(p)!r} not found", "config")
        return cls.from_toml(p.read_text())

    def replace(self, **changes: Any) -> Config:
        d = self.to_dict()
        d.update(changes)
        return Config.from_dict(d)

    def with_overrides(self, items: list[str]) -> Config:
        """Apply CLI ``--set key=value`` items (values parsed as TOML, bare words as strings)."""
        d = self.to_dict()
        names = [f.name for f in fields(self)]
        for item in items:
            if "=" not in item:
                raise ConfigError(f"--set: expected key=value, got {item!r}", "--set")
            k, v = item.split("=", 1)
            k = k.strip()
            if k not in names:
                close = difflib.get_close_matches(k, names, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(f"{k}: unknown config key{hint}", k)
            d[k] = parse_value(v.strip())
        return Config.from_dict(d)


def parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


_KINDS = {
    "L": "int", "Lx": "int", "R": "float", "xi": "float", "eps": "float", "M": "float",
    "d": "float", "Pe": "float", "packing_fraction": "float", "dt": "float", "L_sub": "int",
    "dynamics": "str", "area_constraint": "str", "mu_area": "float", "subdomain_bc": "str",
    "laplacian": "str", "advection": "str", "integrator": "str", "target_error": "float",
    "t_relax": "float",
    "t_sim": "float",
    "sample_every": "int", "seed": "int", "centers": "centers", "frozen": "intlist",
    "threads": "int", "check_every": "int", "overlap_every": "int", "overlap_dy": "int",
    "snapshot_every": "int",
    "flush_every": "int", "checkpoint_every": "int",
}
_OPTIONAL = {"Lx", "dt", "L_sub", "centers", "overlap_every", "snapshot_every", "mu_area",
             "target_error"}
_DESC = {"int": "an integer", "float": "a number", "str": "a string", "centers": "pairs",
         "intlist": "integers"}

assert set(_KINDS) == {f.name for f in dataclasses.fields(Config)}
