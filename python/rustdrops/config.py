"""The run configuration: the paper's parameters (Table S1) plus numerics, run control and
outputs, validated on construction, round-tripping to TOML with the same keys.

Every key -- its name, group, kind, default, range and one-line doc -- is defined once, in the
engine (``crates/rustdrops-core/src/params.rs``, ``SCHEMA``) and read here through
``_rustdrops.param_schema()``: :class:`Config` is generated from that table, and its checks,
derived defaults (``Lx``, ``dt``, ``L_sub``, ``mu_area``, ...) and derived quantities (alpha,
kappa, V, ...) are computed by the engine (``_rustdrops.resolve_config``). Nothing here lists
keys, kinds or ranges.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import tomli_w

from . import _rustdrops
from .errors import ConfigError

GROUPS = ("physics", "numerics", "run_control", "outputs")


@dataclass(frozen=True)
class ParamSpec:
    """One config key as the engine defines it (see ``_rustdrops.param_schema``)."""

    name: str
    group: str
    kind: str  # "int", "float", "str", "pairs", "ints"
    choices: tuple[str, ...] | None
    default: Any  # None for optional keys
    default_rule: str | None  # how an optional key is derived, or what leaving it out means
    derived: bool  # an optional key the engine resolves (Lx, dt, L_sub, ...)
    optional: bool
    range: str | None  # as the error messages say it, e.g. "in (0, 0.91) (...)"
    doc: str
    engine: bool  # a field of the engine's parameters

    @classmethod
    def from_engine(cls, d: Mapping[str, Any]) -> ParamSpec:
        ch = d["choices"]
        return cls(name=d["name"], group=d["group"], kind=d["kind"],
                   choices=None if ch is None else tuple(ch), default=d["default"],
                   default_rule=d["default_rule"], derived=d["derived"],
                   optional=d["optional"], range=d["range"], doc=d["doc"], engine=d["engine"])


#: Every config key, in order, keyed by name.
SCHEMA: Mapping[str, ParamSpec] = MappingProxyType(
    {s.name: s for s in map(ParamSpec.from_engine, _rustdrops.param_schema())})
assert tuple(dict.fromkeys(s.group for s in SCHEMA.values())) == GROUPS

_TYPES: dict[str, Any] = {"int": int, "float": float, "str": str,
                          "pairs": list[tuple[float, float]], "ints": list[int]}


def kind_of(key: str) -> str | None:
    """The schema kind of a key ("int", "float", "str", "pairs", "ints"), None if unknown."""
    s = SCHEMA.get(key)
    return None if s is None else s.kind


def group_keys(group: str) -> tuple[str, ...]:
    """The keys of one group (``physics``, ``numerics``, ``run_control``, ``outputs``)."""
    if group not in GROUPS:
        raise ValueError(f"unknown group {group!r}, one of {GROUPS}")
    return tuple(k for k, s in SCHEMA.items() if s.group == group)


def deformation_growth(Ped: float) -> float:
    """Relative growth of a droplet's half-width in shear at Pe*d (measured table; the engine's
    ``params::deformation_growth``)."""
    return _rustdrops.deformation_growth(float(Ped))


def auto_l_sub(R: float, xi: float, Ped: float = 0.0) -> int:
    """Default subdomain side (the engine's ``params::auto_l_sub``): the larger of 2R + 8 xi and
    twice the sheared half-width measured at Pe*d plus 8 sites, rounded up to even; 32 for the
    default scene, 34-36 above Pe*d of about 4."""
    return _rustdrops.auto_l_sub(float(R), float(xi), float(Ped))


def _unknown(key: str) -> ConfigError:
    close = difflib.get_close_matches(key, list(SCHEMA), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ConfigError(f"{key}: unknown config key{hint}", key)


class _Group:
    """A read-only view of one group's keys (``cfg.physics.d``)."""

    __slots__ = ("_name", "_values")

    def __init__(self, name: str, values: dict[str, Any]) -> None:
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_values", values)

    def __getattr__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"{self._name} has no key {key!r}") from None

    def __setattr__(self, key: str, value: Any) -> None:
        raise dataclasses.FrozenInstanceError(f"cannot assign to {self._name}.{key}")

    def keys(self) -> tuple[str, ...]:
        return tuple(self._values)

    def as_dict(self) -> dict[str, Any]:
        return dict(self._values)

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v!r}" for k, v in self._values.items())
        return f"{self._name}({inner})"


class _ConfigBase:
    """Behaviour of :class:`Config`; the fields come from the engine's schema."""

    # set in __post_init__ (declared fields, not in __init__, compare or repr)
    derived: Mapping[str, Any]
    resolved: Mapping[str, Any]
    _engine: Mapping[str, Any]

    def __post_init__(self) -> None:
        raw = {k: getattr(self, k) for k in SCHEMA}
        out = _rustdrops.resolve_config(raw)
        for k, v in out["values"].items():  # normalised: ints, floats, sorted frozen, ...
            object.__setattr__(self, k, v)
        object.__setattr__(self, "resolved", MappingProxyType(out["resolved"]))
        object.__setattr__(self, "derived", MappingProxyType(out["derived"]))
        object.__setattr__(self, "_engine", MappingProxyType(out["engine"]))

    # ------------------------------------------------------------------ derived values
    # (computed by the engine; these names are the long-standing public ones)
    @property
    def n_droplets(self) -> int:
        return self.derived["n_droplets"]

    @property
    def alpha(self) -> float:
        return self.derived["alpha"]

    @property
    def kappa(self) -> float:
        return self.derived["kappa"]

    @property
    def sigma(self) -> float:
        return self.derived["sigma"]

    @property
    def V(self) -> float:
        """Velocity unit V = M eps / L."""
        return self.derived["V"]

    @property
    def vmax(self) -> float:
        return self.derived["vmax"]

    def engine_params(self) -> dict[str, Any]:
        """The engine's parameters (every ``engine`` key of the schema, resolved)."""
        return dict(self._engine)

    # ------------------------------------------------------------------ groups
    def group(self, name: str) -> _Group:
        return _Group(name, {k: getattr(self, k) for k in group_keys(name)})

    @property
    def physics(self) -> _Group:
        return self.group("physics")

    # the numerics group is ``cfg.group("numerics")``: ``cfg.numerics`` is the key of that name
    # ("paper" or "fast", issue 12), which took the attribute

    @property
    def run_control(self) -> _Group:
        return self.group("run_control")

    @property
    def outputs(self) -> _Group:
        return self.group("outputs")

    # ------------------------------------------------------------------ (de)serialisation
    def to_dict(self) -> dict[str, Any]:
        """Only the user-facing keys (None values omitted, as TOML has no null)."""
        out: dict[str, Any] = {}
        for k, s in SCHEMA.items():
            v = getattr(self, k)
            if v is None:
                continue
            if s.kind == "pairs":
                v = [list(p) for p in v]
            elif s.kind == "ints":
                v = list(v)
            out[k] = v
        return out

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    def save(self, path: str | Path) -> None:
        Path(path).write_text(self.to_toml())

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Config:
        for k in data:
            if k not in SCHEMA:
                raise _unknown(k)
        return Config(**data)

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
        """A new Config with some keys changed (a Config is frozen); None resets a key to its
        default where it has a derived one."""
        d = self.to_dict()
        d.update(changes)
        return Config.from_dict(d)

    with_ = replace

    def with_overrides(self, items: list[str]) -> Config:
        """Apply CLI ``--set key=value`` items (values parsed as TOML, bare words as strings)."""
        d = self.to_dict()
        for item in items:
            if "=" not in item:
                raise ConfigError(f"--set: expected key=value, got {item!r}", "--set")
            k, v = item.split("=", 1)
            k = k.strip()
            if k not in SCHEMA:
                raise _unknown(k)
            d[k] = parse_value(v.strip())
        return Config.from_dict(d)

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        # rebuilt (and re-checked) from its keys: the engine's mappings are not picklable
        return (Config.from_dict, (self.to_dict(),))


def _field(s: ParamSpec) -> tuple[str, Any, Any]:
    typ = _TYPES[s.kind]
    if s.optional:
        typ = typ | None
    if isinstance(s.default, list):
        f = field(default_factory=list)
    else:
        f = field(default=s.default)
    return (s.name, typ, f)


def _docstring() -> str:
    lines = ["All parameters of one run, frozen; keys follow the paper's symbols.",
             "",
             'Built from the engine\'s schema (``SCHEMA``); ``None`` means "derive it" or "off".',
             "Change keys with :meth:`replace`; :attr:`resolved` has the derived defaults filled",
             "in, :attr:`derived` the derived quantities (alpha, kappa, sigma, V, vmax, dt_bound,",
             "dt_bound_integrator, box, n_droplets). Groups: " + ", ".join(GROUPS) + "."]
    for g in GROUPS:
        lines += ["", f"{g}:"]
        for k in group_keys(g):
            s = SCHEMA[k]
            default = s.default_rule if s.optional else repr(s.default)
            rng = f"; {s.range}" if s.range else ""
            ch = f"; one of {', '.join(s.choices)}" if s.choices else ""
            lines.append(f"    {k} ({s.kind}, default {default}{rng}{ch}): {s.doc}")
    return "\n".join(lines)


Config = dataclasses.make_dataclass(
    "Config",
    [_field(s) for s in SCHEMA.values()]
    + [("derived", Mapping[str, Any], field(init=False, repr=False, compare=False)),
       ("resolved", Mapping[str, Any], field(init=False, repr=False, compare=False)),
       ("_engine", Mapping[str, Any], field(init=False, repr=False, compare=False))],
    bases=(_ConfigBase,),
    frozen=True,
)
Config.__module__ = __name__  # make_dataclass(module=...) is Python 3.12+
Config.__doc__ = _docstring()
Config.__hash__ = None  # type: ignore[assignment]  # list-valued keys
_dataclass_init = Config.__init__


@functools.wraps(_dataclass_init)
def _init(self: Any, *args: Any, **kwargs: Any) -> None:
    for k in kwargs:  # ConfigError with a suggestion instead of TypeError
        if k not in SCHEMA:
            raise _unknown(k)
    _dataclass_init(self, *args, **kwargs)


Config.__init__ = _init

# ``cfg.Lx_``, ``cfg.dt_``, ...: the resolved value of every key with a derived default
for _k, _s in SCHEMA.items():
    if _s.derived:
        setattr(Config, _k + "_", property(
            lambda self, k=_k: self.resolved[k],
            doc=f"{_k} resolved ({_s.default_rule} when not given)"))
del _k, _s


def parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
