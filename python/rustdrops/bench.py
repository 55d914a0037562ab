"""Whole-scene benchmarks: the engine's step rate beside a straightforward NumPy implementation
of the same equations and a tight reference kernel, all measured in the same process.

Figures (per scene and thread count):

* ``engine_sups``: site-updates per second of the engine, N x (box sites) x steps / wall time,
  stepping with the flow on (h field, both Laplacians, advection, health checks and recentring
  every time unit included; no sampling).
* ``engine_s_per_unit``: wall seconds per simulated time unit.
* ``ref_sups``: the same count for the tight reference kernel (``rustdrops-core/src/refkernel.rs``:
  one explicit Cahn-Hilliard update per box given a fixed h, no ghosts, no recentring) on the same
  number of boxes of the same size; ``fraction_of_ref = engine_sups / ref_sups``.
* ``engine_cpu_sups``, ``ref_cpu_sups``: the same counts per second of process CPU time (all
  threads; rayon workers that spin while waiting count too). On a shared machine the 1-thread
  CPU figure is the steadier one; wall time is what scaling is judged by.
* ``numpy_s_per_unit``: wall seconds per time unit of the NumPy baseline (one full L x Lx array
  per droplet, as a physicist would write it first: the test suite's ``tests/reference.py``,
  loaded from a source checkout by :func:`load_numpy_baseline`); ``speedup_vs_numpy`` is the
  ratio of the times per time unit (same scene, same dt), the fair comparison since the NumPy
  code updates L x Lx sites per droplet where the engine updates only its box. Without a source
  checkout (an installed wheel) the NumPy columns are empty.
* Under ``flow = "stokes"`` (``--set flow=stokes``), the same relaxed scene is also stepped
  under ``flow = "imposed"`` in the same repeats (interleaved), and the engine's own timer of
  the FlowSolve phase (force gather, mean removal, transforms, banded solves) splits the step:
  ``flow_s_per_step`` (that phase) against ``field_s_per_step`` (the rest of the stokes step:
  h, the box updates with flux-form advection by the face velocities, their windows, checks);
  ``flow_over_field`` is their ratio (issue 11 asks <= 0.5), and ``overhead_vs_imposed`` =
  (stokes step - imposed step) / imposed step, the whole price of the coupling (the general
  flux-form advection included).
* ``numerics = "fast"`` beside the config's own numerics (``numerics = "paper"`` unless set):
  the same relaxed scene is also stepped with the fast set's dt and Laplacian (a twin loaded
  from the same state, interleaved in the same repeats, the same simulated time per repeat):
  ``fast_dt``, ``fast_laplacian``, ``fast_sups`` (its site-updates per second),
  ``fast_s_per_unit`` and ``fast_speedup`` = engine_s_per_unit / fast_s_per_unit, the
  time-to-solution gain (the errors it costs: docs/performance.md), and under stokes
  ``fast_flow_over_field``, the fast twin's own flow/field split. Skipped (None) when the
  config already resolves to the fast set's dt and Laplacian.
"""

from __future__ import annotations

import importlib.util
import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import _rustdrops
from .config import Config
from .simulation import Simulation

NUMPY_BASELINE = Path(__file__).resolve().parents[2] / "benchmarks" / "numpy_baseline.py"


def load_numpy_baseline() -> Callable[[np.ndarray, Config], Any] | None:
    """The NumPy baseline's constructor, ``(phi (N, L, Lx), cfg) -> object with .step()``, from
    ``benchmarks/numpy_baseline.py`` of the source checkout this package runs from (benchmark
    code, not part of the library); None when that file is absent (an installed wheel)."""
    if not NUMPY_BASELINE.is_file():
        return None
    spec = importlib.util.spec_from_file_location("_rustdrops_numpy_baseline", NUMPY_BASELINE)
    if spec is None or spec.loader is None:
        return None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.NumpyBaseline  # type: ignore[no-any-return]


@dataclass
class BenchRow:
    L: int
    threads: int
    droplets: int
    box: int
    dt: float
    dt_bound: float
    steps: int
    engine_sups: float
    engine_s_per_unit: float
    ref_sups: float
    fraction_of_ref: float
    numpy_s_per_unit: float | None
    numpy_sups: float | None
    speedup_vs_numpy: float | None
    engine_cpu_sups: float
    ref_cpu_sups: float
    repeats: int
    engine_times: list[float]
    ref_times: list[float]
    flow: str = "imposed"
    flow_every: int = 1
    s_per_step: float | None = None
    imposed_s_per_step: float | None = None
    flow_s_per_step: float | None = None
    field_s_per_step: float | None = None
    flow_over_field: float | None = None
    overhead_vs_imposed: float | None = None
    numerics: str = "paper"
    laplacian: str = "5pt"
    fast_dt: float | None = None
    fast_laplacian: str | None = None
    fast_sups: float | None = None
    fast_s_per_unit: float | None = None
    fast_speedup: float | None = None
    fast_times: list[float] | None = None
    fast_flow_over_field: float | None = None


def bench_config(L: int, threads: int, **overrides: Any) -> Config:
    kw: dict[str, Any] = dict(L=L, packing_fraction=0.67, d=0.5, t_relax=0.0, threads=threads)
    kw.update(overrides)
    return Config(**kw)


def _numpy_seconds_per_step(sim: Simulation, cfg: Config, max_droplets: int,
                            baseline: Callable[[np.ndarray, Config], Any]) -> tuple[float, int]:
    """Seconds per NumPy step for the scene's current fields (median of 3 steps). At most
    ``max_droplets`` droplets are stepped and the time is scaled by N / k: every part of the
    NumPy step (h, and the per-droplet loop) is linear in N; the cap bounds memory at L = 512."""
    n = sim.n
    k = min(n, max_droplets)
    ref = baseline(np.stack([sim.field(i) for i in range(k)]), cfg)
    ts = []
    for _ in range(3):
        t0 = time.perf_counter()
        ref.step()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * n / k, k


def run_bench(
    sizes: tuple[int, ...] = (128, 256, 512),
    threads: tuple[int, ...] = (1, 2),
    units: float = 10.0,
    repeats: int = 5,
    numpy: bool = True,
    numpy_max_droplets: int = 64,
    warm_units: float = 5.0,
    overrides: dict[str, Any] | None = None,
    log: Any = None,
    fast: bool = True,
) -> list[BenchRow]:
    """Benchmark each L on each thread count; engine and reference kernel are interleaved
    ``repeats`` times and the medians reported (the machine may be shared). ``numpy``: also
    time the NumPy baseline (skipped, with a line to ``log``, when :func:`load_numpy_baseline`
    finds no source checkout). ``fast``: also time ``numerics = "fast"`` from the same state."""
    rows: list[BenchRow] = []
    baseline = load_numpy_baseline() if numpy else None
    if numpy and baseline is None and log is not None:
        log(f"# no NumPy baseline: {NUMPY_BASELINE} not found (it comes with a source checkout)")
    for L in sizes:
        np_step: float | None = None
        for th in threads:
            cfg = bench_config(L, th, **(overrides or {}))
            sim = Simulation(cfg)
            dt = cfg.dt_
            sim.relax(max(1, round(warm_units / dt)) * dt)  # leave the sharp initial discs
            steps = max(1, round(units / dt))
            bh, bw = sim.box_shape
            n = sim.n
            if baseline is not None and np_step is None:
                np_step, _k = _numpy_seconds_per_step(sim, cfg, numpy_max_droplets, baseline)
            e_t: list[float] = []
            r_t: list[float] = []
            e_c: list[float] = []
            r_c: list[float] = []
            f_t: list[float] = []
            i_t: list[float] = []
            twin = None
            if cfg.flow != "imposed":
                twin = Simulation(cfg.replace(flow="imposed"))
                twin.load_fields(sim.state_bytes())
            fast_sim, fast_steps, fast_t, fast_f = None, 0, [], []
            fcfg = cfg.replace(numerics="fast")
            if fast and (fcfg.dt_, fcfg.laplacian_) != (cfg.dt_, cfg.laplacian_):
                fast_sim = Simulation(fcfg)
                fast_sim.load_fields(sim.state_bytes())
                fast_steps = max(1, round(steps * dt / fcfg.dt_))
            for _ in range(repeats):
                f0 = sim.flow_seconds
                c0, t0 = time.process_time(), time.perf_counter()
                sim.step(steps)
                e_t.append(time.perf_counter() - t0)
                e_c.append(time.process_time() - c0)
                f_t.append(sim.flow_seconds - f0)
                if twin is not None:
                    t0 = time.perf_counter()
                    twin.step(steps)
                    i_t.append(time.perf_counter() - t0)
                if fast_sim is not None:
                    f0 = fast_sim.flow_seconds
                    t0 = time.perf_counter()
                    fast_sim.step(fast_steps)
                    fast_t.append(time.perf_counter() - t0)
                    fast_f.append(fast_sim.flow_seconds - f0)
                c0 = time.process_time()
                r_t.append(_rustdrops.reference_kernel_seconds(n, bw, bh, steps, th))
                r_c.append(time.process_time() - c0)
            te, tr = statistics.median(e_t), statistics.median(r_t)
            sites = n * bw * bh * steps
            e_sups, r_sups = sites / te, sites / tr
            spu = te / (steps * dt)
            np_spu = None if np_step is None else np_step / dt
            row = BenchRow(
                L=L, threads=th, droplets=n, box=bw, dt=dt,
                dt_bound=float(sim.derived()["dt_bound"]), steps=steps,
                engine_sups=e_sups, engine_s_per_unit=spu, ref_sups=r_sups,
                fraction_of_ref=e_sups / r_sups, numpy_s_per_unit=np_spu,
                numpy_sups=None if np_step is None else n * L * cfg.Lx_ / np_step,
                speedup_vs_numpy=None if np_spu is None else np_spu / spu,
                engine_cpu_sups=sites / statistics.median(e_c),
                ref_cpu_sups=sites / statistics.median(r_c),
                repeats=repeats, engine_times=e_t, ref_times=r_t,
                flow=cfg.flow, flow_every=cfg.flow_every_, s_per_step=te / steps,
                numerics=cfg.numerics, laplacian=cfg.laplacian_,
            )
            if fast_sim is not None:
                tf = statistics.median(fast_t)
                row.fast_dt, row.fast_laplacian = fcfg.dt_, fcfg.laplacian_
                row.fast_sups = n * bw * bh * fast_steps / tf
                row.fast_s_per_unit = tf / (fast_steps * fcfg.dt_)
                row.fast_speedup = spu / row.fast_s_per_unit
                row.fast_times = fast_t
                if cfg.flow != "imposed":
                    ff = statistics.median(fast_f)
                    rest = statistics.median(t - f for t, f in zip(fast_t, fast_f, strict=True))
                    row.fast_flow_over_field = ff / rest
            if twin is not None:
                # the medians of the per-repeat splits (each repeat's flow and rest together)
                fl = statistics.median(f_t) / steps
                rest = statistics.median(e - f for e, f in zip(e_t, f_t, strict=True)) / steps
                ti = statistics.median(i_t) / steps
                row.imposed_s_per_step, row.flow_s_per_step = ti, fl
                row.field_s_per_step, row.flow_over_field = rest, fl / rest
                row.overhead_vs_imposed = (te / steps - ti) / ti
            rows.append(row)
            if log is not None:
                log(format_row(row))
    return rows


HEADER = (f"{'L':>5} {'thr':>3} {'N':>4} {'box':>4} {'dt':>6} {'dt_bound':>8} "
          f"{'engine sup/s':>12} {'s/unit':>9} {'ref sup/s':>10} {'eng/ref':>7} "
          f"{'numpy s/unit':>12} {'x numpy':>8}")


def format_row(r: BenchRow) -> str:
    nps = "-" if r.numpy_s_per_unit is None else f"{r.numpy_s_per_unit:12.4g}"
    spd = "-" if r.speedup_vs_numpy is None else f"{r.speedup_vs_numpy:8.1f}"
    line = (f"{r.L:>5} {r.threads:>3} {r.droplets:>4} {r.box:>4} {r.dt:>6.3g} "
            f"{r.dt_bound:>8.4f} {r.engine_sups:>12.3e} {r.engine_s_per_unit:>9.4g} "
            f"{r.ref_sups:>10.3e} {r.fraction_of_ref:>7.2f} {nps:>12} {spd:>8}")
    if r.flow_over_field is not None and r.overhead_vs_imposed is not None:
        line += (f"\n      {r.flow} flow_every={r.flow_every}: flow {r.flow_s_per_step:.3e} s/step"
                 f", phase field {r.field_s_per_step:.3e} s/step, flow/field "
                 f"{r.flow_over_field:.2f}; imposed {r.imposed_s_per_step:.3e} s/step, "
                 f"stokes/imposed - 1 = {r.overhead_vs_imposed:+.2f}")
    if r.fast_speedup is not None:
        line += (f"\n      numerics = fast ({r.fast_laplacian}, dt {r.fast_dt:g}): "
                 f"{r.fast_sups:.3e} sup/s, {r.fast_s_per_unit:.4g} s/unit, "
                 f"{r.fast_speedup:.2f}x the time to solution of numerics = {r.numerics} "
                 f"({r.laplacian}, dt {r.dt:g})")
        if r.fast_flow_over_field is not None:
            line += f"; its flow/field {r.fast_flow_over_field:.2f}"
    return line


def rows_to_dicts(rows: list[BenchRow]) -> list[dict[str, Any]]:
    return [asdict(r) for r in rows]


def stability_report(cfg: Config) -> dict[str, Any]:
    """Explicit-Euler stability bounds for a config: its own stencil and dynamics, plus the
    other stencil and dynamics for comparison (same parameters otherwise)."""
    params = cfg.engine_params()
    out: dict[str, Any] = {"dt": cfg.dt_, "dynamics": cfg.dynamics, "laplacian": cfg.laplacian_,
                           "dt_bound": _rustdrops.stability_bound(params)}
    out["margin"] = out["dt_bound"] / cfg.dt_
    table = {}
    for dyn in ("cahn-hilliard", "allen-cahn"):
        for lap in ("5pt", "9pt"):
            p = dict(params, dynamics=dyn, laplacian=lap)
            table[f"{dyn}/{lap}"] = _rustdrops.stability_bound(p)
    out["bounds"] = table
    out["courant"] = cfg.vmax * cfg.dt_
    return out
