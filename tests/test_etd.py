"""The exponential integrators (integrator = "etd1", "etdrk2"): exact mass far above the explicit
bound, the flat interface as their fixed point, orders 1 and 2 by self-convergence and the same
limit as explicit Euler, determinism, checkpoint/resume, and the configurations they refuse."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import rustdrops
from conftest import cfg, fields, masses
from rustdrops import Config, Simulation
from rustdrops.cli import main as cli
from rustdrops.errors import ConfigError

ETD = ("etd1", "etdrk2")


@pytest.mark.parametrize("integ", ETD)
def test_mass_is_exact_far_above_the_explicit_bound(integ: str) -> None:
    # isolated droplet relaxing from a sharp disc and sheared, 15x the explicit bound
    c = cfg(L=64, d=0.05, dt=2.0, Pe=40.0, centers=[(32.0, 24.0)], integrator=integ)
    assert 14 < c.dt_ / c.derived["dt_bound"] < 16
    sim = Simulation(c)
    m0 = masses(sim)
    sim.step(1000)
    f = fields(sim)
    assert np.abs(masses(sim) / m0 - 1).max() < 1e-12
    assert np.isfinite(f).all() and -0.1 < f.min() and f.max() < 2.1
    # dense packing (overlap term, boxes across the seam), 7x the explicit bound
    c = cfg(L=64, packing_fraction=0.6, d=0.5, dt=8.0, Pe=20.0, seed=3, integrator=integ)
    sim = Simulation(c)
    m0 = masses(sim)
    sim.step(300)
    assert np.abs(masses(sim) / m0 - 1).max() < 1e-12


@pytest.mark.parametrize(("integ", "dt"), [("etd1", 8.0), ("etdrk2", 16.0)])
def test_flat_tanh_interface_is_the_fixed_point(integ: str, dt: float) -> None:
    """A flat interface started too sharp (width 1.2 instead of xi = 2) relaxes at 60x / 120x
    the explicit bound to the discrete steady state: uniform along x, within the lattice error
    of the tanh, and one explicit-Euler step from it changes phi by < 1e-12."""
    L, xi = 32, 2.0
    kw = dict(L=L, Lx=24, L_sub=L, xi=xi, d=0.05, Pe=0.0, centers=[(12.0, 16.0)])
    sim = Simulation(cfg(**kw, dt=dt, integrator=integ))
    assert sim.config.dt_ / sim.derived()["dt_bound"] > 50
    y = np.arange(L) + 0.5
    sim.set_box_field(0, (1.0 - np.tanh((y - 16.0) / 1.2))[:, None] * np.ones(sim.box_shape))
    sim.relax(20_000)
    f, _ = sim.box_field(0)
    assert np.ptp(f, axis=1).max() < 1e-12
    assert np.abs(f.mean(axis=1) - (1.0 - np.tanh((y - 16.0) / xi))).max() < 0.02
    e = Simulation(cfg(**kw))
    e.load_fields(sim.state_bytes())
    e.step(1)
    assert np.abs(e.box_field(0)[0] - f).max() < 1e-12


def _lone_sheared(dts: list[float], integ: str, state: bytes, base: dict) -> list[np.ndarray]:
    out = []
    for dt in dts:
        s = Simulation(cfg(**base, dt=dt, integrator=integ))
        s.load_fields(state)
        s.advance(64)
        out.append(fields(s))
    return out


def test_orders_by_self_convergence() -> None:
    """A lone sheared droplet: |phi_dt - phi_dt/2| for dt = 1 -> 1/8 falls at order 2 for etdrk2
    (measured 1.99, 1.99) and 1 for etd1 (1.01, 1.00)."""
    base = dict(L=64, d=0.5, Pe=200.0, centers=[(32.0, 24.0)])
    s0 = Simulation(cfg(**base, dt=0.125))
    s0.relax(40)
    state = s0.state_bytes()
    dts = [1.0, 0.5, 0.25, 0.125]
    for integ, lo, hi in (("etdrk2", 1.8, 2.2), ("etd1", 0.8, 1.2)):
        out = _lone_sheared(dts, integ, state, base)
        e = [float(np.abs(out[i] - out[i + 1]).max()) for i in range(len(dts) - 1)]
        orders = [math.log2(e[i] / e[i + 1]) for i in range(len(e) - 1)]
        assert all(lo <= p <= hi for p in orders), (integ, e, orders)


def test_same_limit_as_explicit_euler() -> None:
    """Self-convergence does not show the limit is right: etdrk2 at dt = 1/4 (error ~1e-7)
    against explicit Euler at dt = 1/8, 1/16, 1/32 differs by Euler's O(dt) error, which halves
    with Euler's dt (order in [0.8, 1.2]) and is below 1e-4 at 1/32."""
    base = dict(L=64, d=0.5, Pe=200.0, centers=[(32.0, 24.0)])
    s0 = Simulation(cfg(**base, dt=0.125))
    s0.relax(40)
    state = s0.state_bytes()
    (x,) = _lone_sheared([0.25], "etdrk2", state, base)
    d = [float(np.abs(x - e).max()) for e in _lone_sheared([1 / 8, 1 / 16, 1 / 32], "euler",
                                                              state, base)]
    orders = [math.log2(d[i] / d[i + 1]) for i in range(len(d) - 1)]
    assert d[-1] < 1e-4 and all(0.8 <= p <= 1.2 for p in orders), (d, orders)


@pytest.mark.parametrize("integ", ETD)
def test_deterministic_across_threads(integ: str) -> None:
    out = []
    for th in (1, 2):
        s = Simulation(cfg(L=64, packing_fraction=0.6, d=0.5, dt=4.0, Pe=20.0, seed=1,
                           integrator=integ, threads=th))
        s.relax(40)
        s.advance(40)
        out.append(s.state_bytes())
    assert out[0] == out[1]


def test_state_round_trip_and_fingerprint() -> None:
    kw = dict(L=64, packing_fraction=0.6, d=0.5, dt=4.0, Pe=20.0, seed=2)
    a = Simulation(cfg(**kw, integrator="etdrk2"))
    a.relax(40)
    st = a.state_bytes()
    a.advance(80)
    b = Simulation(cfg(**kw, integrator="etdrk2"))
    b.load_state(st)
    b.advance(80)
    assert a.state_bytes() == b.state_bytes()
    # a checkpoint of another integrator is refused (params fingerprint)
    for other in ("etd1", "imex2", "euler"):
        o = Simulation(cfg(**{**kw, "dt": 1.0} if other == "euler" else kw, integrator=other))
        with pytest.raises(rustdrops.CheckpointError, match="different parameters"):
            o.load_state(st)


def test_cli_set_integrator_and_resume(tmp_path: Path) -> None:
    """`rustdrops run --set integrator=etdrk2 --set dt=4` runs; the same scene interrupted after
    a checkpoint and resumed from it gives the bytes of the uninterrupted run."""
    base = Config(L=64, d=0.5, Pe=20.0, dt=1.0, t_relax=40, t_sim=400, sample_every=20,
                  flush_every=2, checkpoint_every=100, seed=4, threads=1)
    toml = tmp_path / "c.toml"
    base.save(toml)
    sets = ["--set", "integrator=etdrk2", "--set", "dt=4"]   # dt = 4: 3.5x the explicit bound
    ref = tmp_path / "ref"
    assert cli(["run", str(toml), *sets, "--out", str(ref), "--quiet"]) == 0
    saved = Config.load(ref / "config.toml")
    assert (saved.integrator, saved.dt_) == ("etdrk2", 4.0)

    class Stop(Exception):
        pass

    def stop_after(done: int, total: int) -> None:
        if done == 12:
            raise Stop

    run_dir = tmp_path / "cut"
    with pytest.raises(Stop):
        rustdrops.run(saved, run_dir, on_sample=stop_after)
    assert (run_dir / "checkpoint.bin").is_file()
    seen: list[int] = []
    rustdrops.run(saved, run_dir, resume=True, on_sample=lambda done, total: seen.append(done))
    assert seen[0] == 11                      # continued from the checkpoint at sample 10
    for name in ("trajectory.parquet", "profiles.parquet"):
        assert (run_dir / name).read_bytes() == (ref / name).read_bytes(), name


@pytest.mark.parametrize("integ", ETD)
@pytest.mark.parametrize(
    ("kw", "key"),
    [
        (dict(dynamics="allen-cahn"), "integrator"),
        (dict(laplacian="9pt"), "laplacian"),
        (dict(subdomain_bc="noflux"), "subdomain_bc"),
        (dict(subdomain_bc="dirichlet", L_sub=40), "subdomain_bc"),
        (dict(dt=4.0, Pe=5e4), "Pe"),        # advective Courant limit stays
        (dict(dt=64.0), "dt"),               # the etd step bound (19 / 34 at d = 0.5)
    ],
)
def test_refused_configurations(integ: str, kw: dict[str, object], key: str) -> None:
    with pytest.raises(ConfigError) as ei:
        cfg(integrator=integ, **kw)
    assert ei.value.key == key
    if key != "Pe":
        assert integ in str(ei.value)


def test_step_bounds_and_names() -> None:
    """dt = 32 at d = 0.5 is above etd1's bound (19.07) and below etdrk2's (34.4); the explicit
    bound does not apply to either; an unknown name lists the allowed ones."""
    with pytest.raises(ConfigError) as ei:
        cfg(integrator="etd1", dt=32.0)
    assert ei.value.key == "dt" and "19.07" in str(ei.value)
    bounds = {i: cfg(integrator=i, dt=0.5).derived["dt_bound_integrator"]
              for i in ("euler", "imex2", "etd1", "etdrk2")}
    assert bounds["euler"] == cfg().derived["dt_bound"] and bounds["imex2"] == math.inf
    assert (round(bounds["etd1"], 2), round(bounds["etdrk2"], 2)) == (19.07, 34.42)
    assert cfg(integrator="etd1", dt=16.0).dt_ == 16.0
    assert cfg(integrator="etdrk2", dt=32.0).dt_ == 32.0
    assert cfg(integrator="etd1", d=0.05, dt=8.0).dt_ == 8.0   # 59x the explicit bound
    with pytest.raises(ConfigError) as ei:
        cfg(integrator="etdrk3")
    assert ei.value.key == "integrator"
    assert '"etd1"' in str(ei.value) and '"etdrk2"' in str(ei.value)
    cfg(integrator="etdrk2", subdomain_bc="noflux", L=64, Lx=32, L_sub=32,
        centers=[(16.0, 32.0)])
    cfg(integrator="etdrk2", advection="central4", dt=2.0)
