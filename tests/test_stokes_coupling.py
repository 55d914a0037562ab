"""flow = "stokes": the engine coupled to the Stokes solver (crates/rustdrops-core/src/flow.rs,
`Stokes`). The Rust tests (crates/rustdrops-core/tests/engine.rs) check exact masses, the same
bytes on 1 and 2 threads and the 1/eta convergence to the imposed flow; these check the Python
surface and the flow against an independent solve of the same forces."""

from __future__ import annotations

import numpy as np
import pytest
import rustdrops
import rustdrops.flow
from conftest import whole_and_resumed
from rustdrops.errors import ConfigError


def _sim(**kw: object) -> rustdrops.Simulation:
    base: dict[str, object] = dict(L=48, packing_fraction=0.4, t_relax=20, Pe=10.0,
                                   flow="stokes", eta=50.0)
    base.update(kw)
    s = rustdrops.Simulation(rustdrops.Config(**base))  # type: ignore[arg-type]
    s.relax()
    return s


def test_flow_keys_are_validated_in_one_line() -> None:
    for key, bad in (("flow", "lbm"), ("eta", -1.0), ("friction", -0.5), ("flow_every", 0)):
        with pytest.raises(ConfigError) as e:
            rustdrops.Config(**{key: bad})
        assert e.value.key == key and "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="central4"):
        rustdrops.Simulation(rustdrops.Config(flow="stokes", advection="central4", dt=0.25))


def test_stokes_velocity_is_divergence_free_and_driven_at_the_set_centreline_speed() -> None:
    s = _sim()
    s.advance(5)
    ux, uy = s.velocity()
    L, Lx = ux.shape
    assert uy.shape == (L + 1, Lx)
    div = np.roll(ux, -1, axis=1) - ux + uy[1:] - uy[:-1]
    assert np.abs(div).max() < 1e-12
    assert np.all(uy[0] == 0) and np.all(uy[-1] == 0)
    psi = s.stream_function()
    assert np.allclose(np.diff(psi, axis=0), ux, atol=1e-13)
    # with the droplets' forces the mean profile differs from, but stays near, the empty channel
    d = s.derived()
    y = np.arange(L) + 0.5
    empty = 4 * d["vmax"] * y * (L - y) / L**2
    prof = ux.mean(axis=1)
    assert np.abs(prof - empty).max() > 1e-6 * d["vmax"]
    assert np.abs(prof - empty).max() < 0.5 * d["vmax"]
    assert d["Ca"] == pytest.approx(50.0 * 4 * d["vmax"] / L * 8.0 / d["sigma"])


def _numpy_forces(s: rustdrops.Simulation) -> tuple[np.ndarray, np.ndarray]:
    """f = -sum over the mobile droplets of phi_i grad mu_i at the sites, each droplet's net
    x-force set to its overlap's pairwise form -eps sum phi_i^2 d_x (h - phi_i^2), the mean not
    removed: the engine's force, in NumPy."""
    cfg = s.config
    phi = s.fields()                       # (N, L, Lx), the state the next solve sees
    h = (phi**2).sum(axis=0)
    fx = np.zeros_like(h)
    fy = np.zeros_like(h)
    for p, frozen in zip(phi, s.frozen(), strict=True):
        if frozen:  # an obstacle: its own force is the obstacle's
            continue
        # mu of each droplet on the global grid (periodic x, mirrored walls)
        pad = np.pad(p, ((1, 1), (0, 0)), mode="edge")
        lap = pad[:-2] + pad[2:] + np.roll(p, 1, 1) + np.roll(p, -1, 1) - 4 * p
        mu = (cfg.alpha * p * (p * p - 3 * p + 2) - cfg.kappa * lap
              + 2 * cfg.eps * p * (h - p * p))
        mpad = np.pad(mu, ((1, 1), (0, 0)), mode="edge")
        f_i = -p * 0.5 * (np.roll(mu, -1, 1) - np.roll(mu, 1, 1))
        fy -= p * 0.5 * (mpad[2:] - mpad[:-2])
        # its net x-force is set, in proportion to its field, to the overlap's in the form whose
        # pairs cancel exactly (its own terms' is zero in the continuum: a lattice error)
        g = h - p * p
        target = -cfg.eps * (p * p * 0.5 * (np.roll(g, -1, 1) - np.roll(g, 1, 1))).sum()
        fx += f_i - (f_i.sum() - target) * p / p.sum()
    return fx, fy


def test_engine_flow_equals_an_independent_solve_of_its_forces() -> None:
    """The engine's flow of the state now is the solver's answer for f = -sum phi grad mu
    computed here in NumPy from the same state (each droplet's net x-force set to its overlap's
    pairwise form, the domain mean removed), averaged to the faces."""
    s = _sim(Pe=4.0)
    cfg = s.config
    fx, fy = _numpy_forces(s)
    fx -= fx.mean()
    fy -= fy.mean()
    ux, uy = s.velocity()
    G = s.derived()["G"]
    rx, ry, _ = rustdrops.flow.solve(*rustdrops.flow.sites_to_faces(fx, fy), eta=cfg.eta, G=G)
    scale = np.abs(rx).max()
    # the subdomain fields differ from the global ones only where a box edge cuts vapour
    assert np.abs(ux - rx).max() < 1e-5 * scale   # measured 8e-7
    assert np.abs(uy - ry).max() < 1e-5 * scale


def _pair_force_x(phi: np.ndarray, i: int, eps: float) -> float:
    """Droplet i's overlap x-force on the global grid, -eps sum phi_i^2 d_x (h - phi_i^2)."""
    g = (phi**2).sum(axis=0) - phi[i] ** 2
    return float(-eps * (phi[i] ** 2 * 0.5 * (np.roll(g, -1, 1) - np.roll(g, 1, 1))).sum())


def test_a_packing_of_mobile_droplets_exerts_no_net_x_force_on_the_fluid() -> None:
    """Newton's third law on the lattice: the droplets' overlap forces cancel pair by pair, so a
    dense packing with every droplet mobile pushes the fluid with no net x-force (the walls are
    flat in x). The site force -phi grad mu alone does not: summed over the same droplets here
    it leaves a net F_x of order the pair forces' lattice error."""
    s = _sim(L=64, packing_fraction=0.85, t_relax=200, Pe=0.0, mean_force="keep")
    phi = s.fields()
    cfg = s.config
    naive = 0.0
    for p in phi:
        mu_ov = 2 * cfg.eps * p * ((phi**2).sum(axis=0) - p * p)
        naive -= (p * 0.5 * (np.roll(mu_ov, -1, 1) - np.roll(mu_ov, 1, 1))).sum()
    scale = sum(abs(_pair_force_x(phi, i, cfg.eps)) for i in range(len(phi)))
    fx, _ = s.net_force()
    assert abs(fx) < 1e-12 * scale, (fx, scale)
    assert abs(naive) > 1e-4 * scale, (naive, scale)   # the form the engine used before


def test_the_push_on_a_frozen_droplet_is_its_pair_force() -> None:
    """A droplet pressed on a frozen one: the fluid takes the frozen droplet's reaction, minus
    its pair force, to rounding (and a lone mobile droplet far away adds nothing)."""
    s = _sim(L=64, centers=[[30.0, 32.0], [43.3, 33.1], [20.0, 10.0]],
             frozen=[0], t_relax=50, Pe=0.0)
    phi = s.fields()
    fx, _ = s.net_force()
    push = -_pair_force_x(phi, 0, s.config.eps)
    assert abs(push) > 1.0
    assert fx == pytest.approx(push, rel=1e-12)


@pytest.mark.parametrize("flow_every", [1, 3])
def test_stokes_run_resumes_to_the_same_bytes(tmp_path, flow_every: int) -> None:  # type: ignore[no-untyped-def]
    import pyarrow.parquet as pq

    # flow_every = 3 does not divide the 8 steps of a sample: checkpoints fall between solves
    cfg = rustdrops.Config(L=48, packing_fraction=0.4, t_relax=20, t_sim=40, sample_every=4,
                           Pe=10.0, flow="stokes", eta=50.0, checkpoint_every=8, flush_every=2,
                           flow_every=flow_every)
    assert round(cfg.sample_every / cfg.dt_) == 8
    whole, part = whole_and_resumed(cfg, tmp_path)
    for k in ("trajectory", "profiles"):
        a = pq.read_table(whole / f"{k}.parquet")
        b = pq.read_table(part / f"{k}.parquet")
        assert a.equals(b), k


def test_analyze_reports_the_flow_rate_and_wall_stress(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import pyarrow.parquet as pq
    from rustdrops.observables import analyze

    base = dict(L=48, packing_fraction=0.5, t_relax=50, t_sim=200, sample_every=10, Pe=20.0)
    # the imposed flow is the empty channel: Q/Q0 = 1 and the wall stress is G L / 2 exactly
    rustdrops.run(rustdrops.Config(**base), tmp_path / "imp")  # type: ignore[arg-type]
    r = analyze(tmp_path / "imp")
    assert r["Q_rel"] == pytest.approx(1.0, abs=1e-12)
    assert r["wall_stress"] == pytest.approx(r["wall_stress_empty"], rel=1e-9)
    # the Stokes flow with droplets: a flow rate below the empty channel's, finite stress
    rustdrops.run(rustdrops.Config(**base, flow="stokes", eta=50.0),  # type: ignore[arg-type]
                  tmp_path / "sto")
    r = analyze(tmp_path / "sto")
    assert 0.2 < r["Q_rel"] < 1.05 and np.isfinite(r["wall_stress"])
    prof = pq.read_table(tmp_path / "sto" / "momentum_profile.parquet").to_pydict()
    assert "u_fluid" in prof and len(prof["u_fluid"]) == 48
    meta = pq.read_metadata(tmp_path / "sto" / "trajectory.parquet").metadata
    assert float(meta[b"rustdrops.Ca"]) > 0


def test_a_too_fast_solved_flow_stops_with_a_clear_error(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from rustdrops.errors import BlowupError

    # eta tiny: the droplets' own capillary forces drive a flow past the advective limit
    cfg = rustdrops.Config(L=48, packing_fraction=0.4, t_relax=0, t_sim=200, sample_every=10,
                           Pe=1.0, flow="stokes", eta=1e-6)
    with pytest.raises(BlowupError, match=r"fluid speed max\|u\|.*exceeds the advective limit"):
        rustdrops.run(cfg, tmp_path / "fast")
    # the run keeps what it computed and says why it stopped
    assert "fluid speed" in (tmp_path / "fast" / "error.txt").read_text()


def test_a_relaxed_droplet_at_rest_drives_only_a_small_spurious_flow() -> None:
    """Issue 11 item 7: max|u| of a relaxed droplet at rest against sigma / eta, and its
    centroid over 1e5 time units (benchmarks/stokes_checks.py: 2.0e-4 sigma/eta after the
    relaxation, decaying to ~1e-12; it moves < 1e-14 sites)."""
    cfg = rustdrops.Config(L=48, centers=[(24.0, 24.0)], Pe=0.0, flow="stokes", t_relax=2000)
    s = rustdrops.Simulation(cfg)
    s.relax()
    sigma_over_eta = s.derived()["sigma"] / cfg.eta

    def umax() -> float:
        ux, uy = s.velocity()
        return float(max(np.abs(ux).max(), np.abs(uy).max()))

    u0 = umax()
    assert 0 < u0 < 1e-3 * sigma_over_eta
    x0 = s.observe().to_pylist()[0]
    s.advance(1e5)
    x1 = s.observe().to_pylist()[0]
    assert umax() < 1e-2 * u0
    assert abs(x1["x"] - x0["x"]) < 1e-10 and abs(x1["y"] - x0["y"]) < 1e-10


@pytest.mark.parametrize("mean_force", ["auto", "keep", "remove"])
def test_frozen_droplets_take_the_push_of_the_mobile_ones(mean_force: str) -> None:
    """A droplet pressed on a frozen one pushes the fluid with a net x-force (the obstacle's
    reaction; zero without obstacles in the continuum). `Simulation.net_force` is the NumPy
    sum of the force; the engine's flow is the solve of that force with the frozen body's
    Brinkman obstacle, the mean kept under "auto" (frozen droplets present) and "keep", removed
    under "remove"; and in the kept solve the fluid passes the push on to the obstacle and the
    walls (their drag adds up to it), while removal turns it into a uniform counter-force."""
    s = _sim(L=48, Lx=96, Pe=0.0, t_relax=30, eta=50.0, flow_every=1, mean_force=mean_force,
             centers=[(40.0, 24.0), (53.0, 22.0)], frozen=[1])
    cfg = s.config
    fx, fy = _numpy_forces(s)
    net = s.net_force()
    assert net is not None
    scale = np.abs(fx).sum()
    assert abs(fx.sum()) > 1e-3 * scale                   # the push is there
    assert net[0] == pytest.approx(fx.sum(), rel=1e-6)    # and is what the engine reports
    kept = mean_force != "remove"
    if not kept:
        fx -= fx.mean()
        fy -= fy.mean()
    phi0 = 2.0
    chi = 100.0 * cfg.eta * np.maximum(s.field(1) - 0.1 * phi0, 0.0) / phi0
    ux, uy = s.velocity()
    rx, ry, _ = rustdrops.flow.solve(*rustdrops.flow.sites_to_faces(fx, fy), eta=cfg.eta,
                                     obstacle=chi)
    assert np.abs(ux - rx).max() < 1e-5 * np.abs(rx).max()
    assert np.abs(uy - ry).max() < 1e-5 * np.abs(rx).max()
    # momentum: what the fluid puts on the obstacle (chi u at the sites) and on the walls
    # (eta u / (1/2) on the rows beside them) is the net force it was given
    us = 0.5 * (ux + np.roll(ux, -1, axis=1))
    drag = float((chi * us).sum()) + 2.0 * cfg.eta * float(ux[0].sum() + ux[-1].sum())
    given = fx.sum()
    assert drag == pytest.approx(given, abs=0.05 * abs(net[0]))
    with pytest.raises(ConfigError, match="mean_force"):
        rustdrops.Config(mean_force="sometimes")


def test_the_interface_clock_maps_one_deformability_onto_another() -> None:
    """With eta fixed, F / alpha depends on d = eps / alpha only through the overlap's weight,
    the velocity unit M eps / L makes the drive's speed over M alpha equal Pe d / L, and the
    droplets' flow is alpha / eta times a d-free solve: so without an overlap (one mobile
    droplet, a frozen one out of its reach) the run at (d, Pe) for t is the run at (2d, Pe / 2)
    for 2t with dt doubled, step for step (docs/yielding.md, section 8.8: the clock on which
    stages 14 and 15 compare d). Halving the drive alone breaks it."""
    def run(d: float, Pe: float, dt: float, t: float,
            second: tuple[float, float] = (72.0, 9.0)) -> rustdrops.Simulation:
        s = rustdrops.Simulation(rustdrops.Config(
            L=48, Lx=96, centers=[(20.0, 22.0), second], frozen=[1], d=d, Pe=Pe, dt=dt,
            flow="stokes", t_relax=0, dynamics="cahn-hilliard"))
        s.advance(t)
        return s

    a, b = run(0.5, 10.0, 0.5, 2000.0), run(1.0, 5.0, 1.0, 4000.0)
    assert a.step_count == b.step_count == 4000
    pa_, pb = a.field(0), b.field(0)
    moved = np.abs(pa_ - run(0.5, 10.0, 0.5, 0.0).field(0)).max()
    assert moved > 0.1                                       # the droplet has moved and deformed
    assert np.abs(pa_ - pb).max() < 1e-9 * moved
    ra, rb = a.observe().to_pylist()[0], b.observe().to_pylist()[0]
    assert ra["x"] == pytest.approx(rb["x"], abs=1e-9)
    assert ra["y"] == pytest.approx(rb["y"], abs=1e-9)
    (uxa, _), (uxb, _) = a.velocity(), b.velocity()
    assert np.abs(uxa - 2.0 * uxb).max() < 1e-9 * np.abs(uxa).max()  # u / alpha is the same
    c = run(1.0, 10.0, 1.0, 4000.0)                          # the same drive in lattice units
    assert np.abs(pa_ - c.field(0)).max() > 1e-3 * moved
    # a frozen droplet within reach: the overlap's weight d is what is left of d
    touch = (34.0, 22.0)
    e, f = run(0.5, 10.0, 0.5, 2000.0, touch), run(1.0, 5.0, 1.0, 4000.0, touch)
    assert np.abs(e.field(0) - f.field(0)).max() > 1e-3 * moved
