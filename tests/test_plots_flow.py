"""The flow in the pictures (issue 11, outputs): the velocity-profile panel of ``rustdrops plot``
(fluid and droplets against the empty channel), the streamfunction ``psi`` that snapshots of a
``flow = "stokes"`` run store, the analytic streamfunction of the imposed flow, and the
``--flow`` overlay of ``rustdrops snapshot`` / ``movie`` (python/rustdrops/plots.py,
observers.py, cli_analysis.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import rustdrops
from conftest import whole_and_resumed
from rustdrops.cli import main
from rustdrops.errors import ConfigError
from rustdrops.observers import Sample
from rustdrops.plots import (
    PANEL_PX,
    _figure,
    draw_velocity_profiles,
    droplet_velocity_profile,
    imposed_stream_function,
    plot_run,
    site_velocity,
    snapshot,
    snapshot_size,
)
from rustdrops.simulation import Simulation

# a small scene that runs in a fraction of a second (5 droplets, L = 48)
BASE: dict[str, object] = dict(L=48, packing_fraction=0.4, t_relax=20, t_sim=40,
                               sample_every=4, snapshot_every=8, Pe=10.0, flush_every=2)


def _cfg(**kw: object) -> rustdrops.Config:
    return rustdrops.Config(**{**BASE, **kw})  # type: ignore[arg-type]


class PsiProbe:
    """The engine's streamfunction (float64) at every sample time, for comparison."""

    kind = "psi_probe"
    rows_per_sample = 1

    def before(self, sim: Simulation, index: int) -> list[pa.Table]:
        psi = sim.stream_function().ravel()
        return [pa.table({"t": [sim.t], "psi": pa.array([psi], type=pa.list_(pa.float64()))})]

    def wants_overlap(self, index: int) -> bool:
        return False

    def record(self, sample: Sample) -> list[pa.Table]:
        return []


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("flow_runs")
    out = {"stokes": root / "stokes", "imposed": root / "imposed"}
    rustdrops.run(_cfg(flow="stokes", eta=50.0), out["stokes"], observers=[PsiProbe()])
    rustdrops.run(_cfg(), out["imposed"])
    return out


def _rows(d: Path) -> pl.DataFrame:
    return pl.read_parquet(d / "snapshots.parquet")


# ----------------------------------------------------------------------------- profiles panel


@pytest.mark.parametrize("flow", ["stokes", "imposed"])
def test_velocity_profile_panel_is_written(runs: dict[str, Path], flow: str) -> None:
    d = runs[flow]
    files = plot_run(d)
    f = d / "plots" / "velocity_profiles.png"
    assert f in files
    img = mpimg.imread(f)
    assert img.shape[:2] == (PANEL_PX[1], PANEL_PX[0])
    assert img[..., :3].std() > 0.01  # not blank
    cfg = rustdrops.plots.load_config(d)
    mp = pl.read_parquet(d / "momentum_profile.parquet")
    fig = _figure(*PANEL_PX)
    ax = fig.add_subplot()
    draw_velocity_profiles(ax, mp, cfg)
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert len(labels) == 3 and labels[0].startswith("fluid") and labels[1].startswith("droplets")
    fluid = ax.get_lines()[0].get_ydata()[1:-1]
    np.testing.assert_allclose(fluid, mp["u_fluid_over_V"].to_numpy())
    y = np.arange(cfg.L) + 0.5
    poiseuille = cfg.Pe * 4 * y * (cfg.L - y) / cfg.L**2
    if flow == "imposed":    # the imposed fluid is the Poiseuille profile
        np.testing.assert_allclose(fluid, poiseuille, rtol=1e-12, atol=1e-12)
    else:                    # the droplets slow the solved flow down
        assert fluid.sum() < 0.999 * poiseuille.sum()


def test_droplet_profile_is_the_phi_weighted_droplet_velocity(runs: dict[str, Path]) -> None:
    """sum_y u_d(y) phi0 density(y) = <sum_i v_i,x phi0 mass_i> over the steady samples."""
    d = runs["imposed"]
    plot_run(d)
    cfg = rustdrops.plots.load_config(d)
    mp = pl.read_parquet(d / "momentum_profile.parquet")
    y, u = droplet_velocity_profile(mp, cfg)
    # rows without droplets (density < 1e-3 of its peak: here the top rows) are NaN
    den = mp["density"].to_numpy()
    assert y.shape == (cfg.L,) and np.array_equal(np.isfinite(u), den > 1e-3 * den.max())
    assert np.isfinite(u).sum() >= cfg.L - 4
    t_eq = pl.read_parquet(d / "observables.parquet")["t_eq"][0]
    tr = pl.read_parquet(d / "trajectory.parquet").filter(pl.col("t") >= t_eq)
    lhs = np.nansum(u * cfg.V * 2.0 * den)
    rhs = tr.group_by("t").agg((pl.col("vx") * pl.col("mass") * 2.0).sum())["vx"].mean()
    assert lhs == pytest.approx(rhs, rel=0.02)
    # a droplet moves as one: its rows all carry its own velocity, so where the bodies are
    # (positive weights; the thin vapour's phi can dip below 0) the profile is bounded by the
    # fastest and slowest droplets
    body = den > 0.1 * den.max()
    assert u[body].max() <= tr["vx"].max() / cfg.V + 1e-9
    assert u[body].min() >= tr["vx"].min() / cfg.V - 1e-9


def test_old_run_without_u_fluid_plots_without_the_fluid_line(runs: dict[str, Path],
                                                              tmp_path: Path) -> None:
    import shutil

    d = tmp_path / "old"
    shutil.copytree(runs["imposed"], d)
    for f in d.glob("*.parquet"):
        if f.stem not in ("trajectory", "profiles", "overlap", "snapshots"):
            f.unlink()  # the analysis outputs: plot_run re-analyses
    shutil.rmtree(d / "plots", ignore_errors=True)
    prof = pq.read_table(d / "profiles.parquet")
    pq.write_table(prof.drop(["u_fluid"]), d / "profiles.parquet")
    files = plot_run(d)
    assert d / "plots" / "velocity_profiles.png" in files
    mp = pl.read_parquet(d / "momentum_profile.parquet")
    assert "u_fluid" not in mp.columns
    fig = _figure(*PANEL_PX)
    ax = fig.add_subplot()
    draw_velocity_profiles(ax, mp, rustdrops.plots.load_config(d))
    assert [ln.get_label()[:8] for ln in ax.get_lines()] == ["droplets", "empty ch"]


# ----------------------------------------------------------------------------- stored psi


def test_stokes_snapshot_stores_the_stream_function_of_its_time(runs: dict[str, Path]) -> None:
    d = runs["stokes"]
    cfg = rustdrops.plots.load_config(d)
    L, Lx = cfg.L, cfg.Lx_
    snaps = pq.read_table(d / "snapshots.parquet")
    assert snaps.schema.field("psi").type == pa.list_(pa.float32())
    assert snaps.column_names == ["t", "label", "phi", "psi"]
    probe = pl.read_parquet(d / "psi_probe.parquet")
    prof = pl.read_parquet(d / "profiles.parquet")
    ts = snaps["t"].to_pylist()
    assert ts == [0.0, 8.0, 16.0, 24.0, 32.0, 40.0]
    for row, t in enumerate(ts):
        stored = np.asarray(snaps["psi"][row].as_py(), dtype=np.float32).reshape(L + 1, Lx)
        engine = np.asarray(probe.filter(pl.col("t") == t)["psi"][0].to_list()).reshape(L + 1, Lx)
        # sim.stream_function() at that time, to the float32 of the column
        assert np.array_equal(stored, engine.astype(np.float32)), t
        assert np.all(stored[0] == 0)
        # the same time as the fluid profile sampled by Profiles (an independent path), to
        # the float32 resolution of psi (measured 1.3e-9 at t = 0, i.e. 1.3e-6 of max u)
        u = prof.filter(pl.col("t") == t).sort("y")["u_fluid"].to_numpy()
        ux = np.diff(stored.astype(np.float64), axis=0).mean(axis=1)
        tol = 2 * np.finfo(np.float32).eps * np.abs(stored).max()
        assert np.abs(ux - u).max() < tol, t
        # ... and that discriminates the time: the neighbouring sample's profile is far off
        other = t + 4 if t < 40 else t - 4
        nxt = prof.filter(pl.col("t") == other).sort("y")["u_fluid"].to_numpy()
        assert np.abs(ux - nxt).max() > 100 * tol, t
    # the imposed run stores no psi; its columns are unchanged
    assert pq.read_schema(runs["imposed"] / "snapshots.parquet").names == ["t", "label", "phi"]


def test_stokes_snapshots_with_psi_resume_to_the_same_bytes(tmp_path: Path) -> None:
    cfg = _cfg(flow="stokes", eta=50.0, checkpoint_every=8)
    whole, part = whole_and_resumed(cfg, tmp_path)
    a = (whole / "snapshots.parquet").read_bytes()
    b = (part / "snapshots.parquet").read_bytes()
    assert a == b
    assert "psi" in pq.read_schema(whole / "snapshots.parquet").names


# ----------------------------------------------------------------------------- imposed psi


def test_imposed_stream_function_reproduces_the_engine_face_velocity() -> None:
    cfg = rustdrops.Config(L=40, Lx=56, packing_fraction=0.4, Pe=7.0, t_relax=0, t_sim=0,
                           sample_every=1)
    sim = Simulation(cfg)
    sim.step(3)
    ux, uy = sim.velocity()
    psi = imposed_stream_function(cfg)
    assert psi.shape == (cfg.L + 1, cfg.Lx_) and np.all(psi[0] == 0)
    assert np.abs(np.diff(psi, axis=0) - ux).max() < 1e-12 * cfg.vmax
    assert np.abs(psi - np.roll(psi, -1, axis=1)).max() == 0 and np.all(uy == 0)
    # the flux Q = psi(L): the integral of the parabola, 2 v_max L / 3, plus the midpoint
    # rule's excess -(1/24) int u'' dy = v_max / (3 L)
    assert psi[-1, 0] == pytest.approx(cfg.vmax * (2 * cfg.L / 3 + 1 / (3 * cfg.L)), rel=1e-13)
    # the engine's own streamfunction of the imposed flow (the running sum of u_x) is the same
    assert np.abs(sim.stream_function() - psi).max() < 1e-12 * cfg.vmax * cfg.L


def test_site_velocity_of_the_stokes_psi_is_the_engine_velocity_at_the_sites() -> None:
    cfg = _cfg(flow="stokes", eta=50.0, t_sim=0)
    sim = Simulation(cfg)
    sim.relax()
    sim.advance(4)
    ux, uy = sim.velocity()
    sx, sy = site_velocity(sim.stream_function())
    rx, ry = rustdrops.flow.faces_to_sites(ux, uy)
    scale = np.abs(ux).max()
    assert np.abs(sx - rx).max() < 1e-12 * scale and np.abs(sy - ry).max() < 1e-12 * scale
    assert np.abs(sy).max() > 1e-6 * scale  # the droplets make a transverse flow


# ----------------------------------------------------------------------------- --flow option


@pytest.mark.parametrize("flow", ["speed", "streamlines"])
def test_snapshot_flow_overlays_are_drawn(runs: dict[str, Path], flow: str) -> None:
    for kind in ("stokes", "imposed"):
        d = runs[kind]
        cfg = rustdrops.plots.load_config(d)
        assert main(["snapshot", str(d), "--t", "40", "--flow", flow]) == 0
        out = d / "plots" / f"snapshot_t40_{flow}.png"
        img = mpimg.imread(out)
        w, h = snapshot_size(cfg)
        assert img.shape[:2] == (h, w)
        plain = mpimg.imread(snapshot(d, 40))
        assert np.abs(img[..., :3] - plain[..., :3]).max() > 0.5  # the overlay is there


def test_movie_with_a_flow_overlay(runs: dict[str, Path], tmp_path: Path) -> None:
    import imageio.v2 as iio

    d = runs["stokes"]
    out = tmp_path / "m.gif"
    assert main(["movie", str(d), "--max-frames", "2", "--flow", "speed", "--out",
                 str(out)]) == 0
    frames = iio.mimread(out)
    w, h = snapshot_size(rustdrops.plots.load_config(d))
    assert len(frames) == 2 and frames[0].shape[:2] == (h, w)
    # the second frame's overlay belongs to its own time: the pictures differ
    assert np.abs(frames[0].astype(int) - frames[1].astype(int)).max() > 100


def test_cli_flow_option_rejects_a_bad_value(runs: dict[str, Path]) -> None:
    for cmd in (["snapshot", str(runs["stokes"]), "--t", "0"], ["movie", str(runs["stokes"])]):
        p = subprocess.run([sys.executable, "-m", "rustdrops.cli", *cmd, "--flow", "vorticity"],
                           capture_output=True, text=True)
        assert p.returncode == 2, cmd
        err = p.stderr.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: argument --flow: invalid choice"), err
        assert "Traceback" not in p.stderr
    with pytest.raises(ConfigError) as e:
        snapshot(runs["stokes"], 0, flow="vorticity")
    assert e.value.key == "flow" and "\n" not in str(e.value)


def test_stokes_snapshots_without_psi_refuse_a_flow_overlay(
        runs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import shutil

    d = tmp_path / "old_stokes"
    shutil.copytree(runs["stokes"], d)
    snaps = pq.read_table(d / "snapshots.parquet")
    pq.write_table(snaps.drop(["psi"]), d / "snapshots.parquet")
    capsys.readouterr()
    assert main(["snapshot", str(d), "--t", "0", "--flow", "streamlines"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no psi column" in err[0]
    assert main(["snapshot", str(d), "--t", "0"]) == 0  # the plain picture still works
