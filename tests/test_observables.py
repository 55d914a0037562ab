"""Observables against constructed inputs with known answers, plus one end-to-end run
(analyze, plot, snapshot, movie through the CLI)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import polars as pl
import pytest
import rustdrops
from rustdrops.cli import main
from rustdrops.neighbours import delaunay_bonds, triangular_lattice
from rustdrops.observables import (
    Trajectory,
    analyze,
    average_runs,
    axis_ratio,
    bond_order,
    centre_of_mass_velocity,
    defects,
    excess_kurtosis,
    is_yielded,
    kurtosis_stderr,
    lane_bottom,
    laning,
    load_overlap,
    msd,
    neighbour_observables,
    neighbour_persistence,
    overlap_profile,
    velocity_alignment,
)

A = 18.0  # lattice spacing (about the droplet spacing at packing fraction 0.67, R = 8)
R = 8.0


def _cfg(**kw: object) -> rustdrops.Config:
    base = dict(L=64, t_relax=0, t_sim=10, sample_every=10)
    base.update(kw)
    return rustdrops.Config(**base)


def _traj(x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray,
          cfg: rustdrops.Config) -> Trajectory:
    T, n = x.shape
    z = np.zeros((T, n))
    return Trajectory(cfg=cfg, t=np.arange(T) * 10.0, droplet=np.arange(n), x=x, y=y, vx=vx,
                      vy=vy, area=z + 200, mass=z + 200, Ixx=z + 16, Ixy=z, Iyy=z + 16)


# ----------------------------------------------------------------------------- neighbours


@pytest.mark.parametrize("x0", [0.0, 0.37 * A, 0.999 * A])
def test_triangular_lattice_six_neighbours_across_seam(x0: float) -> None:
    nx, ny = 8, 6
    x, y, Lx, L = triangular_lattice(nx, ny, A, x0=x0)
    b = delaunay_bonds(x, y, Lx, L, cutoff=4 * R)
    z = b.coordination.reshape(ny, nx)
    assert (z[1:-1] == 6).all(), z  # interior rows, including the droplets at the seam
    assert (z[[0, -1]] == 4).all(), z  # rows at the walls: 2 in-row + 2 bonds inwards
    assert (b.boundary.reshape(ny, nx) == np.array([[1]] + [[0]] * (ny - 2) + [[1]])).all()
    assert len(b.i) == nx * ny + 2 * nx * (ny - 1)
    np.testing.assert_allclose(np.hypot(b.dx, b.dy), A, rtol=1e-9)
    # some bonds cross the seam, and their vectors are minimum-image ones
    xm = x % Lx
    assert np.any(np.abs(xm[b.j] - xm[b.i]) > Lx / 2)
    np.testing.assert_allclose(bond_order(b), 1.0, atol=1e-9)
    mask, n57 = defects(b)
    assert not mask.any() and n57 == 0


def test_lattice_observables_uniform_motion() -> None:
    """A lattice translating uniformly: Psi_6 = 1, Psi' = 1, no defects, every out-of-lane
    bond persists (chi = 1)."""
    nx, ny, T = 8, 6, 4
    x, y, Lx, L = triangular_lattice(nx, ny, A, x0=3.0)
    cfg = _cfg(L=int(round(L)), Lx=int(round(Lx)), centers=list(zip(x, y, strict=True)))
    # the config rounds L; keep the lattice inside it
    shift = 5.0 * np.arange(T)[:, None]
    X = x[None, :] + shift
    Y = np.repeat(y[None, :], T, 0) + (cfg.L - L) / 2
    vx = np.full_like(X, 3e-4)
    vy = np.full_like(X, 1e-4)
    nr = neighbour_observables(_traj(X, Y, vx, vy, cfg), np.arange(T))
    np.testing.assert_allclose(np.abs(nr.psi6), 1.0, atol=1e-9)
    np.testing.assert_allclose(nr.psi_prime, 1.0, atol=1e-12)
    assert (nr.n_defects == 0).all() and (nr.n_57 == 0).all()
    # out-of-lane bonds (|dy| > R/2): the inter-row ones only
    assert all(len(k) == 2 * nx * (ny - 1) for k in nr.keys)
    chi, _ = neighbour_persistence(nr.keys)
    np.testing.assert_allclose(chi, 1.0)


def test_psi_prime_counter_moving_rows() -> None:
    """Rows moving alternately +x and -x: in-row pairs aligned (+1), inter-row pairs opposite
    (-1); interior droplets (2 in-row, 4 inter-row) give -1/3, wall rows (2, 2) give 0."""
    nx, ny = 8, 6
    x, y, Lx, L = triangular_lattice(nx, ny, A)
    b = delaunay_bonds(x, y, Lx, L, cutoff=4 * R)
    row = np.repeat(np.arange(ny), nx)
    vx = np.where(row % 2 == 0, 1.0, -1.0)
    got = velocity_alignment(b, vx, np.zeros_like(vx))
    assert got == pytest.approx(-(ny - 2) / (3 * ny), abs=1e-12)


def test_psi_prime_random_directions_small() -> None:
    rng = np.random.default_rng(3)
    x, y, Lx, L = triangular_lattice(16, 12, A)
    b = delaunay_bonds(x, y, Lx, L, cutoff=4 * R)
    ang = rng.uniform(0, 2 * np.pi, len(x))
    # 192 droplets with independent directions: |Psi'| ~ 1/sqrt(N * 6) ~ 0.03
    assert abs(velocity_alignment(b, np.cos(ang), np.sin(ang))) < 0.15


def test_no_bonds_through_walls_or_along_the_hull() -> None:
    """A droplet set back from the bottom wall in a gap of the bottom row: a bare convex hull
    would bond its two flanking droplets under it (along the wall); the mirrored walls do not.
    Droplets at the two walls of a narrow channel are never bonded through a wall."""
    Lx, L = 144.0, 60.0
    xb = np.array([0, 18, 36, 72, 90, 108, 126], dtype=float)  # gap at x = 54
    x = np.concatenate([xb, [54.0], xb + 9.0])
    y = np.concatenate([np.full(7, 4.0), [14.0], np.full(7, L - 4.0)])
    b = delaunay_bonds(x, y, Lx, L, cutoff=1e9)  # no length cutoff: the walls alone
    pairs = set(zip(b.i.tolist(), b.j.tolist(), strict=True))
    assert (2, 3) not in pairs  # x = 36 and x = 72 flank the set-back droplet
    assert (2, 7) in pairs and (3, 7) in pairs
    # bond vectors are plain differences in y: nothing wraps through a wall
    np.testing.assert_allclose(b.dy, y[b.j] - y[b.i])
    assert b.boundary[:7].all() and b.boundary[8:].all()
    # without the mirror images (plain Delaunay) the spurious hull bond does exist
    from scipy.spatial import Delaunay

    s = Delaunay(np.column_stack([x, y])).simplices
    edges = {tuple(sorted(e)) for t in s for e in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2]))}
    assert (2, 3) in edges


# ----------------------------------------------------------------------------- velocities


def test_velocity_normalisation_and_yield() -> None:
    cfg = _cfg()
    V = cfg.V
    assert V == pytest.approx(cfg.M * cfg.eps / cfg.L)
    vx = np.full((3, 5), 2.0 * V)
    vy = np.full((3, 5), 1.5 * V)
    vpar, vmag = centre_of_mass_velocity(vx, vy, V)
    np.testing.assert_allclose(vpar, 2.0)
    np.testing.assert_allclose(vmag, 2.5)
    assert is_yielded(2.5e-3) and not is_yielded(2.49e-3)


def test_kurtosis_gaussian_within_sampling_error() -> None:
    n = 40_000
    v = np.random.default_rng(7).normal(3.0, 0.5, n)
    assert abs(excess_kurtosis(v)) < 4 * kurtosis_stderr(n)


def test_kurtosis_bimodal_exact_and_sampled() -> None:
    # two-point (stick / slip) sample: gamma_2 = (1 - 6 p q) / (p q) exactly
    p = 0.1
    v = np.r_[np.zeros(900), np.ones(100)]
    assert excess_kurtosis(v) == pytest.approx((1 - 6 * p * (1 - p)) / (p * (1 - p)), rel=1e-12)
    # the same modes broadened by Gaussian noise sigma: X = B + sigma Z
    s = 0.2
    pq_ = p * (1 - p)
    mu4 = pq_ * (1 - 3 * p + 3 * p * p) + 6 * pq_ * s * s + 3 * s**4
    expected = mu4 / (pq_ + s * s) ** 2 - 3
    assert expected > 1
    rng = np.random.default_rng(11)
    n = 400_000
    sample = (rng.random(n) < p) + s * rng.normal(size=n)
    assert excess_kurtosis(sample) == pytest.approx(expected, rel=0.05)


# ----------------------------------------------------------------------------- MSD, laning


def test_msd_ballistic_is_t_squared() -> None:
    T, n, v = 60, 7, 0.37
    t = np.arange(T, dtype=float)
    x = 100.0 * np.arange(n)[None, :] + v * t[:, None]  # unwrapped, across many periods
    y = np.full((T, n), 20.0)
    m = msd(x, y)
    np.testing.assert_allclose(m, (v * t) ** 2, rtol=1e-9, atol=1e-9)


def test_msd_matches_direct_average() -> None:
    rng = np.random.default_rng(5)
    T, n = 40, 9
    x = np.cumsum(rng.normal(size=(T, n)), axis=0)
    y = np.cumsum(rng.normal(size=(T, n)), axis=0)
    direct = [np.mean((x[k:] - x[: T - k]) ** 2 + (y[k:] - y[: T - k]) ** 2) for k in range(T)]
    np.testing.assert_allclose(msd(x, y, chunk=4), direct, rtol=1e-9, atol=1e-9)


def test_laning_perfect_lanes_and_none() -> None:
    L, n_lanes, per = 64, 4, 5  # n = 2 R N / L = 2 * 8 * 20 / 64 = 5 per lane
    N = n_lanes * per
    n_lane = 2 * R * N / L
    assert n_lane == per
    y = np.repeat(8.0 + 16.0 * np.arange(n_lanes), per)[None, :]
    assert laning(y, n_lane, 1.0)[0] == pytest.approx(1.0)
    y2 = np.linspace(1, 63, N)[None, :]  # 3.3 apart: nobody shares a lane
    assert laning(y2, n_lane, 1.0)[0] == 0.0
    # |y_ij| < delta is strict: a separation of exactly delta does not count
    y3 = np.array([[10.0, 11.0, 30.0, 30.5]])
    assert laning(y3, 3.0, 1.0)[0] == pytest.approx(2 / (4 * 2))


def test_axis_ratio_of_rotated_ellipse() -> None:
    a, b, th = 10.0, 6.0, 0.4
    Rm = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    Im = Rm @ np.diag([a * a / 4, b * b / 4]) @ Rm.T  # second moments of a uniform ellipse
    assert axis_ratio(Im[0, 0], Im[0, 1], Im[1, 1]) == pytest.approx(a / b)
    assert axis_ratio(np.float64(16.0), np.float64(0.0), np.float64(16.0)) == pytest.approx(1)


def test_chi_by_hand() -> None:
    # bond 1 present in frames 0-4, bond 2 in 0-1 and 3-4
    keys = [np.array([1, 2]), np.array([1, 2]), np.array([1]), np.array([1, 2]),
            np.array([1, 2])]
    chi, _ = neighbour_persistence(keys)
    np.testing.assert_allclose(chi, [1, 6 / 7, 3 / 5, 1 / 2, 1 / 2])


# ----------------------------------------------------------------------------- overlap


def test_overlap_of_a_known_pair(tmp_path: Path) -> None:
    """Two frozen sharp discs (phi = 2 inside, radius R, centres 12 apart on y = 32): the
    overlap density is eps * 16 in the lens, so O(x) = eps * 16 * h(x) / (2R), with h(x) the
    lens height 2 sqrt(R^2 - (|x - 32| + s/2)^2)."""
    s, yc = 12.0, 32.0
    cfg = _cfg(centers=[(32 - s / 2, yc), (32 + s / 2, yc)], frozen=[0, 1], overlap_every=10)
    rustdrops.run(cfg, tmp_path)
    t, by0, O = load_overlap(tmp_path)
    assert list(by0) == list(range(0, 64, cfg.overlap_dy))
    prof = overlap_profile(by0, O, yc - R, R)[0]
    xs = np.arange(64) + 0.5
    u = np.abs(xs - 32.0) + s / 2
    h = np.where(u < R, 2 * np.sqrt(np.maximum(R * R - u * u, 0)), 0.0)
    unit = cfg.eps * 16 / (2 * R)
    assert np.all(np.abs(prof - unit * h) <= 2.0 * unit + 1e-12)  # within two lattice rows
    lens = 2 * R * R * math.acos(s / (2 * R)) - s / 2 * math.sqrt(4 * R * R - s * s)
    assert prof.sum() / unit == pytest.approx(lens, rel=0.15)
    assert prof[np.abs(xs - 32) > R - s / 2 + 1].max() == 0.0
    # a slice missing the pair sees nothing
    assert overlap_profile(by0, O, 0, R).max() == 0.0


def test_lane_bottom_default_slice() -> None:
    rng = np.random.default_rng(2)
    y = np.r_[rng.normal(40.3, 0.3, 300), rng.uniform(0, 128, 100)]
    assert lane_bottom(y, 128, R, 2) == 32  # centre 40 minus R, on the 2-row bin grid
    assert lane_bottom(np.full(10, 3.0), 128, R, 2) == 0  # kept inside the channel


# ----------------------------------------------------------------------------- end to end


def test_end_to_end_run_analyze_plot_snapshot_movie(tmp_path: Path, capsys) -> None:
    d = tmp_path / "run"
    cfg = rustdrops.Config(L=64, t_relax=100, t_sim=500, sample_every=10)
    rustdrops.run(cfg, d)
    assert main(["analyze", str(d)]) == 0
    row = pl.read_parquet(d / "observables.parquet")
    assert row.height == 1
    for c in ("V_par", "V", "gamma2", "Psi_prime", "Psi_L", "Psi_6", "MSD_final", "t_eq",
              "yielded", "L", "d", "Pe", "seed"):
        assert c in row.columns, c
    r = row.row(0, named=True)
    assert r["t_eq"] == 250.0 and r["L"] == 64 and isinstance(r["yielded"], bool)
    assert 0 <= r["Psi_6"] <= 1 and 0 <= r["Psi_prime"] <= 1 and r["MSD_final"] > 0
    # V_par from the trajectory, by hand
    tr = pl.read_parquet(d / "trajectory.parquet").filter(pl.col("t") >= 250)
    assert r["V_par"] == pytest.approx(tr["vx"].mean() / cfg.V, rel=1e-9)
    # P(y) normalisation: sum_y P(y) L V = <sum_i v_x,i phi0 mass_i> (mass = sum phi / phi0)
    mp = pl.read_parquet(d / "momentum_profile.parquet")
    lhs = mp["P"].sum() * cfg.Lx_ * cfg.V
    rhs = tr.group_by("t").agg((pl.col("vx") * pl.col("mass") * 2.0).sum())["vx"].mean()
    assert lhs == pytest.approx(rhs, rel=0.02)
    # averages over runs (the same run twice: same mean, zero spread)
    avg = average_runs([d, d])
    assert avg["V_par"][0] == pytest.approx(r["V_par"]) and avg["V_par"][1] == 0.0
    assert avg["yielded"][0] == float(r["yielded"])
    for f in ("timeseries", "msd", "chi", "velocity_pdf", "momentum_profile",
              "overlap_potential", "overlap_kymograph", "tracks"):
        assert (d / f"{f}.parquet").stat().st_size > 0, f

    assert main(["plot", str(d)]) == 0
    from rustdrops.plots import PANEL_PX, PLOTS, snapshot_size

    for name in PLOTS:
        img = mpimg.imread(d / "plots" / f"{name}.png")
        assert img.shape[:2] == (PANEL_PX[1], PANEL_PX[0]), name
        assert img[..., :3].std() > 0.01, name  # not blank

    out = tmp_path / "snap.png"
    assert main(["snapshot", str(d), "--t", "200", "--droplet", "3", "--out", str(out)]) == 0
    w, h = snapshot_size(cfg)
    img = mpimg.imread(out)
    assert img.shape[:2] == (h, w)
    # the reference star is drawn in pure red somewhere
    red = (img[..., 0] > 0.95) & (img[..., 1] < 0.05) & (img[..., 2] < 0.05)
    assert red.sum() > 20

    assert main(["movie", str(d), "--max-frames", "4"]) == 0
    mp4 = d / "movie.mp4"
    gif = d / "movie.gif"
    made = mp4 if mp4.is_file() else gif
    assert made.stat().st_size > 1000
    import imageio.v2 as iio

    n_snap = pl.read_parquet(d / "snapshots.parquet", columns=["t"]).height
    expected = len(range(0, n_snap, math.ceil(n_snap / 4)))
    if made.suffix == ".gif":
        frames = iio.mimread(made)
        count, first = len(frames), frames[0]
    else:
        rd = iio.get_reader(made, format="FFMPEG")
        count, first = rd.count_frames(), rd.get_data(0)
        rd.close()
    assert count == expected and first.shape[:2] == (h, w)

    # user errors: exit code 2 with one line
    capsys.readouterr()
    assert main(["analyze", str(tmp_path / "missing")]) == 2
    assert main(["snapshot", str(d), "--t", "0", "--droplet", "999"]) == 2
    assert "error:" in capsys.readouterr().err


def test_analyze_leaves_frozen_droplets_out(tmp_path: Path) -> None:
    """With frozen droplets (zero velocity, the rough walls), every droplet statistic is of
    the mobile ones: V_par is their mean v_x, computed here from the trajectory itself."""
    cfg = rustdrops.Config(L=64, t_relax=20, t_sim=200, sample_every=10, d=0.5, Pe=5.0,
                           centers=[(10.0, 8.0), (40.0, 32.0), (20.0, 48.0), (50.0, 16.0)],
                           frozen=[0])
    rustdrops.run(cfg, tmp_path)
    res = analyze(tmp_path)
    tr = pl.read_parquet(tmp_path / "trajectory.parquet")
    steady_rows = tr.filter(pl.col("t") >= res["t_eq"])
    mob = steady_rows.filter(pl.col("droplet") != 0)
    assert steady_rows.filter(pl.col("droplet") == 0)["vx"].abs().max() == 0.0
    assert res["V_par"] == pytest.approx(mob["vx"].mean() / cfg.V, rel=1e-12)
    assert res["V_par"] > 1.05 * steady_rows["vx"].mean() / cfg.V  # counting it would lower it
    assert (res["n_mobile"], res["n_frozen"]) == (3, 1)
    with pytest.raises(rustdrops.ConfigError, match="track: droplet 0 is frozen"):
        analyze(tmp_path, track=[0])
    analyze(tmp_path, track=[2, 3])
    assert set(pl.read_parquet(tmp_path / "tracks.parquet")["droplet"]) == {2, 3}
    every = cfg.replace(frozen=[0, 1, 2, 3])
    rustdrops.run(every, tmp_path / "all")
    with pytest.raises(rustdrops.ConfigError, match="every droplet .* is frozen"):
        analyze(tmp_path / "all")
