"""rustdrops.flow.solve against an independent full-grid reference, plus shapes, validation,
the empty channel and the discrete energy identity.

The reference below is written from the discretisation's definition (docs/hydrodynamics.md) in
primitive variables (u_x, u_y, p) on the MAC grid, assembled with scipy.sparse and solved by
spsolve: it shares no code and no formulation (no streamfunction, no FFT, no Cholesky) with the
Rust solver.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from rustdrops import flow
from rustdrops.errors import ConfigError

W_WALL = 0.75  # weight of the first and last u_x rows (quadratic wall ghost, symmetrised)


def reference(fx, fy, eta, friction, G, obstacle=None):
    """Primitive-variable MAC Stokes: W(-eta lap u + (friction + chi) u - f) + grad p = 0,
    div u = 0.

    u_x[j, i] at (i, j + 1/2), u_y[j, i] at (i + 1/2, j) for j = 1..L-1, p[j, i] at the site
    (i + 1/2, j + 1/2). Wall rows of u_x use the quadratic ghost u_g = -2 u_0 + u_1 / 3; their
    momentum equation (not the pressure gradient) is weighted by W_WALL.
    """
    L, Lx = fx.shape
    chi = np.zeros((L, Lx)) if obstacle is None else obstacle
    chi_x = 0.5 * (np.roll(chi, 1, axis=1) + chi)
    chi_y = 0.5 * (chi[:-1] + chi[1:])  # rows j = 1..L-1
    nux, nuy, npr = L * Lx, (L - 1) * Lx, L * Lx

    def ix(j, i):
        return j * Lx + i % Lx

    def iy(j, i):  # j = 1..L-1
        return nux + (j - 1) * Lx + i % Lx

    def ip(j, i):
        return nux + nuy + j * Lx + i % Lx

    rows, cols, vals = [], [], []
    rhs = np.zeros(nux + nuy + npr)

    def add(r, c, v):
        rows.append(r)
        cols.append(c)
        vals.append(v)

    for j in range(L):
        w = W_WALL if j in (0, L - 1) else 1.0
        for i in range(Lx):
            r = ix(j, i)
            # -eta d_xx
            add(r, ix(j, i), w * (2 * eta + friction + chi_x[j, i]))
            add(r, ix(j, i + 1), -w * eta)
            add(r, ix(j, i - 1), -w * eta)
            # -eta d_yy with the quadratic ghost at the walls
            lower = (j - 1) if j > 0 else None
            upper = (j + 1) if j < L - 1 else None
            diag = 2.0
            for nb in (lower, upper):
                if nb is None:
                    # ghost u_g = -2 u_0 + u_1/3 replaces the missing neighbour
                    diag += 2.0
                    other = 1 if j == 0 else L - 2
                    add(r, ix(other, i), -w * eta / 3.0)
                else:
                    add(r, ix(nb, i), -w * eta)
            add(r, ix(j, i), w * eta * diag)
            # grad_x p between sites c = i-1 and c = i
            add(r, ip(j, i), 1.0)
            add(r, ip(j, i - 1), -1.0)
            rhs[r] = w * (fx[j, i] + G)
    for j in range(1, L):
        for i in range(Lx):
            r = iy(j, i)
            add(r, iy(j, i), 4 * eta + friction + chi_y[j - 1, i])
            add(r, iy(j, i + 1), -eta)
            add(r, iy(j, i - 1), -eta)
            if j > 1:
                add(r, iy(j - 1, i), -eta)
            if j < L - 1:
                add(r, iy(j + 1, i), -eta)
            add(r, ip(j, i), 1.0)
            add(r, ip(j - 1, i), -1.0)
            rhs[r] = fy[j, i]
    for j in range(L):
        for i in range(Lx):
            r = ip(j, i)
            if j == 0 and i == 0:
                add(r, ip(0, 0), 1.0)  # pressure gauge; this continuity row is redundant
                continue
            add(r, ix(j, i + 1), 1.0)
            add(r, ix(j, i), -1.0)
            if j + 1 < L:
                add(r, iy(j + 1, i), 1.0)
            if j > 0:
                add(r, iy(j, i), -1.0)
    n = nux + nuy + npr
    a = sp.csc_matrix((vals, (rows, cols)), shape=(n, n))
    x = spla.spsolve(a, rhs)
    ux = x[:nux].reshape(L, Lx)
    uy = np.zeros((L + 1, Lx))
    uy[1:L] = x[nux : nux + nuy].reshape(L - 1, Lx)
    return ux, uy


def disc(L, Lx, xc, yc, rad, chi):
    y, x = np.mgrid[0:L, 0:Lx] + 0.5
    return np.where((x - xc) ** 2 + (y - yc) ** 2 <= rad**2, chi, 0.0)


def random_force(L, Lx, seed):
    rng = np.random.default_rng(seed)
    fx = rng.uniform(-0.5, 0.5, (L, Lx))
    fy = rng.uniform(-0.5, 0.5, (L + 1, Lx))
    return fx, fy


CASES = {
    "plain": (0.0, None),
    "friction": (0.05, None),
    "obstacle": (0.0, disc(16, 24, 9.0, 7.0, 3.5, 200.0)),
    "friction+obstacle": (0.05, disc(16, 24, 9.0, 7.0, 3.5, 200.0)),
}


@pytest.mark.parametrize("method", ["auto", "sparse"])
@pytest.mark.parametrize("case", list(CASES))
def test_matches_independent_reference(case, method):
    # "auto" with an obstacle is the capacitance correction of the Fourier solve, "sparse" the
    # sparse Cholesky of the whole system: both against the same primitive-variable reference
    L, Lx, eta, G = 16, 24, 0.9, 0.07
    friction, obstacle = CASES[case]
    fx, fy = random_force(L, Lx, 11)
    fy_garbage = fy.copy()  # wall rows of fy are ignored by definition
    ux, uy, psi = flow.solve(fx, fy_garbage, eta=eta, friction=friction, G=G, obstacle=obstacle,
                             method=method)
    rx, ry = reference(fx, fy, eta, friction, G, obstacle)
    scale = max(np.abs(rx).max(), np.abs(ry).max())
    err = max(np.abs(ux - rx).max(), np.abs(uy - ry).max()) / scale
    assert err < 1e-10, err
    # psi is the running sum of u_x up from the bottom wall (any column)
    psi_ref = np.vstack([np.zeros((1, Lx)), np.cumsum(rx, axis=0)])
    assert np.abs(psi - psi_ref).max() < 1e-10 * np.abs(psi_ref).max()


def test_reference_discriminates_the_wall_weight():
    # the comparison above can fail: a reference without the wall weight differs at 1e-3
    global W_WALL
    L, Lx = 16, 24
    fx, fy = random_force(L, Lx, 5)
    ux, _, _ = flow.solve(fx, fy, eta=1.0)
    saved = W_WALL
    try:
        W_WALL = 1.0
        rx, _ = reference(fx, fy, 1.0, 0.0, 0.0)
    finally:
        W_WALL = saved
    assert np.abs(ux - rx).max() > 1e-4 * np.abs(rx).max()


def test_shapes_and_walls():
    L, Lx = 10, 14
    fx, fy = random_force(L, Lx, 2)
    ux, uy, psi = flow.solve(fx, fy, eta=1.3, G=0.2)
    assert ux.shape == (L, Lx) and uy.shape == (L + 1, Lx) and psi.shape == (L + 1, Lx)
    assert ux.dtype == np.float64
    assert np.all(uy[0] == 0.0) and np.all(uy[L] == 0.0)
    assert np.all(psi[0] == 0.0)
    q = ux.sum(axis=0)  # flux through every vertical line, equal by incompressibility
    assert np.allclose(q, psi[L, 0], rtol=1e-12, atol=1e-13)
    assert np.ptp(psi[L]) == 0.0
    div = np.roll(ux, -1, axis=1) - ux + uy[1:] - uy[:-1]
    assert np.abs(div).max() < 1e-12


@pytest.mark.parametrize("L", [8, 37, 128])
def test_empty_channel_is_the_engine_parabola(L):
    Lx, eta, uc = 12, 3.0, 0.8
    G = flow.g_for_centreline(L, eta, uc)
    ux, uy, _ = flow.solve(np.zeros((L, Lx)), np.zeros((L + 1, Lx)), eta=eta, G=G)
    y = np.arange(L)[:, None] + 0.5
    vx = 4.0 * uc * y * (L - y) / L**2  # params.vx at the site rows
    assert np.abs(ux - vx).max() < 1e-13 * uc
    assert np.abs(uy).max() < 1e-15


def test_brinkman_centreline():
    L, Lx, eta, fr = 64, 4, 1.0, 0.01
    G = flow.g_for_centreline(L, eta, 1.0, friction=fr)
    ux, _, _ = flow.solve(np.zeros((L, Lx)), np.zeros((L + 1, Lx)), eta=eta, friction=fr, G=G)
    centre = 0.5 * (ux[L // 2 - 1, 0] + ux[L // 2, 0])
    assert abs(centre - 1.0) < 1e-3  # O(1/L^2) from the continuum (and the averaging)
    assert abs(centre - 1.0) > 1e-7  # not the exact discrete value: this is the analytic G


def energy_terms(fx, fy, G, ux, uy, eta, friction, obstacle):
    L, Lx = ux.shape
    w = np.ones((L, 1))
    w[0] = w[-1] = W_WALL
    chi = np.zeros((L, Lx)) if obstacle is None else obstacle
    chi_x = 0.5 * (np.roll(chi, 1, axis=1) + chi)
    chi_y = np.zeros((L + 1, Lx))
    chi_y[1:-1] = 0.5 * (chi[:-1] + chi[1:])
    power = np.sum(w * (fx + G) * ux) + np.sum(fy[1:-1] * uy[1:-1])
    grad = (
        np.sum(w * (np.roll(ux, -1, axis=1) - ux) ** 2)
        + np.sum(np.diff(ux, axis=0) ** 2)
        + 2.0 * np.sum(ux[0] ** 2 + ux[-1] ** 2)  # half-cell wall gradients
        + np.sum((np.roll(uy, -1, axis=1) - uy)[1:-1] ** 2)
        + np.sum(np.diff(uy, axis=0) ** 2)
    )
    diss = eta * grad + friction * (np.sum(w * ux**2) + np.sum(uy**2))
    diss += np.sum(w * chi_x * ux**2) + np.sum(chi_y * uy**2)
    return power, diss


@pytest.mark.parametrize("case", list(CASES))
def test_energy_identity(case):
    L, Lx, eta, G = 16, 24, 0.6, 0.03
    friction, obstacle = CASES[case]
    fx, fy = random_force(L, Lx, 4)
    ux, uy, _ = flow.solve(fx, fy, eta=eta, friction=friction, G=G, obstacle=obstacle)
    power, diss = energy_terms(fx, fy, G, ux, uy, eta, friction, obstacle)
    assert abs(power - diss) < 1e-12 * abs(power)
    # the identity discriminates: 1 % off in one velocity breaks it
    ux2 = ux.copy()
    ux2[3, 4] *= 1.01
    p2, d2 = energy_terms(fx, fy, G, ux2, uy, eta, friction, obstacle)
    assert abs(p2 - d2) > 1e-8 * abs(p2)


def test_sites_to_faces_positions():
    L, Lx = 4, 5
    fsx = np.arange(L * Lx, dtype=float).reshape(L, Lx)
    fsy = fsx**2
    fx, fy = flow.sites_to_faces(fsx, fsy)
    assert fx.shape == (L, Lx) and fy.shape == (L + 1, Lx)
    assert fx[2, 0] == 0.5 * (fsx[2, Lx - 1] + fsx[2, 0])  # face x = 0 between c = Lx-1 and 0
    assert fx[2, 3] == 0.5 * (fsx[2, 2] + fsx[2, 3])
    assert fy[2, 1] == 0.5 * (fsy[1, 1] + fsy[2, 1])
    assert np.all(fy[0] == 0) and np.all(fy[L] == 0)
    # a uniform site force stays uniform; back to the sites
    ux, uy = flow.faces_to_sites(np.ones((L, Lx)), np.ones((L + 1, Lx)))
    assert ux.shape == (L, Lx) and uy.shape == (L, Lx) and np.all(ux == 1.0)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"fy": np.zeros((8, 6))}, "fy"),
        ({"fx": np.zeros((8,))}, "fx"),
        ({"fx": np.full((8, 6), np.nan)}, "fx"),
        ({"fx": np.zeros((1, 6)), "fy": np.zeros((2, 6))}, "fx"),
        ({"eta": 0.0}, "eta"),
        ({"eta": -1.0}, "eta"),
        ({"eta": float("inf")}, "eta"),
        ({"friction": -0.1}, "friction"),
        ({"G": float("nan")}, "G"),
        ({"obstacle": np.zeros((9, 6))}, "obstacle"),
        ({"obstacle": -np.ones((8, 6))}, "obstacle"),
        ({"fx": [["a"] * 6] * 8}, "fx"),
        ({"method": "banded"}, "method"),
    ],
)
def test_validation(kwargs, key):
    args = {"fx": np.zeros((8, 6)), "fy": np.zeros((9, 6)), "eta": 1.0}
    args.update(kwargs)
    fx, fy = args.pop("fx"), args.pop("fy")
    with pytest.raises(ConfigError) as e:
        flow.solve(fx, fy, **args)
    assert e.value.key == key


def test_binding_errors_are_config_errors():
    # the Rust side validates too (reached without the Python checks)
    from rustdrops import _rustdrops

    with pytest.raises(ConfigError) as e:
        _rustdrops.flow_solve(np.zeros((8, 6)), np.zeros((9, 6)), -1.0, 0.0, 0.0)
    assert e.value.key == "eta"
    with pytest.raises(ConfigError) as e:
        _rustdrops.flow_solve(np.zeros((8, 6)), np.zeros((8, 6)), 1.0, 0.0, 0.0)
    assert e.value.key == "fy"
    with pytest.raises(ConfigError) as e:
        _rustdrops.flow_solve(np.zeros((8, 6)), np.zeros((9, 6)), 1.0, 0.0, 0.0, method="x")
    assert e.value.key == "method"
