"""``numerics = "paper" | "fast"`` (issue 12): what the set resolves to, that keys given by hand
override it, that the CLI refuses a bad value in one line, that the fast set stays within the
measured error of the paper's numerics on a flowing scene, and that ``bench`` and the sweep's
cost classes see it."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import cfg, fields
from rustdrops import Config, ConfigError, Simulation
from rustdrops.bench import run_bench
from rustdrops.sweep import cost_key

# lam_max = 16/3 for the 9-point stencil, 8 for the 5-point one
LAM = {"5pt": 8.0, "9pt": 16.0 / 3.0}


def explicit_bound(c: Config, lap: str) -> float:
    """2 / (M lam (2 alpha + 8 eps + kappa lam)), written out here (SI's explicit Euler bound)."""
    lam, alpha = LAM[lap], c.eps / c.d
    kappa = alpha * c.xi**2 / 2
    return 2.0 / (c.M * lam * (2 * alpha + 8 * c.eps + kappa * lam))


def legal_steps() -> list[float]:
    return sorted([1.0 / n for n in range(1, 2000)] + [float(k) for k in range(1, 50)])


@pytest.mark.parametrize("d", [0.05, 0.1, 0.5, 1.0, 2.0, 3.0])
def test_fast_is_9pt_at_the_largest_legal_step_under_0p9_of_its_bound(d: float) -> None:
    paper, fast = Config(d=d), Config(d=d, numerics="fast")
    assert paper.numerics == "paper" and paper.laplacian is None
    assert paper.laplacian_ == "5pt"
    assert paper.dt_ == {0.05: 0.125, 0.1: 0.25, 0.5: 0.5}.get(d, 1.0)  # Table S1
    assert fast.laplacian is None and fast.laplacian_ == "9pt"
    cap = 0.9 * explicit_bound(fast, "9pt")
    # above 1 the step must also divide the sample interval and the relaxation (d = 1: 3 does
    # not divide 100, so 2)
    fits = [s for s in legal_steps() if s <= cap * (1 + 1e-12)
            and (s <= 1 or (fast.sample_every % s == 0 and fast.t_relax % s == 0))]
    assert fast.dt_ == max(fits)
    assert fast.dt_ == {0.05: 0.25, 0.1: 0.5, 0.5: 2.0, 1.0: 2.0, 2.0: 4.0, 3.0: 5.0}[d]
    assert math.isclose(fast.derived["dt_bound"], explicit_bound(fast, "9pt"), rel_tol=1e-12)


def test_a_step_above_1_that_does_not_divide_the_samples_is_refused() -> None:
    assert Config(d=1.0, numerics="fast", sample_every=30, t_relax=300, t_sim=300).dt_ == 3.0
    with pytest.raises(ConfigError) as ei:
        Config(d=3.0, dt=3.0, sample_every=100)
    assert ei.value.key == "dt" and "divide sample_every = 100" in str(ei.value)
    sim = Simulation(cfg(d=3.0, dt=3.0, sample_every=3))
    with pytest.raises(ConfigError) as ei:
        sim.advance(10.0)  # 3.33 steps: refused, not rounded
    assert ei.value.key == "t" and sim.t == 0.0
    with pytest.raises(ConfigError):
        sim.sample(count=1, every=10)
    sim.advance(9.0)
    assert sim.t == 9.0


def test_keys_given_by_hand_override_the_set() -> None:
    c = Config(d=0.5, numerics="fast", laplacian="5pt")
    assert (c.laplacian_, c.dt_) == ("5pt", 1.0)  # 0.9 of the 5-point bound 1.136
    c = Config(d=0.5, numerics="fast", dt=0.25)
    assert (c.laplacian_, c.dt_) == ("9pt", 0.25)
    c = Config(d=0.5, numerics="fast", integrator="imex")  # imex needs 5pt: paper defaults
    assert (c.laplacian_, c.dt_) == ("5pt", 0.5)
    # old configs that name the stencil still mean what they said
    assert Config(laplacian="9pt").laplacian_ == "9pt"
    # the key survives TOML and the engine parameters equal giving both keys by hand
    c = Config(d=0.5, numerics="fast")
    assert Config.from_toml(c.to_toml()) == c
    assert c.engine_params() == Config(d=0.5, laplacian="9pt", dt=2.0).engine_params()


def test_a_bad_value_is_a_typed_error_and_a_one_line_cli_error(tmp_path: object) -> None:
    with pytest.raises(ConfigError) as ei:
        Config(numerics="quick")
    assert ei.value.key == "numerics"
    p = subprocess.run([sys.executable, "-m", "rustdrops.cli", "run", "--set", "numerics=quick",
                        "--out", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.strip() == "error: numerics: got 'quick', allowed: \"paper\", \"fast\""


def test_fast_is_within_the_measured_error_of_the_paper_on_a_flowing_scene() -> None:
    """A small dense scene at Pe d = 3.2 (d = 0.5), both numerics from one relaxed state over
    the same 1500 units: droplet speed and body area agree to the bars measured on the L = 128
    scene (docs/performance.md: 0.005 % and 0.14 %; here bars of 0.1 % and 0.5 %), and the two
    runs differ (the test sees the stencil). Fails if the fast step were unstable, or a
    different equation."""
    base = cfg(L=64, packing_fraction=0.6, d=0.5, Pe=6.4, threads=1, seed=3)
    sim = Simulation(base)
    sim.relax(500)
    state = sim.state_bytes()
    out = {}
    for numerics in ("paper", "fast"):
        s = Simulation(base.replace(numerics=numerics))
        s.load_fields(state)
        x0 = np.asarray(s.observe()["x"]).copy()
        s.advance(1500)
        x1 = np.asarray(s.observe()["x"])
        f = fields(s)
        out[numerics] = ((x1 - x0).mean() / 1500 / (base.V * base.Pe),
                         float((f**2).sum()) / 4.0 / (s.n * math.pi * base.R**2),
                         float(f.min()))
    (vp, bp, mp), (vf, bf, mf) = out["paper"], out["fast"]
    assert 0.3 < vp < 1.0  # it flows
    assert abs(vf / vp - 1) < 1e-3, (vp, vf)
    assert abs(bf / bp - 1) < 5e-3, (bp, bf)
    assert bf != bp  # the 9-point stencil's interface is measurably different
    assert mf > -0.05 and mp > -0.05  # no grid-scale oscillation


def test_bench_times_fast_beside_paper_from_the_same_state() -> None:
    (row,) = run_bench(sizes=(64,), threads=(1,), units=4.0, repeats=1, numpy=False,
                       warm_units=2.0, overrides=dict(packing_fraction=0.5))
    assert (row.numerics, row.laplacian, row.dt) == ("paper", "5pt", 0.5)
    assert (row.fast_laplacian, row.fast_dt) == ("9pt", 2.0)
    assert row.fast_s_per_unit is not None and row.fast_speedup is not None
    assert math.isclose(row.fast_speedup, row.engine_s_per_unit / row.fast_s_per_unit)
    # a config already at the fast set gets no twin
    (row,) = run_bench(sizes=(64,), threads=(1,), units=4.0, repeats=1, numpy=False,
                       warm_units=2.0, overrides=dict(packing_fraction=0.5, numerics="fast"))
    assert row.fast_speedup is None and (row.laplacian, row.dt) == ("9pt", 2.0)


def test_the_sweep_costs_a_point_by_what_its_numerics_resolve_to() -> None:
    c = Config(L=64, d=0.5, Pe=1.0, threads=1)
    fast = c.replace(numerics="fast")
    assert cost_key(fast) != cost_key(c)
    assert cost_key(fast) == cost_key(c.replace(laplacian="9pt", dt=2.0))
    assert cost_key(c.replace(numerics="fast", integrator="imex")) == cost_key(
        c.replace(integrator="imex"))
