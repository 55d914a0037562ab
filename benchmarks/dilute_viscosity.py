"""Issue 11 item 9: a dilute emulsion's relative viscosity Q0/Q against area fraction under
flow = "stokes", beside the 2D equal-viscosity dilute limit 1 + 1.5 phi.

    python benchmarks/dilute_viscosity.py run  > benchmarks/results/dilute_viscosity.log
    python benchmarks/dilute_viscosity.py diag > benchmarks/results/dilute_viscosity_diag.log
    python benchmarks/dilute_viscosity.py resolution > benchmarks/results/dilute_viscosity_res.log
    python benchmarks/dilute_viscosity.py plot    # docs/figures/dilute_viscosity.png

`run` writes benchmarks/results/dilute_viscosity_runs.csv (one row per run: fractions,
Q0/Q - 1 over the steady window and its two halves) and dilute_viscosity_series.csv.gz (every
sample), and prints the tables and fits; `plot` reads the runs and diag CSVs. The share of the
droplets' lattice net force in Q - Q0 (benchmarks/droplet_net_force.py) is measured with
every sample (decompose()) and removed in the `corr` columns.

Scene: L = 128, Lx = 256, R = 8, d = 0.5, Pe = 100 (Pe d = 50), N droplets placed at random
(seeded) with centres in y in [R + 4, L - R - 4] and at least 2R + 4 apart; eta set for the
wall capillary number Ca = eta (4 Pe V / L) R / sigma (Simulation.derived()["Ca"]). Relaxed
t_relax at Pe = 0, then driven; Q = sum over rows of the x-mean of u_x (Simulation.velocity(),
the last solved flow), Q0 = the empty channel's at the same drive
(observables.empty_channel_profile), sampled every `every` time units, averaged over
t >= t_tr. The flow is solved every step (flow_every = 1, pinned: later builds derive
clamp(floor(eta / 50), 1, 8) by default). `diag`: one droplet against Ca, M, dt, L_sub;
`resolution`: the same droplet on a lattice twice as fine.

Fractions: nominal N pi R^2 / (L Lx); body = sum of the droplets' `area` (sites with
phi > phi0 / 2) / (L Lx); shear-weighted body = sum_k area_k w(y_k) / (L Lx) with
w(y) = 12 [(y - L/2)^2 + R_k^2 / 4] / L^2 (R_k^2 = area_k / pi). The last is the weight a
droplet's extra dissipation gets in a Poiseuille channel at fixed drive: the shear stress
tau(y) = G (L/2 - y) is fixed by the force balance, Q = int G (y - L/2)^2 / eta_loc(y) dy, so a
local viscosity eta (1 + c phi(y)) gives Q0/Q - 1 = c phi_w to first order (w averages to 1
across the channel; a droplet on the centreline, in no shear, adds almost nothing).
"""

from __future__ import annotations

import csv
import gzip
import math
import sys
import time
from pathlib import Path

import numpy as np
import rustdrops
from rustdrops.observables import empty_channel_profile

RES = Path(__file__).resolve().parent / "results"
FIG = Path(__file__).resolve().parent.parent / "docs" / "figures" / "dilute_viscosity.png"
RUNS_CSV = RES / "dilute_viscosity_runs.csv"
SERIES_CSV = RES / "dilute_viscosity_series.csv.gz"
DIAG_CSV = RES / "dilute_viscosity_diag.csv"
DIAG_SERIES_CSV = RES / "dilute_viscosity_diag_series.csv.gz"
RES_CSV = RES / "dilute_viscosity_resolution.csv"
RES_SERIES_CSV = RES / "dilute_viscosity_resolution_series.csv.gz"

L, LX, R, D, PE, XI, M = 128, 256, 8.0, 0.5, 100.0, 2.0, 0.1
T_RELAX, T_TR, T_SIM, EVERY = 2000.0, 6000.0, 30000.0, 250.0


def eta_for(ca: float, L: int = L, pe: float = PE, d: float = D, m: float = M) -> float:
    """eta giving the wall capillary number ca (Ca = 6 eta Pe d M R / (L^2 xi))."""
    return ca * L * L * XI / (6.0 * pe * d * m * R)


def place(n: int, seed: int, L: int = L, lx: int = LX, margin: float = 4.0,
          gap: float = 4.0) -> list[tuple[float, float]]:
    """n centres, uniform in x and in y in [R + margin, L - R - margin], >= 2R + gap apart
    (periodic in x)."""
    rng = np.random.default_rng(1000 + seed)
    out: list[tuple[float, float]] = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > 200000:
            raise RuntimeError(f"cannot place {n} droplets")
        x = float(rng.uniform(0, lx))
        y = float(rng.uniform(R + margin, L - R - margin))
        ok = True
        for (a, b) in out:
            dx = abs(x - a) % lx
            dx = min(dx, lx - dx)
            if dx * dx + (y - b) ** 2 < (2 * R + gap) ** 2:
                ok = False
                break
        if ok:
            out.append((round(x, 3), round(y, 3)))
    return out


def axis_ratio(o: dict) -> float:
    a, b, c = o["Ixx"], o["Ixy"], o["Iyy"]
    tr, det = a + c, a * c - b * b
    disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
    return math.sqrt((tr / 2 + disc) / max(tr / 2 - disc, 1e-300))


def fractions(rows: list[dict], L: int, lx: int) -> tuple[float, float]:
    """(body fraction, shear-weighted body fraction) of the droplets now."""
    area = np.array([r["area"] for r in rows], dtype=float)
    y = np.array([r["y"] for r in rows], dtype=float)
    w = 12.0 * ((y - L / 2) ** 2 + area / math.pi / 4) / L**2
    return float(area.sum() / (L * lx)), float((area * w).sum() / (L * lx))


def force_moments(s: rustdrops.Simulation) -> list[tuple[float, float, float]]:
    """Per droplet k, the moments of its x-force row sums S_k(y) = sum_x f_x,k about its body
    centre y_k: (M0, M1, M2) = sum_y S_k(y) (1, y - y_k, (y - y_k)^2), with the force
    f_k = -phi_k grad mu_k computed here in NumPy as the engine does (docs/hydrodynamics.md):
    on the droplet's own subdomain (x periodic inside it, mirrored y edges), the overlap term
    with h = sum_j phi_j^2 of the global grid, central differences."""
    cfg = s.config
    L, lx = cfg.L, cfg.Lx_
    h = s.h()
    rows = s.observe().to_pylist()
    out = []
    for k in range(s.n):
        p, (ox, oy) = s.box_field(k)
        ny, nx = p.shape
        hb = h[oy:oy + ny][:, (ox + np.arange(nx)) % lx]
        pad = np.pad(p, ((1, 1), (0, 0)), mode="edge")
        lap = pad[:-2] + pad[2:] + np.roll(p, 1, 1) + np.roll(p, -1, 1) - 4 * p
        mu = (cfg.alpha * p * (p * p - 3 * p + 2) - cfg.kappa * lap
              + 2 * cfg.eps * p * (hb - p * p))
        S = (-p * 0.5 * (np.roll(mu, -1, 1) - np.roll(mu, 1, 1))).sum(axis=1)
        dy = oy + np.arange(ny) + 0.5 - rows[k]["y"]
        out.append((float(S.sum()), float((S * dy).sum()), float((S * dy * dy).sum())))
    assert L >= 1
    return out


def decompose(s: rustdrops.Simulation, q0: float) -> dict:
    """The droplets' share of Q - Q0 from the k = 0 mode of the solve, in the continuum
    Green's function g(y) = y (L - y) / (2 eta) expanded about each centre y_k:
    Q - Q0 = sum_k [M0_k (g(y_k) - <g>) + M1_k g'(y_k) - M2_k / (2 eta)] / Lx
    (<g>: the domain-mean removal). Returns the three parts over Q0 and eta_dip, the
    intrinsic viscosity of the force dipoles, sum_k (-M1_k tau_k) / sum_k A_k tau_k^2 with
    tau_k = G (L/2 - y_k) the shear stress at the centre (-M1_k / (tau_k A_k) for one
    droplet)."""
    cfg = s.config
    L, lx, eta, G = cfg.L, cfg.Lx_, cfg.eta, float(s.derived()["G"])
    rows = s.observe().to_pylist()
    net = dip = quad = num = den = 0.0
    for (m0, m1, m2), r in zip(force_moments(s), rows, strict=True):
        y = r["y"]
        net += m0 * (y * (L - y) - L * L / 6.0) / (2 * eta)
        dip += m1 * (L - 2 * y) / (2 * eta)
        quad -= m2 / (2 * eta)
        tau = G * (L / 2 - y)
        num -= m1 * tau
        den += r["area"] * tau * tau
    return dict(dq_net=net / lx / q0, dq_dip=dip / lx / q0, dq_quad=quad / lx / q0,
                eta_dip=num / den if den > 0 else float("nan"))


def measure(cfg: rustdrops.Config, t_tr: float = T_TR, t_sim: float = T_SIM,
            every: float = EVERY) -> dict:
    s = rustdrops.Simulation(cfg)
    s.relax()
    q0 = float(empty_channel_profile(cfg).sum())
    ux, _ = s.velocity()
    q_start = float(ux.mean(axis=1).sum()) / q0  # Q/Q0 as the drive starts (circular droplets)
    rows = s.observe().to_pylist()
    y_start = np.array([r["y"] for r in rows])
    series = []
    t = 0.0
    while t < t_sim - 1e-9:
        s.advance(every)
        t = s.t
        ux, _ = s.velocity()
        q = float(ux.mean(axis=1).sum()) / q0
        rows = s.observe().to_pylist()
        fb, fw = fractions(rows, cfg.L, cfg.Lx_)
        ys = np.array([r["y"] for r in rows])
        dec = decompose(s, q0)
        series.append(dict(t=t, Q_rel=q, visc=1.0 / q - 1.0, phi_body=fb, phi_w=fw, **dec,
                           visc_corr=1.0 / (q - dec["dq_net"]) - 1.0,
                           ydev=float(np.mean(np.abs(ys - cfg.L / 2))),
                           dy_mean=float(np.mean(np.abs(ys - cfg.L / 2)
                                                 - np.abs(y_start - cfg.L / 2))),
                           ar=float(np.mean([axis_ratio(r) for r in rows]))))
    tt = np.array([r["t"] for r in series])
    win = tt >= t_tr
    mid = 0.5 * (t_tr + tt[-1])
    h1, h2 = win & (tt < mid), tt >= mid

    def avg(key: str, m: np.ndarray) -> float:
        return float(np.mean([r[key] for r, k in zip(series, m, strict=True) if k]))

    n = s.n
    out = dict(N=n, phi_nom=n * math.pi * cfg.R**2 / (cfg.L * cfg.Lx_), Ca=s.derived()["Ca"],
               eta=cfg.eta, q_start=q_start)
    for k in ("visc", "phi_body", "phi_w", "ydev", "dy_mean", "ar", "Q_rel", "dq_net", "dq_dip",
              "dq_quad", "eta_dip", "visc_corr"):
        out[k] = avg(k, win)
    out["visc_h1"], out["visc_h2"] = avg("visc", h1), avg("visc", h2)
    out["eta_dip_h1"], out["eta_dip_h2"] = avg("eta_dip", h1), avg("eta_dip", h2)
    out["visc_min"] = float(min(r["visc"] for r, k in zip(series, win, strict=True) if k))
    out["visc_max"] = float(max(r["visc"] for r, k in zip(series, win, strict=True) if k))
    return dict(summary=out, series=series)


def fit_through_origin(x: np.ndarray, y: np.ndarray, e: np.ndarray) -> tuple[float, float]:
    """Weighted slope of y = c x and its standard error (from the scatter when it exceeds
    the error bars: sqrt(chi2 / dof) inflation)."""
    w = 1.0 / np.maximum(e, 1e-12) ** 2
    c = float((w * x * y).sum() / (w * x * x).sum())
    se = math.sqrt(1.0 / (w * x * x).sum())
    if len(x) > 1:
        chi2 = float((w * (y - c * x) ** 2).sum()) / (len(x) - 1)
        se *= math.sqrt(max(chi2, 1.0))
    return c, se


def fit_line(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Unweighted y = a + c x: (a, c, se of c)."""
    A = np.vstack([np.ones_like(x), x]).T
    coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
    r = y - A @ coef
    s2 = float(r @ r) / max(len(x) - 2, 1)
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(coef[1]), math.sqrt(float(cov[1, 1]))


def cases() -> list[dict]:
    out = []
    for ca in (0.1, 0.03):
        for n in (1, 2, 4, 8, 12, 16):
            for seed in (0, 1, 2):
                out.append(dict(series="random", Ca=ca, N=n, seed=seed, L=L, Lx=LX))
    # one droplet at a chosen height: the intrinsic viscosity against lateral position
    for y in (14.0, 20.0, 28.0, 40.0, 52.0, 64.0):
        out.append(dict(series="single", Ca=0.1, N=1, seed=-1, L=L, Lx=LX, y0=y))
    # narrower channel, same Ca: confinement
    for n in (4, 9):
        for seed in (0, 1):
            out.append(dict(series="L96", Ca=0.1, N=n, seed=seed, L=96, Lx=192))
    # Cahn-Hilliard mobility halved at the same Ca and fluid speed (Pe doubled)
    out.append(dict(series="M/2", Ca=0.1, N=8, seed=0, L=L, Lx=LX, M=0.05))
    return out


def cases_diag() -> list[dict]:
    """One droplet at y0 = 28 (w ~ 0.6): the intrinsic viscosity against Ca, the Cahn-Hilliard
    mobility M (at the same Ca and fluid speed), dt and the subdomain size."""
    base = dict(series="diag", N=1, seed=-1, L=L, Lx=LX, y0=28.0)
    out = [dict(base, Ca=ca) for ca in (0.01, 0.03, 0.3)]
    out += [dict(base, Ca=0.03, y0=y0) for y0 in (14.0, 52.0, 64.0)]
    out += [dict(base, Ca=ca, M=m) for ca, m in ((0.1, 0.05), (0.1, 0.025), (0.03, 0.05))]
    out += [dict(base, Ca=0.1, dt=0.25), dict(base, Ca=0.1, L_sub=48)]
    return out


def cases_resolution() -> list[dict]:
    """One droplet at y0 = 7L/32 (28 of 128) in L = 64, Lx = 128 (R = 8, xi = 2) and the same
    scene on a lattice twice as fine (L = 128, Lx = 256, R = 16, xi = 4; same d, Pe, M, Ca:
    every time scale x4, so t_relax, t_tr, t_sim and the sampling x4; eta x4); and the fine
    lattice with xi = 2 (the Cahn number xi / R halved, the same times)."""
    out = []
    for ca in (0.1, 0.03):
        out.append(dict(series="res", Ca=ca, N=1, seed=-1, L=64, Lx=128, y0=14.0, scale=1))
        out.append(dict(series="res", Ca=ca, N=1, seed=-1, L=128, Lx=256, y0=28.0, R=16.0,
                        xi=4.0, scale=4))
    # the fine lattice with the interface as thin as the coarse one (Cahn number xi/R halved)
    out.append(dict(series="res", Ca=0.1, N=1, seed=-1, L=128, Lx=256, y0=28.0, R=16.0,
                    xi=2.0, scale=4))
    return out


def config_for(c: dict, flow: str = "stokes") -> rustdrops.Config:
    m = c.get("M", M)
    pe = PE * M / m
    if "y0" in c:
        centers = [(c["Lx"] / 2, c["y0"])]
    else:
        centers = place(c["N"], c["seed"], c["L"], c["Lx"])
    kw = {k: c[k] for k in ("dt", "L_sub") if k in c}
    r, xi, sc = c.get("R", R), c.get("xi", XI), c.get("scale", 1)
    eta = c["Ca"] * c["L"] ** 2 * xi / (6.0 * pe * D * m * r)
    return rustdrops.Config(L=c["L"], Lx=c["Lx"], R=r, xi=xi, d=D, M=m, Pe=pe, flow=flow,
                            eta=eta, centers=centers, t_relax=T_RELAX * sc, threads=1,
                            flow_every=1, **kw)


def control() -> None:
    """The imposed-flow model has no feedback: Q/Q0 = 1; and analyze's Q_rel agrees with the
    direct Q of a short stokes run."""
    import tempfile

    from rustdrops.observables import analyze

    c = dict(series="random", Ca=0.1, N=8, seed=0, L=L, Lx=LX)
    for flow in ("imposed", "stokes"):
        cfg = config_for(c, flow).replace(t_sim=3000, sample_every=250, overlap_every=0,
                                          snapshot_every=0)
        with tempfile.TemporaryDirectory() as tmp:
            rustdrops.run(cfg, tmp)
            r = analyze(tmp, t_eq=0.0, max_neighbour_frames=5)
        s = rustdrops.Simulation(cfg)
        s.relax()
        q0 = float(empty_channel_profile(cfg).sum())
        qs = []
        for _ in range(12):
            s.advance(250)
            qs.append(float(s.velocity()[0].mean(axis=1).sum()) / q0)
        print(f"control {flow:8s} N = 8, 3000 time units: analyze Q_rel = {r['Q_rel']:.15f}, "
              f"direct mean Q/Q0 (t = 250..3000) = {np.mean(qs):.15f}, "
              f"max|Q/Q0 - 1| = {np.max(np.abs(np.array(qs) - 1)):.3e}", flush=True)


def main_run(diag: bool | str = False) -> None:
    RES.mkdir(exist_ok=True)
    t0 = time.time()
    if not diag:
        control()
    fields = ["series", "Ca_target", "seed", "y0", "L", "Lx", "M", "dt", "L_sub", "N", "Ca",
              "eta", "phi_nom", "phi_body", "phi_w", "visc", "visc_h1", "visc_h2", "visc_min",
              "visc_max", "Q_rel", "ydev", "dy_mean", "ar", "q_start", "dq_net", "dq_dip",
              "dq_quad", "eta_dip", "eta_dip_h1", "eta_dip_h2", "visc_corr", "wall_s"]
    runs_csv, series_csv = {False: (RUNS_CSV, SERIES_CSV), True: (DIAG_CSV, DIAG_SERIES_CSV),
                            "res": (RES_CSV, RES_SERIES_CSV)}[diag]
    todo = {False: cases, True: cases_diag, "res": cases_resolution}[diag]()
    with open(runs_csv, "w", newline="") as fr, gzip.open(series_csv, "wt", newline="") as fs:
        wr = csv.DictWriter(fr, fieldnames=fields)
        wr.writeheader()
        ws = csv.writer(fs)
        ws.writerow(["run", "t", "Q_rel", "visc", "phi_body", "phi_w", "ydev", "dy_mean", "ar",
                     "dq_net", "dq_dip", "dq_quad", "eta_dip"])
        for i, c in enumerate(todo):
            t1 = time.time()
            sc = c.get("scale", 1)
            res = measure(config_for(c), T_TR * sc, T_SIM * sc, EVERY * sc)
            s = res["summary"]
            row = dict(series=c["series"], Ca_target=c["Ca"], seed=c["seed"],
                       y0=c.get("y0", ""), L=c["L"], Lx=c["Lx"], M=c.get("M", M),
                       dt=c.get("dt", ""), L_sub=c.get("L_sub", ""), **s,
                       wall_s=round(time.time() - t1, 1))
            wr.writerow(row)
            fr.flush()
            for r in res["series"]:
                ws.writerow([i, r["t"], f"{r['Q_rel']:.10f}", f"{r['visc']:.8e}",
                             f"{r['phi_body']:.6f}", f"{r['phi_w']:.6f}", f"{r['ydev']:.4f}",
                             f"{r['dy_mean']:.5f}", f"{r['ar']:.5f}", f"{r['dq_net']:.5e}",
                             f"{r['dq_dip']:.5e}", f"{r['dq_quad']:.5e}",
                             f"{r['eta_dip']:.5f}"])
            fs.flush()
            print(f"{i:3d} {c['series']:6s} Ca {s['Ca']:.3f} N {s['N']:2d} seed {c['seed']:2d} "
                  f"phi_nom {s['phi_nom']:.4f} body {s['phi_body']:.4f} w {s['phi_w']:.4f} "
                  f"Q0/Q-1 {s['visc']:.5f} (halves {s['visc_h1']:.5f} {s['visc_h2']:.5f}) "
                  f"ratio/phi_w {s['visc'] / s['phi_w']:.3f} ar {s['ar']:.3f} "
                  f"ydev {s['ydev']:.2f} dy {s['dy_mean']:+.3f} start-1 {s['q_start'] - 1:+.1e} "
                  f"dQ/Q0 net {s['dq_net']:+.2e} dip {s['dq_dip']:+.2e} quad {s['dq_quad']:+.1e} "
                  f"eta_dip {s['eta_dip']:.3f} corr {s['visc_corr']:.5f} {row['wall_s']} s",
                  flush=True)
    print(f"total wall time {time.time() - t0:.0f} s")
    if diag == "res":
        report_res()
    elif diag:
        report_diag()
    else:
        report()


def load_runs(path: Path = RUNS_CSV) -> list[dict]:
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k, v in r.items():
            if k != "series" and v != "":
                r[k] = float(v)
    return rows


def _ms(a: np.ndarray, fmt: str = ".4g") -> str:
    se = a.std(ddof=1) / math.sqrt(len(a)) if len(a) > 1 else float("nan")
    return f"{a.mean():{fmt}} +- {se:.2g}"


def report() -> None:
    rows = load_runs()
    print(f"\nsteady window t >= {T_TR:g} of {T_SIM:g}; 'corr' = Q0/Q - 1 with the droplets' "
          "net-force share dQ_net removed (Q0 / (Q - dQ_net) - 1); eta_dip = the force dipoles' "
          "intrinsic viscosity (decompose())")
    for ca in (0.1, 0.03):
        sel = [r for r in rows if r["series"] == "random" and r["Ca_target"] == ca]
        if not sel:
            continue
        print(f"\nrandom placements, L = {L}, Lx = {LX}, Ca = {sel[0]['Ca']:.3f} "
              f"(eta = {sel[0]['eta']:.3g}); mean over 3 seeds +- their standard error")
        print("| N | phi_nom | phi_body | phi_w | Q0/Q - 1 | /phi_body | /phi_w | "
              "dQ_net/Q0 | corr/phi_w | eta_dip | axis ratio | mean change of abs(y - L/2) |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for n in sorted({int(r["N"]) for r in sel}):
            g = [r for r in sel if int(r["N"]) == n]

            def col(k: str, g: list[dict] = g) -> np.ndarray:
                return np.array([r[k] for r in g])
            v = col("visc")
            print(f"| {n} | {g[0]['phi_nom']:.4f} | {col('phi_body').mean():.4f} | "
                  f"{col('phi_w').mean():.4f} | {_ms(v)} | {_ms(v / col('phi_body'), '.3f')} | "
                  f"{_ms(v / col('phi_w'), '.3f')} | {_ms(col('dq_net'), '.2e')} | "
                  f"{_ms(col('visc_corr') / col('phi_w'), '.3f')} | "
                  f"{_ms(col('eta_dip'), '.3f')} | {col('ar').mean():.3f} | "
                  f"{col('dy_mean').mean():+.2f} |")
        x_b = np.array([r["phi_body"] for r in sel])
        x_w = np.array([r["phi_w"] for r in sel])
        x_n = np.array([r["phi_nom"] for r in sel])
        small = x_n <= 0.05
        for lab, key in (("Q0/Q - 1", "visc"), ("corr", "visc_corr")):
            y = np.array([r[key] for r in sel])
            e = np.array([max(abs(r["visc_h1"] - r["visc_h2"]) / 2, 1e-6) for r in sel])
            for name, x in (("nominal", x_n), ("body", x_b), ("shear-weighted body", x_w)):
                c, se = fit_through_origin(x, y, e)
                a, c2, se2 = fit_line(x, y)
                c3, se3 = fit_through_origin(x[small], y[small], e[small])
                print(f"  {lab:8s} slope vs {name:20s}: through 0: {c:.3f} +- {se:.3f}; "
                      f"(phi_nom <= 0.05 only: {c3:.3f} +- {se3:.3f}); "
                      f"free line: intercept {a:+.2e}, slope {c2:.3f} +- {se2:.3f}")
    for ser, title in (("single", "one droplet at height y0 (Ca = 0.1, L = 128, Lx = 256)"),
                       ("L96", "L = 96, Lx = 192, Ca = 0.1"),
                       ("M/2", "mobility M = 0.05 (Pe = 200: same fluid speed), Ca = 0.1")):
        sel = [r for r in rows if r["series"] == ser]
        if sel:
            print(f"\n{title}")
            _table(sel, ser == "single")
    print(f"\nwall time of the runs: {sum(r['wall_s'] for r in rows):.0f} s")


def _table(sel: list[dict], by_y0: bool) -> None:
    print("| N | seed / y0 | Ca | M | dt | L_sub | phi_body | phi_w | Q0/Q - 1 | halves | /phi_w | "
          "dQ_net/Q0 | corr/phi_w | eta_dip (halves) | axis ratio | change of abs(y - L/2) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in sel:
        tag = f"y0 = {r['y0']:g}" if by_y0 else f"seed {int(r['seed'])}"
        dt = "" if r.get("dt", "") == "" else f"{r['dt']:g}"
        ls = "" if r.get("L_sub", "") == "" else f"{int(r['L_sub'])}"
        print(f"| {int(r['N'])} | {tag} | {r['Ca']:.3f} | {r['M']:g} | {dt} | {ls} | "
              f"{r['phi_body']:.5f} | {r['phi_w']:.5f} | {r['visc']:.3e} | "
              f"{r['visc_h1']:.3e} / {r['visc_h2']:.3e} | {r['visc'] / r['phi_w']:.3f} | "
              f"{r['dq_net']:+.2e} | {r['visc_corr'] / r['phi_w']:.3f} | {r['eta_dip']:.3f} "
              f"({r['eta_dip_h1']:.3f} / {r['eta_dip_h2']:.3f}) | {r['ar']:.3f} | "
              f"{r['dy_mean']:+.2f} |")


def report_diag() -> None:
    rows = load_runs(RUNS_CSV)
    ref = [r for r in rows if r["series"] == "single" and r["y0"] in (14.0, 28.0, 52.0, 64.0)]
    diag = load_runs(DIAG_CSV)
    print("\none droplet, L = 128, Lx = 256: Ca, mobility M (Pe = 10 / M: the same fluid "
          "speed), dt, L_sub (blank: default dt = 0.5, L_sub = 36); the first rows are the "
          "Ca = 0.1 runs of the main study")
    _table(ref + diag, True)
    print(f"\nwall time of the diag runs: {sum(r['wall_s'] for r in diag):.0f} s")


def report_res() -> None:
    rows = load_runs(RES_CSV)
    print("\none droplet at y0 = 7L/32: L = 64 (R = 8, xi = 2) against the same scene on a "
          "lattice twice as fine (L = 128, R = 16, xi = 4; times x4)")
    _table(rows, True)
    print(f"\nwall time of the resolution runs: {sum(r['wall_s'] for r in rows):.0f} s")


def plot() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = load_runs()
    diag = load_runs(DIAG_CSV) if DIAG_CSV.is_file() else []
    fig, ax = plt.subplots(1, 4, figsize=(17, 4))
    for ca, mk, col in ((0.1, "o", "C0"), (0.03, "s", "C1")):
        sel = [r for r in rows if r["series"] == "random" and r["Ca_target"] == ca]
        if not sel:
            continue
        xb = np.array([r["phi_body"] for r in sel])
        xw = np.array([r["phi_w"] for r in sel])
        y = np.array([r["visc"] for r in sel])
        yc = np.array([r["visc_corr"] for r in sel])
        e = np.array([abs(r["visc_h1"] - r["visc_h2"]) / 2 for r in sel])
        ax[0].errorbar(xb, y, yerr=e, fmt=mk, ms=4, color=col, label=f"Ca = {ca:g}")
        ax[1].errorbar(xw, y, yerr=e, fmt=mk, ms=4, mfc="none", color=col,
                       label=f"Ca = {ca:g}, raw")
        ax[1].errorbar(xw, yc, yerr=e, fmt=mk, ms=4, color=col,
                       label=f"Ca = {ca:g}, net-force share removed")
    for a, lab in ((ax[0], "body area fraction phi_body"),
                   (ax[1], "shear-weighted body fraction phi_w")):
        xm = a.get_xlim()[1]
        a.plot([0, xm], [0, 1.5 * xm], "k--", lw=1, label="1.5 phi (2D, equal viscosity)")
        a.set_xlabel(lab)
        a.set_ylabel("Q0/Q - 1")
        a.legend(fontsize=7)
    for ca, ser, mk in ((0.1, rows, "o-"), (0.03, diag, "s-")):
        sel = sorted([r for r in ser if r["series"] in ("single", "diag") and r["Ca_target"] == ca
                      and r["M"] == M and r.get("dt", "") == "" and r.get("L_sub", "") == ""
                      and r["y0"] < 60], key=lambda r: r["y0"])
        if sel:
            ax[2].plot([r["y0"] for r in sel], [r["eta_dip"] for r in sel], mk,
                       label=f"force-dipole [eta], one droplet, Ca = {ca:g}")
    ax[2].axhline(1.5, color="k", ls="--", lw=1)
    ax[2].set_xlabel("centre height y0 (L = 128; wall at 0, centreline 64)")
    ax[2].set_ylabel("intrinsic viscosity")
    ax[2].legend(fontsize=7)
    pts = [r for r in rows + diag if r["series"] in ("single", "diag") and r["y0"] == 28.0
           and r.get("dt", "") == "" and r.get("L_sub", "") == ""]
    for m, mk in ((0.1, "o"), (0.05, "s"), (0.025, "^")):
        sel = sorted([r for r in pts if r["M"] == m], key=lambda r: r["eta"])
        ax[3].plot([r["M"] * r["eta"] for r in sel], [r["eta_dip"] for r in sel], mk + "-",
                   label=f"M = {m:g} (" + ", ".join(f"Ca {r['Ca']:.2g}" for r in sel) + ")")
    ax[3].axhline(1.5, color="k", ls="--", lw=1)
    ax[3].set_xscale("log")
    ax[3].set_xticks([0.1, 0.3, 1, 3], ["0.1", "0.3", "1", "3"])
    ax[3].minorticks_off()
    ax[3].set_xlabel("M eta (Cahn-Hilliard diffusion length squared)")
    ax[3].set_ylabel("force-dipole [eta], one droplet at y0 = 28")
    ax[3].legend(fontsize=7)
    fig.suptitle("dilute emulsion under flow = stokes, L = 128, Lx = 256, R = 8, Pe d = 50 "
                 "(python benchmarks/dilute_viscosity.py plot)", fontsize=9)
    fig.tight_layout()
    fig.savefig(FIG, dpi=80)
    print(FIG, FIG.stat().st_size, "bytes")


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else "run"
    if cmd == "run":
        main_run()
    elif cmd == "diag":
        main_run(diag=True)
    elif cmd == "report-diag":
        report_diag()
    elif cmd == "resolution":
        main_run(diag="res")
    elif cmd == "report":
        report()
    elif cmd == "plot":
        plot()
    elif cmd == "quick":
        c = dict(series="random", Ca=float(sys.argv[2]), N=int(sys.argv[3]), seed=0, L=L,
                 Lx=LX)
        t1 = time.time()
        res = measure(config_for(c), t_tr=float(sys.argv[4]), t_sim=float(sys.argv[5]),
                      every=500)
        for r in res["series"]:
            print(f"t {r['t']:7.0f} Q0/Q-1 {r['visc']:.5f} phi_w {r['phi_w']:.4f} "
                  f"ratio {r['visc'] / r['phi_w']:.3f} ar {r['ar']:.4f} "
                  f"dy {r['dy_mean']:+.3f}")
        print(res["summary"], f"{time.time() - t1:.1f} s")
    else:
        raise SystemExit(f"unknown command {cmd}")
