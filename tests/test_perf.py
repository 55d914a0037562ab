"""Performance tooling: the bench and stability commands, and the step optimisations
(box-level skip of the overlap term, AVX2 dispatch) keeping results exact and deterministic."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import rustdrops
from rustdrops import Config
from rustdrops.bench import load_numpy_baseline, run_bench, stability_report
from rustdrops.cli import main


def test_bench_smoke_tiny_scene() -> None:
    rows = run_bench(sizes=(64,), threads=(1,), units=1.0, repeats=1, numpy=True,
                     warm_units=1.0)
    (r,) = rows
    assert r.L == 64 and r.droplets == 14 and r.box == 32
    assert r.engine_sups > 0 and r.ref_sups > 0 and r.fraction_of_ref > 0
    assert r.numpy_s_per_unit is not None and r.speedup_vs_numpy is not None
    assert r.dt_bound == pytest.approx(2 / (0.1 * 8 * (0.2 + 0.4 + 0.2 * 8)))


def test_bench_cli_writes_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b.json"
    rc = main(["bench", "--L", "64", "--threads", "1", "--units", "1", "--repeat", "1",
               "--no-numpy", "--json", str(out)])
    assert rc == 0
    rows = json.loads(out.read_text())
    assert rows[0]["L"] == 64 and rows[0]["numpy_s_per_unit"] is None
    assert "engine sup/s" in capsys.readouterr().out


def test_stability_command(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["stability", "--set", "d=0.1", "--set", "dt=0.25"]) == 0
    text = capsys.readouterr().out
    alpha, eps, M = 0.5, 0.05, 0.1
    kappa = alpha * 4 / 2
    ch5 = 2 / (M * 8 * (2 * alpha + 8 * eps + kappa * 8))
    assert f"{ch5:.5g}" in text
    rep = stability_report(rustdrops.Config(dynamics="allen-cahn"))
    a, k = 0.1, 0.2
    assert rep["dt_bound"] == pytest.approx(2 / (M * (2 * a + 8 * eps + k * 8)))
    assert rep["bounds"]["cahn-hilliard/9pt"] == pytest.approx(
        2 / (M * 16 / 3 * (2 * a + 8 * eps + k * 16 / 3)))


def test_numpy_baseline_matches_engine_one_step() -> None:
    """The NumPy baseline of the bench (benchmarks/numpy_baseline.py over tests/reference.py)
    is the same equations: one step from the same fields agrees with the engine away from the
    box edges (boxes are 32 wide, droplets relaxed for 2 units)."""
    baseline = load_numpy_baseline()
    assert baseline is not None  # the tests run from a source checkout
    cfg = rustdrops.Config(L=64, centers=[(20.0, 20.0), (34.0, 40.0)], t_relax=0, Pe=50.0)
    sim = rustdrops.Simulation(cfg)
    sim.relax(2)
    ref = baseline(np.stack([sim.field(i) for i in range(sim.n)]), cfg)
    sim.step(1)
    ref.step()
    for i in range(sim.n):
        f, (ox, oy) = sim.box_field(i)
        g = np.roll(ref.phi[i], -ox, axis=1)[oy:oy + 32, :32]
        inner = (slice(4, 28), slice(4, 28))
        assert np.max(np.abs(f[inner] - g[inner])) < 1e-12


def test_numpy_baseline_loop_is_the_reference_step() -> None:
    """The bench's per-droplet loop (Reference.step_per_droplet) gives the same bits as the
    vectorised Reference.step the engine tests use."""
    from reference import Reference, disc_fields

    phi = disc_fields([(20.0, 20.0), (34.0, 30.0), (50.0, 44.0)], 64, 64, 8.0)
    a = Reference(phi, d=0.5, Pe=50.0)
    b = Reference(phi, d=0.5, Pe=50.0)
    a.step(5)
    b.step_per_droplet(5)
    assert np.array_equal(a.phi, b.phi) and not np.array_equal(a.phi, phi)


def test_bench_without_a_source_checkout_leaves_the_numpy_columns_empty(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import rustdrops.bench as bench

    monkeypatch.setattr(bench, "NUMPY_BASELINE", Path("/nonexistent/numpy_baseline.py"))
    lines: list[str] = []
    (r,) = run_bench(sizes=(64,), threads=(1,), units=1.0, repeats=1, numpy=True,
                     warm_units=1.0, log=lines.append)
    assert r.numpy_s_per_unit is None and r.speedup_vs_numpy is None and r.engine_sups > 0
    assert "no NumPy baseline" in lines[0]


def _droplet0_after(cfg: rustdrops.Config, steps: int, zero_second: bool) -> np.ndarray:
    sim = rustdrops.Simulation(cfg)
    if zero_second:
        sim.set_box_field(1, np.zeros(sim.box_shape))
    sim.step(steps)
    return sim.box_field(0)[0]


def test_alone_skip_is_exact() -> None:
    """A box no other box meets skips the overlap term; a neighbour whose field is exactly zero
    contributes h - phi^2 = 0 exactly, so both paths must give the same bits."""
    far = rustdrops.Config(L=64, Lx=128, centers=[(20.0, 30.0), (90.0, 30.0)], frozen=[1],
                           t_relax=0, Pe=20.0)
    near = far.replace(centers=[(20.0, 30.0), (40.0, 30.0)])
    a = _droplet0_after(far, 40, zero_second=True)    # droplet 0 alone
    b = _droplet0_after(near, 40, zero_second=True)   # overlapped by an all-zero frozen box
    assert np.array_equal(a, b)
    c = _droplet0_after(near, 40, zero_second=False)  # a real neighbour changes it
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("kw", [
    dict(),
    dict(laplacian="9pt", advection="central4", dt=0.25),
    dict(dynamics="allen-cahn", area_constraint="lagrange"),
    dict(packing_fraction=0.1),   # dilute: most boxes alone
])
def test_same_bytes_one_and_two_threads(kw: dict) -> None:
    out = []
    for th in (1, 2):
        sim = rustdrops.Simulation(rustdrops.Config(L=64, t_relax=0, threads=th, Pe=20.0, **kw))
        sim.relax(3)
        sim.advance(5)
        out.append(sim.state_bytes())
    assert out[0] == out[1]


def test_load_fields_restarts_under_other_numerics() -> None:
    cfg = rustdrops.Config(L=64, t_relax=0)
    a = rustdrops.Simulation(cfg)
    a.relax(2)
    b = rustdrops.Simulation(cfg.replace(dt=0.25, laplacian="9pt"))
    b.load_fields(a.state_bytes())
    assert b.t == 0.0
    for i in range(a.n):
        assert np.array_equal(a.box_field(i)[0], b.box_field(i)[0])
    with pytest.raises(rustdrops.errors.CheckpointError):
        b.load_state(a.state_bytes())


# ---------------------------------------------------------------- subdomain size from deformation
def test_auto_l_sub_grows_with_pe_d_and_keeps_the_default_scene() -> None:
    from rustdrops.config import auto_l_sub

    assert Config().L_sub_ == 32  # default scene, Pe*d = 1
    assert Config(d=0.1, Pe=128.0).L_sub_ == 36  # Pe*d = 12.8: a 32 box let a droplet escape
    grid = [0.0, 0.1, 0.4, 1.0, 1.6, 3.0, 4.0, 6.4, 10.0, 12.8, 25.6, 100.0]
    sizes = [auto_l_sub(8.0, 2.0, p) for p in grid]
    assert sizes == sorted(sizes) and all(s % 2 == 0 for s in sizes)
    for R, xi in [(4.0, 1.0), (8.0, 4.0), (16.0, 2.0)]:
        for p in grid:
            assert auto_l_sub(R, xi, p) >= 2 * R + 8 * xi
    assert Config(d=0.1, Pe=128.0, L_sub=32).L_sub_ == 32  # an explicit value wins


def test_auto_l_sub_covers_the_measured_deformation() -> None:
    """Every run of benchmarks/deformation.py: the auto box holds the measured largest
    half-width of the phi >= phi0/4 region plus the recentring offset (2 sites) and one site to
    the box edge."""
    import csv

    from rustdrops.config import auto_l_sub

    res = Path(__file__).resolve().parent.parent / "benchmarks" / "results"
    rows = []
    for name in ("deformation.csv", "deformation_long.csv"):
        with open(res / name) as fh:
            rows += list(csv.DictReader(fh))
    assert len(rows) >= 16
    for r in rows:
        ped, ext = float(r["Ped"]), float(r["sheared_max"])
        assert auto_l_sub(8.0, 2.0, ped) / 2 >= ext + 3.0, r
