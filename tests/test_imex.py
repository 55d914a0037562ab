"""The stabilised semi-implicit integrator (integrator = "imex"): exact mass, first-order
agreement with explicit Euler as dt -> 0, stability far above the explicit bound, the flat
interface as a steady state, determinism, and the configurations it refuses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import cfg, fields, masses
from rustdrops import Config, Simulation
from rustdrops.errors import ConfigError


def test_mass_is_exact_isolated_and_dense() -> None:
    # isolated droplet in shear, 16x the explicit bound
    c = cfg(L=64, d=0.05, dt=2.0, Pe=40.0, centers=[(32.0, 24.0)], integrator="imex")
    assert c.dt_ > 10 * c.derived["dt_bound"]
    sim = Simulation(c)
    m0 = masses(sim)
    sim.step(1000)
    assert np.abs(masses(sim) / m0 - 1).max() < 1e-12
    # dense packing (overlap term, boxes crossing the seam), above the explicit bound
    c = cfg(L=64, packing_fraction=0.6, d=0.5, dt=4.0, Pe=20.0, seed=3, integrator="imex")
    assert c.dt_ > c.derived["dt_bound"]
    sim = Simulation(c)
    m0 = masses(sim)
    sim.step(500)
    assert np.abs(masses(sim) / m0 - 1).max() < 1e-12


def test_first_order_agreement_with_euler() -> None:
    """Both schemes are first order, so their difference after a fixed time is O(dt): measured
    order of the difference between dt and dt/2 in [0.8, 1.2]."""
    base = dict(L=64, d=0.5, Pe=200.0, centers=[(32.0, 24.0), (45.0, 38.0)], dt=0.125)
    s0 = Simulation(cfg(**base))
    s0.relax(40)
    state = s0.state_bytes()
    diffs = []
    dts = [1.0, 0.5, 0.25, 0.125]
    for dt in dts:
        out = []
        for integ in ("euler", "imex"):
            s = Simulation(cfg(**{**base, "dt": dt, "integrator": integ}))
            s.load_fields(state)
            s.advance(40)
            out.append(fields(s))
        diffs.append(float(np.abs(out[0] - out[1]).max()))
    orders = [math.log2(diffs[i] / diffs[i + 1]) for i in range(len(dts) - 1)]
    assert diffs[-1] < 1e-2
    assert all(0.8 <= p <= 1.2 for p in orders), (diffs, orders)


def test_stable_far_above_explicit_bound() -> None:
    """d = 0.05 at dt = 2 (about 15x the explicit bound): a sharp disc relaxes to a droplet like
    explicit Euler's at the table dt, and it is carried by the flow without blow-up."""
    kw = dict(L=64, d=0.05, Pe=40.0, centers=[(32.0, 24.0)])
    e = Simulation(cfg(**kw))
    i = Simulation(cfg(**kw, dt=2.0, integrator="imex"))
    assert i.config.dt_ / i.derived()["dt_bound"] > 14
    for s in (e, i):
        s.relax(1000)
        s.advance(1000)
    fe, fi = fields(e)[0], fields(i)[0]
    assert np.isfinite(fi).all() and -0.1 < fi.min() and fi.max() < 2.1
    oe, oi = e.observe(), i.observe()
    (xe, ye), (xi, yi) = ((o["x"][0].as_py(), o["y"][0].as_py()) for o in (oe, oi))
    assert xe - 32.0 > 2.0                                  # the flow carried it a few sites
    assert abs((xi - 32.0) / (xe - 32.0) - 1) < 0.1         # time error at 15x: a few %
    assert abs(yi - ye) < 0.05
    ae, ai = (fe > 1).sum(), (fi > 1).sum()
    assert abs(ai - ae) <= 0.02 * ae
    assert np.abs(fi - fe).max() < 0.1


def test_flat_tanh_interface_is_steady() -> None:
    """A flat tanh interface relaxes under imex at dt = 64 (56x the explicit bound) to the
    discrete steady state of the semi-discrete equation: it stays within the lattice error of
    the tanh, stops changing, and one explicit-Euler step from it changes nothing."""
    L, xi = 64, 2.0
    kw = dict(L=L, Lx=32, L_sub=64, xi=xi, d=0.5, Pe=0.0, centers=[(16.0, 32.0)])
    sim = Simulation(cfg(**kw, dt=64.0, integrator="imex"))
    y = np.arange(L) + 0.5
    exact = 1.0 - np.tanh((y - 32.0) / xi)
    sim.set_box_field(0, exact[:, None] * np.ones(sim.box_shape))
    sim.relax(400_000)   # 6250 steps; the slowest (bulk-exchange) mode decays over ~2e4
    f, _ = sim.box_field(0)
    assert np.ptp(f, axis=1).max() < 1e-10
    assert np.abs(f.mean(axis=1) - exact).max() < 0.02
    before = f.copy()
    sim.relax(6400)
    assert np.abs(sim.box_field(0)[0] - before).max() < 1e-10
    e = Simulation(cfg(**kw))
    e.load_fields(sim.state_bytes())
    e.step(1)
    assert np.abs(e.box_field(0)[0] - before).max() < 1e-12


def test_deterministic_across_threads() -> None:
    out = []
    for th in (1, 2):
        s = Simulation(cfg(L=64, packing_fraction=0.6, d=0.5, dt=4.0, Pe=20.0, seed=1,
                           integrator="imex", threads=th))
        s.relax(40)
        s.advance(40)
        out.append(s.state_bytes())
    assert out[0] == out[1]


def test_euler_is_still_the_default() -> None:
    assert Config().integrator == "euler"
    assert Config().engine_params()["integrator"] == "euler"
    # euler keeps the explicit bound; imex does not
    with pytest.raises(ConfigError) as ei:
        cfg(d=0.05, dt=1.0)
    assert ei.value.key == "dt"
    assert cfg(d=0.05, dt=1.0, integrator="imex").dt_ == 1.0


@pytest.mark.parametrize(
    ("kw", "key", "needle"),
    [
        (dict(integrator="rk4"), "integrator", "got 'rk4', allowed: \"euler\", \"imex\""),
        (dict(integrator="imex", dynamics="allen-cahn"), "integrator",
         '"imex" is implemented for dynamics = "cahn-hilliard" only'),
        (dict(integrator="imex", laplacian="9pt"), "laplacian", 'needs laplacian = "5pt"'),
        (dict(integrator="imex", subdomain_bc="noflux"), "subdomain_bc",
         'needs subdomain_bc = "periodic"'),
        (dict(integrator="imex", subdomain_bc="dirichlet", L_sub=40), "subdomain_bc",
         'needs subdomain_bc = "periodic"'),
        # the advective Courant limit stays
        (dict(integrator="imex", dt=4.0, Pe=5e4), "Pe", "exceeds the advective limit"),
    ],
)
def test_refused_configurations(kw: dict[str, object], key: str, needle: str) -> None:
    """Refused on the right key, with a message saying why (every message starts with its key,
    so the key alone is no check of the text)."""
    with pytest.raises(ConfigError) as ei:
        cfg(**kw)
    assert ei.value.key == key
    assert needle in str(ei.value), str(ei.value)


@pytest.mark.parametrize(
    "kw",
    [
        # noflux boxes spanning Lx have wrapped x edges: allowed
        dict(subdomain_bc="noflux", L=64, Lx=32, L_sub=32, centers=[(16.0, 32.0)]),
        dict(advection="central4", dt=2.0, L=64, packing_fraction=0.5),
    ],
)
def test_accepted_edge_cases(kw: dict[str, object]) -> None:
    """Accepted as given (no key silently changed) and they run: 20 imex steps keep every
    droplet's mass to round-off and the fields bounded."""
    c = cfg(integrator="imex", **kw)
    assert c.engine_params()["integrator"] == "imex"
    for k in ("subdomain_bc", "advection", "dt", "L_sub"):
        if k in kw:
            assert getattr(c, k + "_", getattr(c, k)) == kw[k], k
    sim = Simulation(c)
    m0 = masses(sim)
    sim.step(20)
    f = fields(sim)
    assert np.abs(masses(sim) / m0 - 1).max() < 1e-12
    assert np.isfinite(f).all() and -0.1 < f.min() and f.max() < 2.1


# ---------------------------------------------------------------- imex2 (second order)
def test_imex2_second_order_self_convergence() -> None:
    """imex2 on a lone sheared droplet: |phi_dt - phi_dt/2| falls at order 2 (measured 1.88,
    1.93 for dt = 1 -> 1/8); imex at first order on the same runs."""
    base = dict(L=64, d=0.5, Pe=200.0, centers=[(32.0, 24.0)])
    s0 = Simulation(cfg(**base, dt=0.125))
    s0.relax(40)
    state = s0.state_bytes()
    dts = [1.0, 0.5, 0.25, 0.125]
    for integ, lo, hi in (("imex2", 1.8, 2.2), ("imex", 0.8, 1.2)):
        out = []
        for dt in dts:
            s = Simulation(cfg(**base, dt=dt, integrator=integ))
            s.load_fields(state)
            s.advance(64)
            out.append(fields(s))
        e = [float(np.abs(out[i] - out[i + 1]).max()) for i in range(len(dts) - 1)]
        orders = [math.log2(e[i] / e[i + 1]) for i in range(len(e) - 1)]
        assert all(lo <= p <= hi for p in orders), (integ, e, orders)


def test_imex2_mass_and_stability() -> None:
    c = cfg(L=64, d=0.05, dt=2.0, Pe=40.0, centers=[(32.0, 24.0)], integrator="imex2")
    sim = Simulation(c)
    m0 = masses(sim)
    sim.relax(1000)
    sim.advance(1000)
    f = fields(sim)[0]
    assert np.abs(masses(sim) / m0 - 1).max() < 1e-12
    assert np.isfinite(f).all() and -0.1 < f.min() and f.max() < 2.1
    c = cfg(L=64, packing_fraction=0.6, d=0.5, dt=8.0, Pe=20.0, seed=3, integrator="imex2")
    sim = Simulation(c)
    m0 = masses(sim)
    sim.step(300)
    assert np.abs(masses(sim) / m0 - 1).max() < 1e-12
    with pytest.raises(ConfigError) as ei:
        cfg(integrator="imex2", dynamics="allen-cahn")
    assert ei.value.key == "integrator" and "imex2" in str(ei.value)
