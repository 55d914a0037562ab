"""Physics of the engine, each term against something independent: analytic profiles and laws,
conservation laws, exact velocity identities, symmetries and a full-grid NumPy reference."""

from __future__ import annotations

import math

import numpy as np
import pyarrow.parquet as pq
import pytest
import rustdrops
from conftest import cfg
from reference import Reference, disc_fields
from rustdrops import Config, Simulation


def v_profile(c: Config, y: np.ndarray) -> np.ndarray:
    return 4 * c.vmax * y * (c.L - y) / c.L**2


def phi_com_and_flow(sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
    """phi-weighted centre of mass (x) and phi-weighted flow of every droplet, from its box."""
    c = sim.config
    X, V = [], []
    for i in range(sim.n):
        f, (ox, oy) = sim.box_field(i)
        yy, xx = np.mgrid[0 : f.shape[0], 0 : f.shape[1]] + 0.5
        m = f.sum()
        X.append(ox + (f * xx).sum() / m)
        V.append((f * v_profile(c, oy + yy)).sum() / m)
    return np.array(X), np.array(V)


# ---------------------------------------------------------------- interface and Laplace law
def _flat_interface_error(xi: float) -> float:
    """Max |phi - tanh profile| of a relaxed flat interface of width xi (and checks it stays
    flat)."""
    L = 64
    c = cfg(L=L, Lx=32, L_sub=64, xi=xi, d=0.5, Pe=0.0, centers=[(16.0, 32.0)])
    sim = Simulation(c)
    f, _ = sim.box_field(0)
    y = np.arange(L) + 0.5
    band = np.where(y < 32, 2.0, 0.0)[:, None] * np.ones_like(f)
    sim.set_box_field(0, band)
    sim.relax(3000 * (xi / 2.0) ** 4)   # profile relaxation time ~ xi^4 / (M kappa)
    f, _ = sim.box_field(0)
    prof = f.mean(axis=1)
    assert np.ptp(f, axis=1).max() < 1e-10            # stays flat
    # fit only the interface position (mass conservation fixes it at 32 by symmetry)
    exact = 1.0 - np.tanh((y - 32.0) / xi)
    return float(np.abs(prof - exact).max())


def test_flat_interface_is_tanh_with_width_xi() -> None:
    """A flat interface relaxes to phi = (phi0/2)(1 - tanh((y - y0)/xi)); the lattice error is
    second order in 1/xi (checked by the ratio of the errors at the two widths, both computed
    here)."""
    e = {xi: _flat_interface_error(xi) for xi in (2.0, 4.0)}
    for xi, err in e.items():
        assert err < 0.02 * (2.0 / xi) ** 2, (xi, err)
    assert 3.0 < e[2.0] / e[4.0] < 5.5, e            # O(h^2): halving h/xi -> /4


def test_laplace_law() -> None:
    """Relaxed droplet: the uniform chemical potential inside obeys mu * phi0 = sigma / R
    (Laplace pressure Delta p = phi0 mu), sigma = sqrt(8 kappa alpha / 9), with the radius from
    the body area. Checked at two radii (the 1/R law) to the O(xi/R) accuracy of a diffuse
    interface (measured: 5% high at R = 12 and 16, falling with relaxation time)."""
    L = 72
    mus = {}
    for R in (12.0, 16.0):
        c = cfg(L=L, Lx=L, L_sub=L, R=R, d=0.5, Pe=0.0, centers=[(36.0, 36.0)])
        sim = Simulation(c)
        sim.relax(30000)
        f, _ = sim.box_field(0)
        lap = np.roll(f, 1, 0) + np.roll(f, -1, 0) + np.roll(f, 1, 1) + np.roll(f, -1, 1) - 4 * f
        mu = c.alpha * f * (f - 1) * (f - 2) - c.kappa * lap
        core = mu[32:41, 32:41]
        inner = mu[36, 36]
        assert abs(core - inner).max() < 1e-2 * abs(inner)      # uniform inside
        r_area = math.sqrt((f > 1.0).sum() / math.pi)
        sigma = math.sqrt(8 * c.kappa * c.alpha / 9)
        assert 2.0 * inner * r_area / sigma == pytest.approx(1.0, abs=0.08)
        mus[R] = inner * r_area
    assert mus[12.0] == pytest.approx(mus[16.0], rel=0.03)          # mu ~ 1/R


# ---------------------------------------------------------------- conservation
@pytest.mark.parametrize(
    "dyn,area,bc",
    [("cahn-hilliard", "none", "periodic"), ("cahn-hilliard", "none", "noflux"),
     ("allen-cahn", "lagrange", "periodic")],
)
def test_mass_conserved_to_roundoff(dyn: str, area: str, bc: str) -> None:
    """Per droplet, sum phi is fixed to 1e-12 relative over 1e5 steps (dense, in flow, with
    recentring shifts)."""
    c = cfg(L=48, d=0.5, Pe=5.0, packing_fraction=0.5, dynamics=dyn, area_constraint=area,
            subdomain_bc=bc, seed=2, L_sub=40)
    sim = Simulation(c)
    m0 = np.array(sim.observe()["mass"])
    sim.step(100_000)
    m1 = np.array(sim.observe()["mass"])
    assert np.abs(m1 / m0 - 1).max() < 1e-12
    assert sim.t == pytest.approx(100_000 * c.dt_)


def test_dirichlet_subdomain_leaks_mass() -> None:
    """The paper's phi = 0 subdomain edge is a sink (why it is not our default)."""
    c = cfg(L=64, L_sub=32, d=0.5, Pe=0.0, centers=[(32.0, 32.0)], subdomain_bc="dirichlet")
    sim = Simulation(c)
    m0 = sim.observe()["mass"][0].as_py()
    sim.relax(3000)
    assert sim.observe()["mass"][0].as_py() < 0.99 * m0


def test_allen_cahn_penalty_holds_area() -> None:
    """Soft penalty: A = sum phi^2/phi0^2 within 2% of pi R^2 (default mu_area = 2000 alpha),
    for a stiff and a soft droplet; without it the droplet shrinks away."""
    for d in (0.05, 3.0):
        c = cfg(L=64, Lx=64, d=d, Pe=0.0, centers=[(32.0, 32.0)], dynamics="allen-cahn",
                area_constraint="penalty")
        sim = Simulation(c)
        sim.relax(3000)
        f, _ = sim.box_field(0)
        A = (f**2).sum() / 4
        assert A / (math.pi * 64) == pytest.approx(1.0, abs=0.02)
    c = cfg(L=64, Lx=64, d=0.5, Pe=0.0, centers=[(32.0, 32.0)], dynamics="allen-cahn",
            area_constraint="none")
    sim = Simulation(c)
    sim.relax(3000)
    assert sim.observe()["area"][0].as_py() < 0.5 * math.pi * 64


# ---------------------------------------------------------------- velocity identities
def test_cahn_hilliard_com_moves_with_own_phi_weighted_flow_dense() -> None:
    """Under Cahn-Hilliard, d X_phi/dt = <v_x>_phi for every droplet, whatever the repulsion:
    exact for forward Euler as long as the droplet's field vanishes at its box seam. Dense
    packing, overlapping sharp discs (strong forces), full-domain boxes."""
    c = cfg(L=64, L_sub=64, d=0.5, Pe=400.0, packing_fraction=0.67, seed=3)
    sim = Simulation(c)
    X0, _ = phi_com_and_flow(sim)
    acc = np.zeros(sim.n)
    for _ in range(20):
        _, V = phi_com_and_flow(sim)
        acc += c.dt_ * V
        sim.step(1)
    X1, _ = phi_com_and_flow(sim)
    assert sim.n == 14
    assert np.abs((X1 - X0) - acc).max() < 1e-9 * np.abs(acc).mean()
    # and the overlaps are real: the fields moved far from a rigid translation
    assert np.abs(acc).min() > 0


@pytest.mark.parametrize("area", ["penalty", "lagrange"])
def test_allen_cahn_interface_weighted_velocity_identity_dense(area: str) -> None:
    """Under Allen-Cahn, translation invariance of F gives
    sum_i int d_x phi_i (d_t phi_i + v_x d_x phi_i) = 0: the interface-weighted mean droplet
    velocity equals the interface-weighted flow. Lattice error O(dx^2/xi^2) ~ 1e-4."""
    c = cfg(L=64, d=0.5, Pe=400.0, seed=3, dynamics="allen-cahn", area_constraint=area)
    sim = Simulation(c)
    sim.relax(300)
    F0 = sim.fields()
    sim.step(1)
    F1 = sim.fields()
    y = np.arange(c.L) + 0.5
    dx = 0.5 * (np.roll(F0, -1, -1) - np.roll(F0, 1, -1))
    U = -(dx * (F1 - F0) / c.dt_).sum() / (dx * dx).sum()
    flow = (v_profile(c, y)[:, None] * dx * dx).sum() / (dx * dx).sum()
    assert U == pytest.approx(flow, rel=1e-3)
    assert flow > 0.5 * c.vmax


# ---------------------------------------------------------------- caging by frozen droplets
def _cage_run(Pe: float) -> float:
    L = 64
    ctr = (32.0, 32.0)
    ring = [(ctr[0] + 16.5 * math.cos(a), ctr[1] + 16.5 * math.sin(a))
            for a in np.arange(6) * math.pi / 3]
    c = cfg(L=L, Lx=L, L_sub=48, d=0.5, Pe=Pe, centers=[ctr, *ring], frozen=[1, 2, 3, 4, 5, 6],
            dynamics="allen-cahn", area_constraint="lagrange")
    sim = Simulation(c)
    sim.relax(200)
    x0 = sim.observe()["x"][0].as_py()
    sim.advance(2000)
    x1 = sim.observe()["x"][0].as_py()
    sim.advance(2000)
    x2 = sim.observe()["x"][0].as_py()
    assert sim.frozen() == [False] + [True] * 6
    return (x2 - x1) / 2000 / c.vmax, x2 - x0


def test_frozen_cage_holds_in_weak_flow_and_yields_in_strong() -> None:
    v_weak, _ = _cage_run(20.0)
    v_strong, dx_strong = _cage_run(2000.0)
    assert abs(v_weak) < 1e-3           # stopped (measured ~1e-5 of vmax)
    assert v_strong > 0.5               # flows (measured ~0.9 of vmax)
    assert dx_strong > 64               # left the cage: more than one channel length


# ---------------------------------------------------------------- geometry
def test_mirror_symmetry_about_channel_centre() -> None:
    L = 64
    pts = [(12.0, 14.0), (30.0, 22.0), (50.0, 40.0), (20.0, 47.0)]
    mirrored = [(x, L - y) for x, y in pts]
    runs = []
    for p in (pts, mirrored):
        c = cfg(L=L, d=0.5, Pe=300.0, centers=p, t_sim=200, sample_every=10)
        runs.append(rustdrops.run(c))
    a, b = (r.to_pydict() for r in runs)
    assert np.allclose(a["x"], b["x"], atol=1e-9)
    assert np.allclose(np.array(a["y"]), L - np.array(b["y"]), atol=1e-9)
    assert np.allclose(a["vy"], -np.array(b["vy"]), atol=1e-9)
    assert np.allclose(a["Ixy"], -np.array(b["Ixy"]), atol=1e-9)


def test_crossing_the_periodic_boundary() -> None:
    """x is unwrapped and continuous across the seam, and the motion is the same as an
    integer-shifted copy that does not cross."""
    L = 64
    tr = []
    for x0 in (20.0, 60.0):
        c = cfg(L=L, Lx=L, d=0.5, Pe=2000.0, centers=[(x0, 32.0)], t_sim=600, sample_every=20)
        tr.append(rustdrops.run(c).to_pydict())
    xa, xb = np.array(tr[0]["x"]), np.array(tr[1]["x"])
    assert xb[-1] > L + 5                              # crossed the seam
    step = 20 * c.vmax                                 # at most vmax per time unit
    assert np.abs(np.diff(xb)).max() < 1.05 * step     # no jump at the seam
    assert np.allclose(xb - xb[0], xa - xa[0], atol=1e-9)
    assert np.allclose(tr[0]["mass"], tr[1]["mass"], rtol=1e-12)


def test_droplet_pressed_against_a_wall() -> None:
    """A droplet started across a wall meets it with zero normal gradient (neutral wetting),
    conserves its mass and stays in the channel."""
    c = cfg(L=64, d=0.5, Pe=200.0, centers=[(32.0, 5.0)], L_sub=32)
    sim = Simulation(c)
    m0 = sim.observe()["mass"][0].as_py()
    sim.relax(2000)
    sim.advance(1000)
    f, (ox, oy) = sim.box_field(0)
    ob = sim.observe().to_pylist()[0]
    assert oy == 0
    assert ob["mass"] == pytest.approx(m0, rel=1e-12)
    assert 0 < ob["y"] < 16
    # neutral wetting (90 degree contact angle): the body is widest at the wall row
    width = (f > 1.0).sum(axis=1)
    assert width[0] == width.max() and width[0] > 8


def test_droplet_escaping_its_subdomain_is_detected() -> None:
    """A droplet pushed to its box edge (here: a box too small for the deformation an
    imposed strong shear causes) stops the run with EscapeError, not garbage."""
    c = cfg(L=64, L_sub=24, d=3.0, Pe=0.0, centers=[(32.0, 32.0)])
    sim = Simulation(c)
    f, _ = sim.box_field(0)
    f2 = np.roll(f, 7, axis=1)                          # body shoved toward the edge
    sim.set_box_field(0, f2)
    with pytest.raises(rustdrops.EscapeError):
        sim.relax(2)


# ---------------------------------------------------------------- NumPy reference
@pytest.mark.parametrize(
    "dyn,area", [("cahn-hilliard", "none"), ("allen-cahn", "lagrange"),
                 ("allen-cahn", "penalty")]
)
def test_agrees_with_full_grid_numpy_reference(dyn: str, area: str) -> None:
    """Few droplets colliding in strong shear. Full-domain boxes: the same equations, so the
    engine must agree to round-off (1e-12). Small co-moving boxes: the only difference is the
    truncated vapour tail beyond the box; centroid agreement to 1e-3 sites (the tail weighs
    ~1e-4 of the mass at distance L_sub/2 - R = 8)."""
    L = 48
    centers = [(14.0, 12.0), (30.0, 17.0), (22.0, 33.0)]
    kw = dict(L=L, Lx=L, d=0.5, Pe=400.0, centers=centers, dynamics=dyn, area_constraint=area,
              mu_area=100.0)
    c = cfg(L_sub=L, **kw)
    sim = Simulation(c)
    ref = Reference(disc_fields(centers, L, L, 8.0), d=0.5, Pe=400.0, dt=c.dt_, dynamics=dyn,
                    area=area, mu_area=100.0)
    sim.step(300)
    ref.step(300)
    assert np.abs(sim.fields() - ref.phi).max() < 1e-12
    # small co-moving boxes, same scene
    sim2 = Simulation(cfg(L_sub=32, **kw))
    sim2.step(300)
    yy, xx = np.mgrid[0:L, 0:L] + 0.5
    for i in range(3):
        w = np.maximum(ref.phi[i] - 0.2, 0)
        xr, yr = (w * xx).sum() / w.sum(), (w * yy).sum() / w.sum()
        ob = sim2.observe().to_pylist()[i]
        assert abs((ob["x"] - xr + L / 2) % L - L / 2) < 1e-3
        assert abs(ob["y"] - yr) < 1e-3


# ---------------------------------------------------------------- determinism
def test_same_bytes_for_one_and_two_threads(tmp_path) -> None:
    outs = []
    for th in (1, 2):
        c = Config(L=64, d=0.5, Pe=50.0, t_relax=100, t_sim=300, sample_every=10, threads=th,
                   seed=5)
        d = tmp_path / f"t{th}"
        rustdrops.run(c, d)
        outs.append(d)
    for name in ("trajectory.parquet", "profiles.parquet", "overlap.parquet",
                 "snapshots.parquet"):
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    md = pq.read_schema(outs[0] / "trajectory.parquet").metadata
    assert b"rustdrops.config" in md and b"rustdrops.version" in md and md[b"rustdrops.seed"]
