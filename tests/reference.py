"""A plain full-grid NumPy implementation of the paper's equations (one L x Lx array per droplet,
forward Euler, 5-point Laplacians, central advection, periodic x, neutral-wetting no-flux walls),
written independently of the engine to check it."""

from __future__ import annotations

import numpy as np

PHI0 = 2.0


def lap(a: np.ndarray) -> np.ndarray:
    """5-point Laplacian, periodic in x (axis -1), mirror ghosts at the walls (axis -2)."""
    up = np.concatenate([a[..., :1, :], a[..., :-1, :]], axis=-2)   # a[y-1], mirror at y=0
    dn = np.concatenate([a[..., 1:, :], a[..., -1:, :]], axis=-2)   # a[y+1], mirror at y=L
    return up + dn + np.roll(a, 1, -1) + np.roll(a, -1, -1) - 4 * a


def ddx(a: np.ndarray) -> np.ndarray:
    return 0.5 * (np.roll(a, -1, -1) - np.roll(a, 1, -1))


class Reference:
    def __init__(self, phi: np.ndarray, *, d: float, Pe: float, eps: float = 0.05,
                 M: float = 0.1, xi: float = 2.0, dt: float = 0.5,
                 dynamics: str = "cahn-hilliard", area: str = "none", mu_area: float = 0.0,
                 R: float = 8.0) -> None:
        self.phi = phi.astype(np.float64).copy()   # (N, L, Lx)
        self.alpha = eps / d
        self.kappa = self.alpha * xi**2 / 2
        self.eps, self.M, self.dt = eps, M, dt
        L = phi.shape[1]
        y = np.arange(L) + 0.5
        vmax = Pe * M * eps / L
        self.v = (4 * vmax * y * (L - y) / L**2)[:, None]
        self.dynamics, self.area, self.mu_area = dynamics, area, mu_area
        self.a0 = np.pi * R**2

    def mu(self) -> np.ndarray:
        p = self.phi
        return self.mu_of(p, (p * p).sum(axis=0))

    def mu_of(self, p: np.ndarray, h: np.ndarray) -> np.ndarray:
        """Chemical potential of the field(s) p (one droplet or all) given h = sum phi^2."""
        return (self.alpha * (p**3 - 1.5 * PHI0 * p**2 + 0.5 * PHI0**2 * p)
                - self.kappa * lap(p) + 2 * self.eps * p * (h - p * p))

    def rhs(self) -> np.ndarray:
        p = self.phi
        mu = self.mu()
        adv = -self.v * ddx(p)
        if self.dynamics == "cahn-hilliard":
            return adv + self.M * lap(mu)
        a = np.zeros_like(p)
        if self.area == "penalty":
            A = (p * p).sum(axis=(1, 2)) / PHI0**2
            delta = 1 - A / self.a0
            a = (-4 * self.mu_area * delta / (self.a0 * PHI0**2))[:, None, None] * p
        elif self.area == "lagrange":
            g = (p * (PHI0 - p)) ** 2
            flat = g.sum(axis=(1, 2)) <= 1e-300       # sharp disc: spread uniformly
            g[flat] = 1.0
            lam = (adv.sum(axis=(1, 2)) / self.M - mu.sum(axis=(1, 2))) / g.sum(axis=(1, 2))
            a = lam[:, None, None] * g
        return adv - self.M * (mu + a)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.phi = self.phi + self.dt * self.rhs()

    def step_per_droplet(self, n: int = 1) -> None:
        """The same Cahn-Hilliard Euler step (same bits as :meth:`step`), written as a loop over
        droplets with one (L, Lx) array each: the NumPy baseline of ``rustdrops bench``
        (benchmarks/numpy_baseline.py), memory O(L Lx) per temporary instead of O(N L Lx)."""
        if self.dynamics != "cahn-hilliard":
            raise NotImplementedError("step_per_droplet: Cahn-Hilliard only")
        for _ in range(n):
            h = (self.phi * self.phi).sum(axis=0)
            new = np.empty_like(self.phi)
            for i, p in enumerate(self.phi):
                adv = -self.v * ddx(p)
                new[i] = p + self.dt * (adv + self.M * lap(self.mu_of(p, h)))
            self.phi = new


def disc_fields(centers: list[tuple[float, float]], L: int, Lx: int, R: float) -> np.ndarray:
    """Sharp discs as the engine builds them (no wrap needed for centres away from the seam)."""
    y, x = np.mgrid[0:L, 0:Lx] + 0.5
    out = np.zeros((len(centers), L, Lx))
    for i, (cx, cy) in enumerate(centers):
        dx = (x - cx + Lx / 2) % Lx - Lx / 2
        out[i] = np.where(dx**2 + (y - cy) ** 2 < R * R, PHI0, 0.0)
    return out
