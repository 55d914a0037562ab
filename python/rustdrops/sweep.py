"""Parameter sweeps: a grid (or list) of configurations, each run in its own hive-style
directory, executed on Dask (an embedded LocalCluster, a running scheduler, or SLURM).

A sweep file (TOML)::

    [base]                      # config keys shared by every point
    L = 128
    t_relax = 2000
    t_sim = 20000
    sample_every = 20

    [grid]                      # cartesian product, keys in this order
    seed = [0, 1, 2]

    [[points]]                  # optional: explicit sub-grids, each a cartesian product of
    d = 0.1                     # its own list values; combined with every [grid] combination
    Pe = [1.0, 2.0, 4.0]

    [analysis]
    t_eq = 5000                 # passed to rustdrops.observables.analyze

    [sweep]                     # optional
    layout = ["d", "Pe", "seed"]   # directory key order (default: points keys, then grid keys)
    checkpoint_every = 2000        # default: about a tenth of t_sim
    threads = 1                    # engine threads per point (default 1: one per Dask worker)
    share_relaxation = false       # true: points that differ only in Pe (and outputs) start
                                   # from one relaxation, made once (OUT/_relaxed/), same bytes
    keep_final_state = false       # true: each point keeps its final_state.bin
    start_from = "run/final_state.bin"  # optional: every point starts from this state (its
                                   # fields, under the point's numerics and drive; then the
                                   # point's t_relax, often 0); a path from the working directory

    [cluster]                   # optional: SLURM via dask_jobqueue (pip install 'rustdrops[slurm]')
    type = "slurm"
    queue = "compute"
    cores = 32                  # cores per job = simulations per job (one thread each)
    memory = "64GB"
    walltime = "04:00:00"
    jobs = 4
    account = "myproject"       # optional; also job_extra_directives = ["--qos=long"]

Each point runs in ``OUT/d=0.1/Pe=2.0/seed=0/`` (the varying keys, values formatted from the
validated config: floats as Python's shortest round-trip repr, so ``2.0`` not ``2``), holding
``trajectory.parquet``, ``config.toml`` and ``observables.parquet``. The hive keys are also
written as columns of ``observables.parquet`` with the config's own types, so
``polars.scan_parquet("OUT/**/observables.parquet", hive_partitioning=True)`` reads the whole
sweep as one table without dtype clashes (polars takes a column from the file when the file has
it). ``OUT/sweep_status.parquet`` lists every point's status, time and error.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import statistics
import time
import tomllib
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .config import SCHEMA, Config, kind_of
from .errors import ConfigError

SECTIONS = ("base", "grid", "points", "analysis", "sweep", "cluster")
# list-valued config keys (centers, frozen): only in [base]
LIST_KEYS = tuple(k for k, s in SCHEMA.items() if s.kind in ("pairs", "ints"))
CONFIG_KEYS = tuple(SCHEMA)
OBSERVABLES = "observables.parquet"
STATUS = "sweep_status.parquet"
#: the keys of a sweep file's [sweep] section
SWEEP_KEYS = ("layout", "checkpoint_every", "threads", "share_relaxation", "keep_final_state",
              "start_from")


# ---------------------------------------------------------------------------- the sweep file
@dataclass
class SweepSpec:
    """A parsed sweep file."""

    base: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)
    points: list[dict[str, Any]] = field(default_factory=list)
    analysis: dict[str, Any] = field(default_factory=dict)
    sweep: dict[str, Any] = field(default_factory=dict)
    cluster: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SweepSpec:
        for k in data:
            if k not in SECTIONS:
                raise ConfigError(f"sweep: unknown section [{k}] (allowed: "
                                  f"{', '.join(SECTIONS)})", k)
        spec = cls(
            base=dict(data.get("base", {})),
            grid={k: (list(v) if isinstance(v, list) else [v])
                  for k, v in data.get("grid", {}).items()},
            points=[dict(p) for p in data.get("points", [])],
            analysis=dict(data.get("analysis", {})),
            sweep=dict(data.get("sweep", {})),
            cluster=dict(data.get("cluster", {})),
        )
        spec._check()
        return spec

    @classmethod
    def load(cls, path: str | Path) -> SweepSpec:
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"sweep: file {str(p)!r} not found", "sweep")
        try:
            data = tomllib.loads(p.read_text())
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"sweep: {p} is not valid TOML: {e}", "sweep") from None
        return cls.from_dict(data)

    def _check(self) -> None:
        for where, keys in (("base", self.base), ("grid", self.grid),
                            *((f"points[{i}]", p) for i, p in enumerate(self.points))):
            for k in keys:
                if k not in CONFIG_KEYS:
                    raise ConfigError(f"{where}.{k}: unknown config key", k)
                if where != "base" and k in LIST_KEYS:
                    raise ConfigError(f"{where}.{k}: list-valued keys can only be set in [base]",
                                      k)
        for k, v in self.grid.items():
            if not v:
                raise ConfigError(f"grid.{k}: empty list of values", k)
        for k in self.analysis:
            if k not in ("t_eq",):
                raise ConfigError(f"analysis.{k}: unknown key (allowed: t_eq)", k)
        for k in self.sweep:
            if k not in SWEEP_KEYS:
                raise ConfigError(f"sweep.{k}: unknown key (allowed: {', '.join(SWEEP_KEYS)})",
                                  k)
        for k in ("share_relaxation", "keep_final_state"):
            if not isinstance(self.sweep.get(k, False), bool):
                raise ConfigError(f"sweep.{k}: must be true or false, got {self.sweep[k]!r}", k)
        start = self.sweep.get("start_from")
        if start is not None:
            if not isinstance(start, str) or not start:
                raise ConfigError(f"sweep.start_from: must be the path of a state file, got "
                                  f"{start!r}", "start_from")
            if self.sweep.get("share_relaxation", False):
                raise ConfigError("sweep.start_from: cannot be combined with share_relaxation "
                                  "(the points start from the state, not from a relaxation of "
                                  "the placement)", "start_from")

    @property
    def t_eq(self) -> float | None:
        v = self.analysis.get("t_eq")
        return None if v is None else float(v)


@dataclass
class Point:
    """One configuration of a sweep and where it runs."""

    values: dict[str, Any]  # the hive keys and their (validated) values, in layout order
    config: Config
    relpath: str  # e.g. "d=0.1/Pe=2.0/seed=0"


def format_value(key: str, v: Any) -> str:
    """A value as it appears in a directory name: the same string for the same config value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if kind_of(key) == "float" or isinstance(v, float):
        return repr(float(v))
    if isinstance(v, int):
        return str(v)
    s = str(v)
    if not s or any(c in s for c in "/=\\") or s.startswith("."):
        raise ConfigError(f"{key}: value {s!r} cannot be used in a directory name", key)
    return s


def _product(d: dict[str, Any]) -> list[dict[str, Any]]:
    keys = list(d)
    vals = [v if isinstance(v, list) else [v] for v in d.values()]
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*vals)]


def expand(spec: SweepSpec) -> list[Point]:
    """All points of a sweep, in a stable order, duplicates removed."""
    grid = _product(spec.grid) if spec.grid else [{}]
    pts = [c for p in spec.points for c in _product(p)] if spec.points else [{}]
    combos = [{**p, **g} for p in pts for g in grid]
    order: list[str] = []
    for p in spec.points:
        order += [k for k in p if k not in order]
    order += [k for k in spec.grid if k not in order]
    layout = list(spec.sweep.get("layout", order))
    missing = [k for k in order if k not in layout]
    if missing:
        raise ConfigError(f"sweep.layout: must list every varying key; missing {missing}",
                          "layout")
    out: list[Point] = []
    seen: set[str] = set()
    for combo in combos:
        data = {**spec.base, **combo}
        if "threads" in spec.sweep:
            data["threads"] = spec.sweep["threads"]
        try:
            cfg = Config.from_dict(data)
        except ConfigError as e:
            where = ", ".join(f"{k}={v!r}" for k, v in combo.items())
            raise ConfigError(f"point ({where}): {e}", e.key) from None
        if cfg.checkpoint_every == 0:
            ck = spec.sweep.get("checkpoint_every")
            if ck is None:  # about ten checkpoints per run, so a killed point loses little
                ck = max(1, round(cfg.t_sim / 10 / cfg.sample_every)) * cfg.sample_every
            cfg = cfg.replace(checkpoint_every=int(ck))
        values = {k: getattr(cfg, k) for k in layout}
        rel = "/".join(f"{k}={format_value(k, v)}" for k, v in values.items()) or "point"
        if rel in seen:
            continue
        seen.add(rel)
        out.append(Point(values, cfg, rel))
    return out


# ---------------------------------------------------------------------------- one point
def point_state(run_dir: Path) -> str:
    """'done' (observables present), 'failed' (error.txt: rerun from scratch), 'resume' (a
    checkpoint or parts left by a killed run), 'analyse' (trajectory finished, no
    observables) or 'new'."""
    if (run_dir / OBSERVABLES).is_file():
        return "done"
    if (run_dir / "error.txt").is_file():  # a failed run may leave a partial trajectory
        return "failed"
    if (run_dir / "checkpoint.bin").is_file() or (run_dir / "parts").is_dir():
        return "resume"
    if (run_dir / "trajectory.parquet").is_file():
        return "analyse"
    return "new"


def _comparable(cfg: Config) -> dict[str, Any]:
    d = cfg.to_dict()
    for k in ("threads", "checkpoint_every", "flush_every"):  # do not change the results
        d.pop(k, None)
    if cfg.dynamics == "cahn-hilliard":  # the area terms act only under Allen-Cahn
        d.pop("area_constraint", None)
        d.pop("mu_area", None)
    return d


def _arrow_type(key: str) -> pa.DataType:
    return {"float": pa.float64(), "int": pa.int64(), "str": pa.string()}.get(
        kind_of(key) or "str", pa.string())


def harmonise(path: Path, values: dict[str, Any]) -> None:
    """Write the hive keys into observables.parquet with the config's types, so a hive scan of
    the sweep sees one dtype per column (polars takes the file's column over the path's)."""
    tab = pq.read_table(path)
    changed = False
    for k, v in values.items():
        typ = _arrow_type(k)
        col = pa.array([v] * tab.num_rows, type=typ)
        if k in tab.column_names:
            i = tab.column_names.index(k)
            if tab.schema.field(i).type == typ and tab.column(i).to_pylist() == col.to_pylist():
                continue
            tab = tab.set_column(i, k, col)
        else:
            tab = tab.append_column(k, col)
        changed = True
    if changed:
        tmp = path.with_name(path.name + ".tmp")
        pq.write_table(tab, tmp)
        os.replace(tmp, path)


def analyse_point(run_dir: Path, values: dict[str, Any], t_eq: float | None) -> dict[str, Any]:
    """Write run_dir/observables.parquet (rustdrops.observables.analyze), give it the hive keys
    as typed columns, and return its scalars."""
    from .observables import analyze

    analyze(run_dir, t_eq=t_eq)
    out = run_dir / OBSERVABLES
    harmonise(out, values)
    row = pq.read_table(out).slice(0, 1).to_pylist()[0]
    return {k: row.get(k) for k in ("V_par", "gamma2", "Psi_prime") if k in row}


#: config keys that a run's relaxation does not read (besides Pe: no drive while relaxing)
NOT_IN_RELAXATION = ("Pe", "t_sim", "overlap_every", "snapshot_every", "checkpoint_every",
                     "flush_every", "overlap_dy", "threads")


def relax_config(cfg: Config) -> Config:
    """The config whose relaxation every point that differs from ``cfg`` only in the keys of
    :data:`NOT_IN_RELAXATION` shares: Pe = 0, and the keys whose defaults read Pe or the
    run's outputs (the box side, dt, stencil) fixed at ``cfg``'s resolved values."""
    return cfg.replace(Pe=0.0, L_sub=cfg.L_sub_, dt=cfg.dt_, laplacian=cfg.laplacian_,
                       t_sim=0.0, overlap_every=0, snapshot_every=0, checkpoint_every=0,
                       threads=1)


def relax_key(cfg: Config) -> str:
    d = relax_config(cfg).to_dict()
    return json.dumps({k: v for k, v in sorted(d.items()) if k not in NOT_IN_RELAXATION},
                      sort_keys=True, default=str)


def shared_relaxations(spec: SweepSpec, points: list[Point], out: Path
                       ) -> dict[str, list[Point]]:
    """Under ``[sweep] share_relaxation``: the groups of points that have not sampled yet
    (new, failed, or killed before their first sample: :func:`_unsampled`; with a relaxation
    and no dt pilot) that share one relaxation, by its file name in ``out/_relaxed/`` (a hash
    of :func:`relax_key`); a group of one relaxes on its own unless its state is there already
    (made by an earlier sweep, or copied in to continue a study from it)."""
    if not spec.sweep.get("share_relaxation", False):
        return {}
    groups: dict[str, list[Point]] = {}
    for p in points:
        cfg = worker_config(spec, p)
        if cfg.t_relax > 0 and cfg.target_error is None and _unsampled(out / p.relpath):
            name = hashlib.sha256(relax_key(cfg).encode()).hexdigest()[:16]
            groups.setdefault(name, []).append(p)
    return {k: v for k, v in groups.items()
            if len(v) >= 2 or (out / "_relaxed" / f"{k}.bin").is_file()}


def _unsampled(run_dir: Path) -> bool:
    """A point with no sample yet: new, failed, or killed before its first sample (a
    ``parts/`` with no checkpoint, or a checkpoint saved during its own relaxation); a shared
    relaxed state replaces whatever such a point holds (:func:`rustdrops.run.run`)."""
    from .run import checkpoint_header

    state = point_state(run_dir)
    if state in ("new", "failed"):
        return True
    if state != "resume":
        return False
    ck = run_dir / "checkpoint.bin"
    head = checkpoint_header(ck)
    return not ck.is_file() or (head is not None and head["samples_done"] == 0)


def make_relaxed(cfg_dict: dict[str, Any], path: str) -> str:
    """Relax ``cfg_dict`` (a :func:`relax_config`) once and keep its state in ``path`` (a
    re-run finds it there; a killed relaxation continues from ``path.partial``, saved every
    minute); returns the path. Runs on a Dask worker."""
    from .run import relaxed_state

    p = Path(path)
    if not p.is_file():
        p.parent.mkdir(parents=True, exist_ok=True)
        partial = p.with_name(p.name + ".partial")
        state = relaxed_state(Config.from_dict(cfg_dict), partial=partial)
        tmp = p.with_name(p.name + f".tmp{os.getpid()}")
        tmp.write_bytes(state)
        os.replace(tmp, p)
        partial.unlink(missing_ok=True)
    return str(p)


def run_point(cfg_dict: dict[str, Any], run_dir: str, values: dict[str, Any],
              t_eq: float | None, reanalyse: bool = False,
              relaxed: str | None = None, start_from: str | None = None,
              keep_state: bool = False) -> dict[str, Any]:
    """Run (or resume) one point and analyse it; a fresh point starts from the relaxed state
    in the file ``relaxed`` if given (:func:`make_relaxed`), or from the state file
    ``start_from`` (``run(start=)``); ``keep_state`` keeps its final state. Runs on a Dask
    worker; never raises: a failure is written to run_dir/error.txt and returned."""
    from .run import run

    d = Path(run_dir)
    t0 = time.monotonic()
    res: dict[str, Any] = {"path": run_dir, "status": "failed", "seconds": 0.0, "error": ""}
    try:
        cfg = Config.from_dict(cfg_dict)
        d.mkdir(parents=True, exist_ok=True)
        old = d / "config.toml"
        if old.is_file() and _comparable(Config.load(old)) != _comparable(cfg):
            raise ConfigError(f"{d}: holds a run with a different config; remove it or use "
                              "another --out", "config")
        state = point_state(d)
        if state == "done" and not reanalyse:
            res.update(status="skipped")
            return res
        rel = Path(relaxed).read_bytes() if relaxed else None
        kw: dict[str, Any] = {"relaxed": rel, "start": start_from, "keep_state": keep_state}
        if state == "failed":  # start it again from scratch (its partial outputs go)
            run(cfg, d, resume=False, **kw)
        elif state != "done" or not (d / "trajectory.parquet").is_file():
            run(cfg, d, resume=True, **kw)
        res.update(analyse_point(d, values, t_eq))
        (d / "error.txt").unlink(missing_ok=True)
        res["status"] = "resumed" if state == "resume" else "done"
    except Exception as e:  # recorded, so that the other points go on
        res["error"] = f"{type(e).__name__}: {e}"
        try:
            d.mkdir(parents=True, exist_ok=True)
            (d / "error.txt").write_text(traceback.format_exc())
        except OSError:
            pass
    res["seconds"] = time.monotonic() - t0
    return res


# ---------------------------------------------------------------------------- cost
def site_updates(cfg: Config, relax: bool = True) -> float:
    """N droplets x L_sub^2 x time steps (relaxation included unless ``relax=False``)."""
    steps = math.ceil(((cfg.t_relax if relax else 0.0) + cfg.t_sim) / cfg.dt_)
    return float(cfg.n_droplets * cfg.L_sub_**2 * steps)


def measure_rate(cfg: Config, seconds: float = 0.5) -> float:
    """Site-updates per second of one single-threaded simulation of this scene."""
    from .simulation import Simulation

    sim = Simulation(cfg.replace(threads=1))
    n = 4
    while True:
        t0 = time.perf_counter()
        sim.step(n)
        el = time.perf_counter() - t0
        if el > seconds or n > 1 << 20:
            return cfg.n_droplets * cfg.L_sub_**2 * n / el
        n *= 2


def _run_dt(cfg: Config) -> float:
    """The step a point runs with; under ``target_error`` (chosen at run time, after the
    relaxation) the default step of its numerics, which the estimate then assumes."""
    return float(cfg.replace(target_error=None).dt_) if cfg.target_error is not None \
        else float(cfg.dt_)


def cost_key(cfg: Config) -> tuple[tuple[str, Any], ...]:
    """What sets a point's cost per step and per sample: its config with the keys that do not
    change it removed or replaced by what they resolve to. Two points with the same key cost
    the same per step (and per sample) and are measured once.

    Removed: ``Pe`` (it enters only through the box side ``L_sub``, kept resolved; the stokes
    solve costs the same at any Pe), ``seed``, ``d``, ``eps``, ``M`` (only through dt, kept
    resolved; under ``target_error`` the default dt, see :func:`_run_dt`), ``eta`` and
    ``mu_area`` (values, not methods), ``t_relax``, ``t_sim``, ``sample_every``,
    ``checkpoint_every``, ``flush_every`` (how long, how often: the estimate multiplies by
    them), ``packing_fraction`` and ``centers`` (kept as the droplet count N), ``overlap_every``
    and ``snapshot_every`` (kept as on/off: a sample's own cost is measured), and what a
    dynamics or flow model ignores (the area constraint under Cahn-Hilliard, ``friction`` and
    ``flow_every`` under the imposed flow); ``numerics`` is kept as what it resolves to (dt and
    ``laplacian``)."""
    d = cfg.to_dict()
    for k in ("Pe", "seed", "d", "eps", "M", "eta", "mu_area", "target_error", "t_relax",
              "t_sim", "sample_every", "checkpoint_every", "flush_every", "packing_fraction",
              "centers", "overlap_every", "snapshot_every", "overlap_dy", "L_sub", "dt", "Lx",
              "flow_every", "numerics", "laplacian"):
        d.pop(k, None)
    if cfg.dynamics == "cahn-hilliard":
        d.pop("area_constraint", None)
    if cfg.flow == "imposed":
        d.pop("friction", None)
    else:
        d["flow_every"] = int(cfg.flow_every_)
    d.update(N=int(cfg.n_droplets), L_sub=int(cfg.L_sub_), dt=_run_dt(cfg), Lx=int(cfg.Lx_),
             laplacian=cfg.laplacian_,
             overlap=bool(cfg.overlap_every_ // cfg.sample_every),
             snapshots=bool(cfg.snapshot_every_ // cfg.sample_every))
    d["frozen"] = len(cfg.frozen)
    return tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in d.items()))


def cost_label(cfg: Config) -> str:
    """A short description of a point's cost class (the keys that usually differ)."""
    s = (f"N={cfg.n_droplets} box={cfg.L_sub_} L={cfg.L}x{cfg.Lx_} dt={_run_dt(cfg):g} "
         f"{cfg.dynamics} {cfg.integrator} {cfg.laplacian_} {cfg.advection} {cfg.flow}")
    if cfg.flow != "imposed":
        s += f"/{cfg.flow_every_}"
    return s


@dataclass
class StepCost:
    """The measured cost of one simulation (one thread unless the config says otherwise):
    wall seconds per time step with the flow on and during the relaxation, and a sample's own
    cost beyond the steps of its velocity window (the run's observers included)."""

    s_per_step: float
    s_per_relax_step: float
    s_per_sample: float
    s_per_heavy_sample: float  # extra for a sample that also takes overlap profiles/snapshots
    site_rate: float  # site-updates per second with the flow on
    steps_timed: int
    seconds: float  # wall time spent measuring (building the scene included)
    cpu_fraction: float = 1.0  # process CPU / wall time while stepping (< 1: a busy machine)
    # a point's cost beyond its steps and samples (:func:`measure_overhead`): the run's set-up
    # and output files and the analysis, fixed and per sample
    s_per_point: float = 0.0
    s_per_output_sample: float = 0.0

    def relax_seconds(self, cfg: Config) -> float:
        """Estimated wall seconds of ``cfg``'s relaxation alone."""
        return round(cfg.t_relax / _run_dt(cfg)) * self.s_per_relax_step

    def point_seconds(self, cfg: Config, t_done: float = 0.0, samples_done: int = 0,
                      relax: bool = True) -> float:
        """Estimated wall seconds of a run of ``cfg`` (from ``t_done`` time units with the
        flow on and ``samples_done`` samples, for a point resumed from its checkpoint): the
        relaxation, t_sim + 1 time units with the flow on (the last sample's velocity window),
        and every sample, and the point's overhead (its set-up, output files and analysis:
        ``s_per_point`` plus ``s_per_output_sample`` for each of its samples, all of which the
        analysis reads). ``relax=False``: a point that starts from a shared relaxation."""
        dt = _run_dt(cfg)
        flow = max(0, round((cfg.t_sim + 1 - t_done) / dt))
        n_total = int(round(cfg.t_sim / cfg.sample_every)) + 1
        left = max(0, n_total - samples_done)
        a, b = (cfg.overlap_every_ // cfg.sample_every, cfg.snapshot_every_ // cfg.sample_every)

        def multiples(s: int) -> int:  # sample indices in [samples_done, n_total) that s divides
            return 0 if not s else -(-n_total // s) - -(-samples_done // s)

        heavy = multiples(a) + multiples(b) - (multiples(math.lcm(a, b)) if a and b else 0)
        return ((self.relax_seconds(cfg) if samples_done == 0 and relax else 0.0)
                + flow * self.s_per_step
                + left * self.s_per_sample + heavy * self.s_per_heavy_sample
                + self.s_per_point + n_total * self.s_per_output_sample)


class CostProbe:
    """One class's measurement (:func:`measure_cost`), in steps that can be interleaved with
    other classes' (:func:`measure_costs`): building the scene, relaxing ``warm_units`` time
    units (leaving the sharp initial discs) and timing one chunk of relaxation (a quarter of
    ``seconds``) happen on construction; each :meth:`chunk` times one chunk of ``chunks`` with
    the flow on (a whole number of time units and of flow solves, at least ``min_steps``
    steps, about ``seconds / chunks`` each); :meth:`finish` times the samples and returns the
    :class:`StepCost` (the median chunk: the machine may be shared)."""

    def __init__(self, cfg: Config, seconds: float = 0.4, min_steps: int = 16,
                 warm_units: float = 5.0, chunks: int = 5) -> None:
        from .simulation import Simulation

        self.t_start = time.perf_counter()
        self.cfg = cfg.replace(target_error=None, dt=_run_dt(cfg)) \
            if cfg.target_error is not None else cfg
        self.sim = sim = Simulation(self.cfg)
        self.dt = dt = float(self.cfg.dt_)
        self.unit = max(1, round(1.0 / dt))  # steps per time unit (the checks and recentring)
        self.stride = math.lcm(self.unit, int(self.cfg.flow_every_)
                               if self.cfg.flow != "imposed" else 1)
        self.min_steps = min_steps
        sim.relax(max(1, round(warm_units / dt)) * dt)  # whole steps (dt may be > 1)
        t0 = time.perf_counter()
        sim.relax(self.stride * dt)
        guess = (time.perf_counter() - t0) / self.stride
        n = self._steps_for(0.25 * seconds, guess)
        t0 = time.perf_counter()
        sim.relax(n * dt)
        self.s_relax = (time.perf_counter() - t0) / n
        sim.step(self.stride)  # the flow on (the stokes solver's first solve)
        self.n = self._steps_for(seconds / chunks, self.s_relax)
        self.times: list[float] = []
        self.cpu = 0.0
        self.wall = 0.0
        self.spent = time.perf_counter() - self.t_start

    def _steps_for(self, budget: float, per_step: float) -> int:
        n = max(self.min_steps, math.ceil(budget / max(per_step, 1e-9)))
        return min(-(-n // self.stride) * self.stride, 1 << 22)

    def chunk(self) -> None:
        c0, t0 = time.process_time(), time.perf_counter()
        self.sim.step(self.n)
        el = time.perf_counter() - t0
        self.times.append(el / self.n)
        self.cpu += time.process_time() - c0
        self.wall += el
        self.spent += el

    def finish(self) -> StepCost:
        """Time the samples (each beside one velocity window of plain steps: a sample's own
        cost is the difference; the median over five plain samples, and over three that also
        take the overlap profiles and snapshots where the config has them)."""
        from .observers import Sample, default_observers

        t_fin = time.perf_counter()
        sim, cfg, unit = self.sim, self.cfg, self.unit
        s_step = statistics.median(self.times)
        obs = default_observers(cfg)

        def one_sample(index: int) -> float:
            t0 = time.perf_counter()
            sim.step(unit)
            t1 = time.perf_counter()
            for o in obs:
                o.before(sim, index)
            ov = 1 if any(o.wants_overlap(index) for o in obs) else 0
            rb, extra = sim.sample_with_profiles(1, cfg.sample_every, ov, cfg.overlap_dy,
                                                 tail=False)  # one time unit, then the sample
            smp = Sample(t=sim.t, index=index, rows=rb, extra=extra)
            for o in obs:
                o.record(smp)
            return (time.perf_counter() - t1) - (t1 - t0)

        one_sample(0)  # warm-up (first allocations and conversions of the process)
        one_sample(1)
        plain = max(0.0, statistics.median(one_sample(i) for i in range(1, 6)))
        heavy = max(0.0, statistics.median(one_sample(0) for _ in range(3)) - plain)
        return StepCost(s_per_step=s_step, s_per_relax_step=self.s_relax, s_per_sample=plain,
                        s_per_heavy_sample=heavy,
                        site_rate=cfg.n_droplets * cfg.L_sub_**2 / s_step,
                        steps_timed=len(self.times) * self.n,
                        seconds=self.spent + time.perf_counter() - t_fin,
                        cpu_fraction=self.cpu / self.wall if self.wall else 1.0)


def measure_cost(cfg: Config, seconds: float = 0.4, min_steps: int = 16,
                 warm_units: float = 5.0) -> StepCost:
    """Measure :class:`StepCost` on a fresh simulation of ``cfg`` itself (its own dt, box,
    droplets, stencil, integrator and flow; ``cfg.threads`` as given, so pass threads = 1 for
    a sweep worker): see :class:`CostProbe`. About ``1.4 * seconds`` of wall time."""
    probe = CostProbe(cfg, seconds, min_steps, warm_units)
    for _ in range(5):
        probe.chunk()
    return probe.finish()


def _mini_config(cfg: Config, k: int) -> Config:
    """``cfg`` cut to ``k`` samples at the shortest legal interval (one time unit, or one step
    when dt > 1) with no relaxation, its output strides kept in samples: the same files, rows
    and analysis per sample as the point, at a few steps' cost."""
    se = int(cfg.sample_every)
    s = max(1, math.ceil(_run_dt(cfg)))

    def stride(v: int) -> int:
        return v // se * s if v else 0

    return cfg.replace(target_error=None, dt=_run_dt(cfg), t_relax=0.0, sample_every=s,
                       t_sim=float(k * s), overlap_every=stride(cfg.overlap_every_),
                       snapshot_every=stride(cfg.snapshot_every_),
                       checkpoint_every=stride(cfg.checkpoint_every))


def overhead_key(cfg: Config) -> tuple[Any, ...]:
    """Points whose overhead (:func:`measure_overhead`) is the same: the rows and files per
    sample and the size the measurement runs at; not the numerics."""
    n_total = int(round(cfg.t_sim / cfg.sample_every)) + 1
    se = int(cfg.sample_every)
    return (cfg.L, cfg.Lx_, cfg.n_droplets, cfg.L_sub_, cfg.flow, len(cfg.frozen),
            cfg.overlap_every_ // se, cfg.snapshot_every_ // se,
            cfg.checkpoint_every // se if cfg.checkpoint_every else 0, cfg.flush_every,
            cfg.overlap_dy, min(n_total, OVERHEAD_MAX_SAMPLES))


#: the longest trajectory :func:`measure_overhead` runs; beyond it the cost per sample is
#: extrapolated linearly
OVERHEAD_MAX_SAMPLES = 1000


def measure_overhead(cfg: Config, cost: StepCost,
                     log: Callable[[str], None] | None = None) -> tuple[float, float]:
    """A point's cost beyond its steps and samples, as (seconds per point, seconds per
    sample): the run's set-up (the scene, the output directory), its output files (parts,
    flushes, checkpoints, the final tables) and the analysis (:func:`analyse_point`). Measured
    by running :func:`run_point` itself on :func:`_mini_config` of ``cfg`` at two lengths
    (``k2`` = the point's samples, at most :data:`OVERHEAD_MAX_SAMPLES`, and ``k2 / 10``; a
    first short run warms the imports) and taking away what ``cost`` gives their steps and
    samples; a straight line through the two. Returns (0, 0) if a run fails."""
    import shutil
    import tempfile

    n_total = int(round(cfg.t_sim / cfg.sample_every)) + 1
    k2 = max(4, min(n_total, OVERHEAD_MAX_SAMPLES))
    k1 = max(2, k2 // 10)
    bare = replace(cost, s_per_point=0.0, s_per_output_sample=0.0)
    over: dict[int, float] = {}
    tmp = Path(tempfile.mkdtemp(prefix="rustdrops-overhead-"))
    try:
        for i, k in enumerate((k1, k1, k2)):
            mini = _mini_config(cfg, k)
            t0 = time.perf_counter()
            res = run_point(mini.to_dict(), str(tmp / f"run{i}"), {}, None)
            wall = time.perf_counter() - t0
            if res["status"] not in ("done", "resumed"):
                if log is not None:
                    log(f"  (overhead not measured: {res['error']})")
                return 0.0, 0.0
            over[k] = wall - bare.point_seconds(mini)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    slope = max(0.0, (over[k2] - over[k1]) / (k2 - k1)) if k2 > k1 else 0.0
    return max(0.0, over[k1] - slope * k1), slope


def _probe_bytes(cfg: Config) -> float:
    """Rough memory of one simulation (its boxes' arrays and the channel-sized fields)."""
    return 8.0 * (16 * cfg.n_droplets * cfg.L_sub_**2 + 16 * cfg.L * cfg.Lx_)


def measure_costs(cfgs: list[Config], seconds: float = 0.4, chunks: int = 5,
                  max_bytes: float = 1e9) -> list[StepCost]:
    """:func:`measure_cost` of several configs with their flow-on chunks interleaved (round
    robin), so that a burst of load from other work on the machine falls on every class
    instead of on one; classes are held together in batches of at most ``max_bytes`` of
    simulations."""
    out: list[StepCost] = []
    i = 0
    while i < len(cfgs):
        batch, size = [], 0.0
        while i < len(cfgs) and (not batch or size + _probe_bytes(cfgs[i]) <= max_bytes):
            batch.append(cfgs[i])
            size += _probe_bytes(cfgs[i])
            i += 1
        probes = [CostProbe(c, seconds, chunks=chunks) for c in batch]
        for _ in range(chunks):
            for p in probes:
                p.chunk()
        out += [p.finish() for p in probes]
    return out


def pack_longest_first(seconds: list[float], workers: int) -> list[float]:
    """Longest-processing-time-first packing of independent jobs onto ``workers`` workers
    (each job to the least-loaded worker, longest first); the workers' loads. The sweep's wall
    time is their maximum (at most 4/3 of the optimum, and never below the longest job)."""
    import heapq

    loads = [(0.0, i) for i in range(max(1, workers))]
    for s in sorted(seconds, reverse=True):
        load, i = heapq.heappop(loads)
        heapq.heappush(loads, (load + s, i))
    return [load for load, _ in sorted(loads, key=lambda x: x[1])]


def _progress(run_dir: Path) -> tuple[float, int]:
    """(flow time done, samples done) of a point resumed from its checkpoint; (0, 0) if none
    can be read (the point then counts in full)."""
    from .run import checkpoint_header

    head = checkpoint_header(run_dir / "checkpoint.bin")
    return (head["t"], head["samples_done"]) if head else (0.0, 0)


# ---------------------------------------------------------------------------- clusters
def slurm_cluster(cluster: dict[str, Any]) -> Any:
    """A dask_jobqueue.SLURMCluster (not yet scaled) from a sweep's [cluster] table: every
    option except ``type`` and ``jobs`` is passed through; ``processes`` defaults to ``cores``
    (one single-threaded simulation per core)."""
    kind = cluster.get("type", "slurm")
    if kind != "slurm":
        raise ConfigError(f"cluster.type: only 'slurm' is supported, got {kind!r}", "cluster")
    try:
        from dask_jobqueue import SLURMCluster
    except ImportError:
        raise ConfigError("cluster: dask_jobqueue is not installed (pip install "
                          "'rustdrops[slurm]')", "cluster") from None
    opts = {k: v for k, v in cluster.items() if k not in ("type", "jobs")}
    cores = int(opts.get("cores", 1))
    opts.setdefault("cores", cores)
    opts.setdefault("processes", cores)
    opts.setdefault("memory", f"{2 * cores}GB")
    return SLURMCluster(**opts)


def make_client(scheduler: str | None, workers: int | None, cluster: dict[str, Any],
                log: Callable[[str], None] = print) -> tuple[Any, Any]:
    """(client, cluster-or-None). Embedded LocalCluster by default: one process per worker,
    one thread each (each simulation also runs with threads = 1, so cores are not
    oversubscribed)."""
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    if cluster:
        c = slurm_cluster(cluster)
        log(f"SLURM cluster: {cluster.get('jobs', 1)} job(s); job script:\n{c.job_script()}")
        c.scale(jobs=int(cluster.get("jobs", 1)))
        return Client(c), c
    n = workers or os.cpu_count() or 1
    c = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                     dashboard_address=":0", host="127.0.0.1")
    return Client(c), c


# ---------------------------------------------------------------------------- driver
def write_status(out: Path, points: list[Point], results: dict[str, dict[str, Any]]) -> None:
    rows = []
    for p in points:
        r = results.get(p.relpath, {})
        rows.append({"path": p.relpath, **{k: format_value(k, v) for k, v in p.values.items()},
                     "status": r.get("status", point_state(out / p.relpath)),
                     "seconds": float(r.get("seconds", math.nan)),
                     "error": r.get("error", "")})
    tmp = out / (STATUS + ".tmp")
    pq.write_table(pa.Table.from_pylist(rows), tmp)
    os.replace(tmp, out / STATUS)


def _hours(s: float) -> str:
    return f"{s:.0f} s" if s < 600 else f"{s / 3600:.3g} h"


def worker_config(spec: SweepSpec, p: Point) -> Config:
    """The config a sweep worker runs for point ``p``: one single-threaded simulation per
    worker, unless the sweep file sweeps ``threads`` itself."""
    return p.config if "threads" in spec.sweep else p.config.replace(threads=1)


def dry_run(spec: SweepSpec, out: Path, workers: int | None = None,
            rate: float | None = None, log: Callable[[str], None] = print,
            measure: Callable[[Config], StepCost] | None = None,
            seconds: float = 0.4, overhead: bool = True) -> dict[str, Any]:
    """List the points with their state and estimated cost; returns the totals.

    Each unfinished point's wall time is estimated from a short measured rate of its own
    numerics: the points are grouped by :func:`cost_key` (same cost per step and per sample),
    each class is measured once by ``measure`` (default :func:`measure_costs`: every class
    with about ``seconds`` of stepping, the classes' chunks interleaved, on one thread as a
    sweep worker runs, or the sweep's ``[sweep] threads``), and a point's estimate is its
    relaxation and flow steps and samples at its class's measured costs
    (:meth:`StepCost.point_seconds`; a point with a checkpoint from where it stopped, a point
    with only its analysis left as 0), plus each point's overhead (set-up, output files and
    analysis, :func:`measure_overhead`, measured once per :func:`overhead_key` when
    ``overhead`` and ``measure`` is not given). The wall time on the workers is a longest-first
    packing of the points (they are independent). Under ``[sweep] share_relaxation`` each
    shared relaxation is one item (``estimates["_relaxed/<name>"]``) and its points are
    estimated without one. With ``rate`` (site-updates per second per
    core) nothing is measured and every point costs ``site_updates / rate``, as before this
    estimate existed.

    Workers: ``workers``, else the ``[cluster]`` table's ``cores x jobs``, else this machine's
    cores. Not estimated: a worker's start (once per worker, not per point) and, under
    ``target_error``, the dt pilot (the default dt of the point's numerics is assumed)."""
    points = expand(spec)
    states = {p.relpath: point_state(out / p.relpath) for p in points}
    todo = [p for p in points if states[p.relpath] != "done"]
    if workers:
        n = workers
    elif spec.cluster:
        n = int(spec.cluster.get("cores", 1)) * int(spec.cluster.get("jobs", 1))
    else:
        n = os.cpu_count() or 1

    classes: dict[Any, dict[str, Any]] = {}
    member: dict[str, int] = {}
    t_measure = time.perf_counter()
    if rate is None:
        for p in todo:
            cfg = worker_config(spec, p)
            key = cost_key(cfg)
            if key not in classes:
                classes[key] = {"class": len(classes), "label": cost_label(cfg),
                                "config": cfg, "points": 0}
            classes[key]["points"] += 1
            member[p.relpath] = classes[key]["class"]
        if measure is None:  # interleaved, so that load from other work hits every class
            costs = measure_costs([c["config"] for c in classes.values()], seconds=seconds)
        else:
            costs = [measure(c["config"]) for c in classes.values()]
        for c, cost in zip(classes.values(), costs, strict=True):
            c["cost"] = cost
        if overhead and measure is None:
            # once per group of classes with the same outputs, on its class of largest dt
            # (the fewest steps to take away)
            groups: dict[Any, list[dict[str, Any]]] = {}
            for c in classes.values():
                groups.setdefault(overhead_key(c["config"]), []).append(c)
            for group in groups.values():
                ref = max(group, key=lambda c: _run_dt(c["config"]))
                fixed, per = measure_overhead(ref["config"], ref["cost"], log=log)
                for c in group:
                    c["cost"] = replace(c["cost"], s_per_point=fixed, s_per_output_sample=per)
    t_measure = time.perf_counter() - t_measure
    by_index = {c["class"]: c for c in classes.values()}

    # [sweep] share_relaxation: a group's relaxation is counted once (none if its state is
    # already in out/_relaxed/), its points without one
    shared = shared_relaxations(spec, todo, out)
    group_of = {p.relpath: name for name, ps in shared.items() for p in ps}
    total = 0.0
    estimates: dict[str, float] = {}
    for name, ps in shared.items():
        p = ps[0]
        line = f"  {'_relaxed/' + name:40s} "
        if (out / "_relaxed" / f"{name}.bin").is_file():
            line += "done     shared by " + str(len(ps))
        else:
            su = site_updates(p.config) - site_updates(p.config, relax=False)
            total += su
            if rate is not None:
                est = su / rate
            else:
                est = by_index[member[p.relpath]]["cost"].relax_seconds(p.config)
            estimates[f"_relaxed/{name}"] = est
            if p.relpath in member:
                member[f"_relaxed/{name}"] = member[p.relpath]
            line += f"new      shared by {len(ps)} site-updates={su:.2e}  est {est:.3g} s"
        log(line)
    for p in points:
        st = states[p.relpath]
        own = p.relpath not in group_of
        su = site_updates(p.config, relax=own)
        line = (f"  {p.relpath:40s} {st:8s} N={p.config.n_droplets:4d} dt={_run_dt(p.config):g} "
                f"box={p.config.L_sub_} site-updates={su:.2e}")
        if st != "done":
            total += su
            if rate is not None:
                est = su / rate if st != "analyse" else 0.0
                line += f"  est {est:.3g} s"
            else:
                c = by_index[member[p.relpath]]
                cost: StepCost = c["cost"]
                t_done, s_done = _progress(out / p.relpath) if st == "resume" else (0.0, 0)
                est = 0.0 if st == "analyse" else cost.point_seconds(p.config, t_done, s_done,
                                                                     relax=own)
                line += (f"  class {c['class']} ({cost.site_rate:.3g} site-updates/s, "
                         f"{cost.s_per_step:.3g} s/step)  est {est:.3g} s")
            estimates[p.relpath] = est
        log(line)
    secs = sum(estimates.values())
    loads = pack_longest_first(list(estimates.values()), n) if estimates else [0.0] * n
    wall = max(loads)
    class_rows = []
    if rate is None and classes:
        log(f"cost classes (points with the same cost per step and per sample; measured on "
            f"{'the sweep threads' if 'threads' in spec.sweep else 'one thread'}, as a worker "
            "runs):")
        for c in classes.values():
            cost = c["cost"]
            class_rows.append({"class": c["class"], "label": c["label"], "points": c["points"],
                               **asdict(cost),
                               "point_seconds": sum(v for k, v in estimates.items()
                                                    if member.get(k) == c["class"])})
            log(f"  class {c['class']}: {c['label']}: {c['points']} point(s), "
                f"{cost.s_per_step:.3e} s/step ({cost.site_rate:.3g} site-updates/s), relax "
                f"{cost.s_per_relax_step:.3e} s/step, sample {cost.s_per_sample * 1e3:.2f} ms"
                + (f" (+{cost.s_per_heavy_sample * 1e3:.2f} ms with overlap/snapshot)"
                   if cost.s_per_heavy_sample else "")
                + f"; overhead {cost.s_per_point:.2f} s per point + "
                f"{cost.s_per_output_sample * 1e3:.2f} ms per sample (set-up, outputs, analysis)"
                + f"; {cost.steps_timed} steps timed, {cost.seconds:.2f} s, cpu/wall "
                f"{cost.cpu_fraction:.2f}")
    eff_rate = rate if rate is not None else (total / secs if secs else None)
    summary = f"{len(points)} points, {len(todo)} to run: {total:.3e} site-updates"
    if todo:
        how = (f"at the given rate {rate:.3g} site-updates/s per core for every point (one "
               "global rate, nothing measured)" if rate is not None else
               f"estimated from a short measured rate of each point's own numerics "
               f"({len(classes)} class{'es' if len(classes) != 1 else ''} measured, "
               f"{t_measure:.1f} s spent measuring; effective {eff_rate:.3g} site-updates/s "
               "per core)")
        summary += (f"; {how}: about {secs:.0f} core-s = {secs / 3600:.3g} core-h, "
                    f"{wall:.0f} s ({_hours(wall)}) on {n} worker(s) (longest points first; "
                    f"total / {n} = {_hours(secs / n)})")
        busy = min((c["cost"].cpu_fraction for c in classes.values()), default=1.0)
        if busy < 0.9:
            summary += (f". The machine was busy while measuring (cpu/wall down to "
                        f"{busy:.2f}): the estimate holds for a machine as loaded as now")
    log(summary)
    return {"points": len(points), "todo": len(todo), "site_updates": total, "rate": eff_rate,
            "core_seconds": secs, "wall_seconds": wall, "workers": n, "worker_seconds": loads,
            "estimates": estimates, "classes": class_rows,
            "class_of": {k: member[k] for k in estimates if k in member},
            "measure_seconds": t_measure if rate is None else 0.0,
            "method": "global rate" if rate is not None else "per-class measured"}


def run_sweep(spec: SweepSpec, out: str | Path, *, scheduler: str | None = None,
              workers: int | None = None, reanalyse: bool = False,
              log: Callable[[str], None] = print) -> dict[str, dict[str, Any]]:
    """Run every unfinished point on Dask, the longest (most site-updates) first; returns
    {relpath: result}. Failed points are recorded (error.txt and sweep_status.parquet) and do
    not stop the others."""
    from dask.distributed import as_completed

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    points = expand(spec)
    results: dict[str, dict[str, Any]] = {}
    todo: list[Point] = []
    for p in points:
        d = out / p.relpath
        if point_state(d) == "done" and not reanalyse:
            # a finished run of another config at the same path is a conflict, not a result
            same = not (d / "config.toml").is_file() or \
                _comparable(Config.load(d / "config.toml")) == _comparable(p.config)
            results[p.relpath] = {"path": p.relpath, "status": "skipped" if same else "failed",
                                  "seconds": 0.0, "error": "" if same else
                                  f"{d} holds a finished run with a different config (a key "
                                  "outside the layout differs); use another --out"}
            if not same:
                log(f"{p.relpath}: {results[p.relpath]['error']}")
        else:
            todo.append(p)
    log(f"sweep: {len(points)} points, {len(points) - len(todo)} finished, "
        f"{len(todo)} to run -> {out}")
    write_status(out, points, results)
    if not todo:
        unify_observables(out)
        return results
    start_from = spec.sweep.get("start_from")
    if start_from is not None:  # read (and refused) here once, not on every worker
        from .run import read_state

        read_state(start_from)
        start_from = str(Path(start_from).resolve())
    local = not scheduler and not spec.cluster
    # longest first (by site-updates), as the dry run's packing assumes: the last point to
    # start is a short one, so the workers finish together
    todo.sort(key=lambda p: site_updates(p.config), reverse=True)
    client, cluster = make_client(scheduler, workers if local else None, spec.cluster, log)
    try:
        # [sweep] share_relaxation: the fresh points that differ only in Pe (and outputs)
        # start from one relaxation, made once per group before them
        relax_of: dict[str, Any] = {}
        for name, ps in shared_relaxations(spec, todo, out).items():
            rcfg = relax_config(worker_config(spec, ps[0]))
            fut = client.submit(make_relaxed, rcfg.to_dict(),
                                str(out / "_relaxed" / f"{name}.bin"),
                                key=f"relax-{name}", pure=False, priority=len(todo) + 1)
            for p in ps:
                relax_of[p.relpath] = fut
        if relax_of:
            log(f"sweep: {len(relax_of)} points share "
                f"{len({id(f) for f in relax_of.values()})} relaxation(s) "
                f"({out / '_relaxed'})")
        futs = {}
        for k, p in enumerate(todo):
            cfg = worker_config(spec, p)
            f = client.submit(run_point, cfg.to_dict(), str(out / p.relpath), p.values,
                              spec.t_eq, reanalyse, relax_of.get(p.relpath), start_from,
                              bool(spec.sweep.get("keep_final_state", False)),
                              key=f"point-{p.relpath}", pure=False,
                              priority=len(todo) - k)
            futs[f] = p
        t0 = time.monotonic()
        for k, f in enumerate(as_completed(futs), 1):
            p = futs[f]
            try:
                r = f.result()
            except Exception as e:  # the worker died (killed, out of memory)
                r = {"path": str(out / p.relpath), "status": "failed", "seconds": math.nan,
                     "error": f"{type(e).__name__}: {e}"}
            results[p.relpath] = r
            extra = ", ".join(f"{n}={r[n]:.4g}" for n in ("V_par", "gamma2")
                              if isinstance(r.get(n), float))
            msg = r["error"] if r["status"] == "failed" else extra
            log(f"[{k}/{len(todo)}] {p.relpath} {r['status']} ({r['seconds']:.1f} s) {msg}  "
                f"elapsed {time.monotonic() - t0:.0f} s")
            write_status(out, points, results)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    unify_observables(out)
    failed = [r for r in results.values() if r["status"] == "failed"]
    if failed:
        log(f"sweep: {len(failed)} point(s) failed; see {out / STATUS} and their error.txt")
    return results


def _common_type(types: list[pa.DataType]) -> pa.DataType:
    uniq = list(dict.fromkeys(t for t in types if not pa.types.is_null(t)))
    if not uniq:
        return pa.null()
    if len(uniq) == 1:
        return uniq[0]
    if all(pa.types.is_integer(t) or pa.types.is_floating(t) for t in uniq):
        return pa.float64()
    return pa.string()


def unify_observables(out: str | Path) -> int:
    """Give every observables.parquet of a sweep the same columns and types (the union; a
    missing column is null), so that one hive scan reads them all. Points analysed by
    different versions of the analysis, or whose configs leave different optional keys unset,
    otherwise differ. Returns the number of files rewritten."""
    files = sorted(Path(out).glob(f"**/{OBSERVABLES}"))
    schemas = {f: pq.read_schema(f) for f in files}
    types: dict[str, list[pa.DataType]] = {}
    for sch in schemas.values():
        for fld in sch:
            types.setdefault(fld.name, []).append(fld.type)
    target = {k: _common_type(v) for k, v in types.items()}
    n = 0
    for f, sch in schemas.items():
        if sch.names == list(target) and all(sch.field(k).type == t for k, t in target.items()):
            continue
        tab = pq.read_table(f)
        cols = {}
        for k, t in target.items():
            if k in tab.column_names:
                c = tab.column(k)
                cols[k] = c if c.type == t else (c.cast(t) if not pa.types.is_string(t)
                                                 else pa.array([None if v is None else str(v)
                                                                for v in c.to_pylist()], t))
            else:
                cols[k] = pa.nulls(tab.num_rows, t)
        tmp = f.with_name(f.name + ".tmp")
        pq.write_table(pa.table(cols), tmp)
        os.replace(tmp, f)
        n += 1
    return n


def load_results(out: str | Path) -> Any:
    """The sweep as one polars DataFrame (one row per point with observables).

    One hive scan when every file has the same columns; when they differ (points analysed by
    different versions of the observables), the files are read one by one and stacked, the
    hive keys coming from the files themselves (see :func:`harmonise`)."""
    import polars as pl

    pattern = str(Path(out) / "**" / OBSERVABLES)
    try:
        return pl.scan_parquet(pattern, hive_partitioning=True).collect()
    except (pl.exceptions.SchemaError, pl.exceptions.ComputeError):
        files = sorted(Path(out).glob(f"**/{OBSERVABLES}"))
        return pl.concat([pl.read_parquet(f) for f in files], how="diagonal_relaxed")
