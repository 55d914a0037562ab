"""Issue 12, lever 8: the spatial error of the paper's numerics itself. The same continuum
scene at twice the resolution (xi = 4 sites, R = 16, L = 256) is the reference against which
both the paper's numerics and the candidate "fast" numerics (9pt Laplacian near its own dt
bound, lever 3) of the L = 128 scene are judged.

    python benchmarks/lever8_resolution.py --d 3 0.5 0.05 --seeds 0 1 --relax 5000 --T 8000 \
        --fine9-seeds 0 --out benchmarks/results > benchmarks/results/lever8_resolution.log 2>&1 &

Scaling (every length doubled in lattice units, the time scale kept). The free energy per
area f = alpha/4 phi^2 (phi - phi0)^2 + kappa/2 |grad phi|^2 + eps sum_{i<j} phi_i^2 phi_j^2
with alpha = eps/d, kappa = alpha xi^2/2, and CH dynamics d phi/dt + v.grad phi = M lap mu.
With x' = 2x, alpha and eps unchanged and xi' = 2 xi (kappa' = 4 kappa, lap' = lap/4),
mu' = alpha(...) - kappa' lap' phi + 2 eps phi (h - phi^2) is the same function of the
continuum state; M' lap' = M lap needs M' = 4 M. Then V' = M' eps / L' = 2 V: every speed in
sites per unit time doubles, as every length does, so d, eps, Pe = vmax/V and every time
(relax, window, sample interval) are unchanged, and the packing (pf L^2 / pi R^2 = 55
droplets) is the same. So

* coarse: Config(L=128, R=8, xi=2, M=0.1, the automatic box L_sub = 32), the paper's numerics
  (5pt, Table S1 dt: 0.125 / 0.5 / 1 at d = 0.05 / 0.5 / 3), and "fast" (9pt at dt 0.25 / 2 /
  5, 0.87 / 0.89 / 0.81 of the 9pt bound);
* fine: Config(L=256, R=16, xi=4, M=0.4, L_sub = 2 x 32), 5pt at its engine default dt
  (cfg.dt_ = 1/128 / 1/16 / 1/4, 0.83 / 0.70 / 0.60 of its bound: 16x / 8x / 4x the paper's
  steps on 4x the sites), and "fine_9pt" (9pt at its own default dt, 1/64 / 1/8 / 1/2: the
  fine reference's own stencil error; at the seeds of ``--fine9-seeds``, default the first).

The observables are scale-free: <V_par>/Pe is the mean x-displacement per time over
cfg.V * cfg.Pe (vmax, in the run's own sites); body area sum phi^2/phi0^2 and area_sites
(phi > phi0/2) over pi R^2 (sites scale by 4, R^2 by 4); the axis ratio sqrt(lmax/lmin) of the
body moments; gamma2 (excess kurtosis, scale-invariant) and Psi' (Delaunay bonds, cutoffs
4R and R/2) unchanged. The script checks each scaling identity it relies on (V, vmax,
alpha, kappa, N, dt below the bound) and stops otherwise.

Same continuum state. For every d and seed the coarse scene (packing 0.67, the paper's
numerics) is relaxed ``--relax`` time units (state A), then ``--refine-relax`` units more
(state B, the start of the coarse runs). The fine state is A upsampled 2x per box: each
box of h x w sites at origin (ox, oy) becomes 2h x 2w at (2 ox, 2 oy) (``load_fields`` takes
any state of the right droplet count and box shape, with its box origins, so the fine state is
the fine scene's own ``state_bytes`` header followed by the upsampled boxes). The
interpolation is band-limited: trigonometric in x (the box wraps in x) and of the even
(mirror) extension in y (the box's closed y edges), evaluated at the fine sites, which sit at
coarse-site coordinates k/2 - 1/4; it keeps every droplet's mass exactly (x4) and, since xi
doubles with the grid, turns the coarse tanh profile into the fine one up to interpolation and
coarse discretisation error. The fine scene then relaxes the same ``--refine-relax`` units
with the flow off (so both start at the same continuum time) and all runs run ``--T`` units
with the flow on, sampled every 10. Observables (lever3's ``observables``) over the steady half
t >= T/2; errors are against the fine run at the same seed (relative for <V_par>/Pe, body,
area_sites; differences for the rest). Interpolation diagnostics per seed: min / max phi and
mass before and after upsampling, body area at rest of coarse B, fine upsampled and fine
relaxed.

Cost: steps x boxes x box sites (site-updates) per unit and wall seconds per unit of the
window (the coarse runs 1 thread, the fine ones ``--fine-threads``; shared machine, noisy). A
20-unit timing of each fine setting per d is printed first with the estimated total.
Rows go to ``<tag>.csv`` as each run finishes; the table to ``<tag>.txt``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import struct
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import rustdrops

# the run and the observables are lever 3's, unchanged (as lever4_boxes.py uses them)
sys.path.insert(0, str(Path(__file__).resolve().parent))
from lever3_9pt import (  # noqa: E402
    KEYS_ABS,
    KEYS_REL,
    body_areas,
    fmt,
    observables,
    run_window,
)

PHI0 = 2.0
PED = 3.2
EVERY = 10
COARSE = dict(L=128, packing_fraction=0.67, t_relax=0.0)
# lever 3's candidate fast numerics: 9pt at dt ~0.8-0.9 of its bound, per d
FAST_DT = {0.05: 0.25, 0.5: 2.0, 3.0: 5.0}


# ----------------------------------------------------------------------------- configs
def coarse_cfg(d: float, seed: int, **kw: Any) -> rustdrops.Config:
    return rustdrops.Config(**COARSE, d=d, Pe=PED / d, seed=seed, threads=1, **kw)


def fine_cfg(d: float, seed: int, l_sub: int, threads: int, **kw: Any) -> rustdrops.Config:
    return rustdrops.Config(L=256, R=16.0, xi=4.0, M=0.4, L_sub=l_sub, packing_fraction=0.67,
                            t_relax=0.0, d=d, Pe=PED / d, seed=seed, threads=threads, **kw)


def check_scaling(c: rustdrops.Config, f: rustdrops.Config) -> None:
    """The identities of the docstring, on the resolved configs."""
    checks = {
        "V' = 2V": math.isclose(f.V, 2 * c.V, rel_tol=1e-12),
        "vmax' = 2vmax": math.isclose(f.vmax, 2 * c.vmax, rel_tol=1e-12),
        "alpha' = alpha": math.isclose(f.alpha, c.alpha, rel_tol=1e-12),
        "kappa' = 4kappa": math.isclose(f.kappa, 4 * c.kappa, rel_tol=1e-12),
        "N' = N": f.n_droplets == c.n_droplets,
        "L_sub' = 2L_sub": f.L_sub_ == 2 * c.L_sub_,
        "dt' <= bound'": f.dt_ <= float(f.derived["dt_bound"]),
    }
    bad = [k for k, ok in checks.items() if not ok]
    if bad:
        raise SystemExit(f"scaling check failed: {bad}")


# ----------------------------------------------------------------------------- upsampling
def _trig_matrix(n: int, x: np.ndarray) -> np.ndarray:
    """(len(x), n): the trigonometric interpolant of n periodic samples at 0..n-1, evaluated
    at x (the Nyquist mode of even n as cos, so the result is real)."""
    m = np.fft.fftfreq(n, 1.0 / n)
    dx = x[:, None] - np.arange(n)[None, :]
    return np.cos(2 * np.pi * m[None, None, :] * dx[:, :, None] / n).sum(axis=2) / n


def periodic_up2(n: int) -> np.ndarray:
    """(2n, n): periodic samples at coarse sites 0..n-1 to the fine sites k/2 - 1/4."""
    return _trig_matrix(n, np.arange(2 * n) / 2.0 - 0.25)


def mirror_up2(n: int) -> np.ndarray:
    """(2n, n): the same for mirror (closed) edges: the trigonometric interpolant of the even
    extension [a, a reversed] (period 2n), at the first 2n fine sites."""
    p = _trig_matrix(2 * n, np.arange(2 * n) / 2.0 - 0.25)
    return p[:, :n] + p[:, n:][:, ::-1]


def upsample_box(f: np.ndarray) -> np.ndarray:
    """(h, w) box field (rows = y, mirror edges; columns = x, wrapped) -> (2h, 2w)."""
    h, w = f.shape
    return mirror_up2(h) @ f @ periodic_up2(w).T


def upsampled_state(coarse: rustdrops.Simulation, fine: rustdrops.Simulation
                    ) -> tuple[bytes, dict[str, float]]:
    """The fine scene's state bytes with every box replaced by the coarse box upsampled 2x
    (origin doubled). Layout (crates/rustdrops-core/src/sim.rs ``to_bytes``): header, then per
    box ox (i64 LE), oy (i64 LE), frozen (u8), h*w f64 LE row-major; then the flow provider's
    state (empty for the imposed flow: checked)."""
    raw = fine.state_bytes()
    n = fine.n
    h, w = fine.box_shape
    ch, cw = coarse.box_shape
    if (h, w) != (2 * ch, 2 * cw) or n != coarse.n:
        raise SystemExit(f"fine box {h}x{w}, coarse {ch}x{cw}; N {n} vs {coarse.n}")
    rec = 17 + 8 * h * w
    hdr = len(raw) - n * rec
    for i in (0, n - 1):  # the header length is right iff the box origins read back
        ox, oy = struct.unpack_from("<qq", raw, hdr + i * rec)
        if (ox, oy) != tuple(fine.box_field(i)[1]):
            raise SystemExit("state layout not as expected (flow state present?)")
    out = bytearray(raw[:hdr])
    mass_err, pmin, pmax, cmin, cmax = 0.0, math.inf, -math.inf, math.inf, -math.inf
    for i in range(n):
        f, (ox, oy) = coarse.box_field(i)
        g = upsample_box(f)
        mass_err = max(mass_err, abs(g.sum() / (4 * f.sum()) - 1.0))
        pmin, pmax = min(pmin, float(g.min())), max(pmax, float(g.max()))
        cmin, cmax = min(cmin, float(f.min())), max(cmax, float(f.max()))
        out += struct.pack("<qqB", 2 * ox, 2 * oy, 0)
        out += np.ascontiguousarray(g, dtype="<f8").tobytes()
    return bytes(out), dict(up_mass_err=mass_err, up_phi_min=pmin, up_phi_max=pmax,
                            coarse_phi_min=cmin, coarse_phi_max=cmax)


# ----------------------------------------------------------------------------- runs
def errors(row: dict[str, Any], ref: dict[str, Any]) -> dict[str, float]:
    e: dict[str, float] = {}
    for k in KEYS_REL:
        e[f"err_{k}"] = (row[k] - ref[k]) / ref[k]
    for k in KEYS_ABS:
        e[f"diff_{k}"] = row[k] - ref[k]
    return e


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, restval="")
        w.writeheader()
        w.writerows(rows)


def time_units(cfg: rustdrops.Config, t: float) -> float:
    """Wall seconds per time unit of relaxing ``t`` units from the constructor's state."""
    sim = rustdrops.Simulation(cfg)
    t0 = time.perf_counter()
    sim.relax(t)
    return (time.perf_counter() - t0) / t


# ----------------------------------------------------------------------------- main
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--d", type=float, nargs="+", default=[3.0, 0.5, 0.05])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--relax", type=float, default=5000.0)
    ap.add_argument("--refine-relax", type=float, default=200.0,
                    help="flow-off relaxation of both scenes after upsampling")
    ap.add_argument("--T", type=int, default=4000)
    ap.add_argument("--chunk", type=int, default=20)
    ap.add_argument("--fine-threads", type=int, default=2)
    ap.add_argument("--fine9-seeds", type=int, nargs="*", default=None,
                    help="seeds of the fine 9pt check (default: the first seed; none: skip)")
    ap.add_argument("--estimate-only", action="store_true")
    ap.add_argument("--tag", default="lever8_resolution")
    ap.add_argument("--advection", default="central2",
                    help="advection scheme of every run (central4: the 4th-order check of the "
                    "<V_par> error; use with its own --tag)")
    args = ap.parse_args()
    fine9 = set(args.seeds[:1] if args.fine9_seeds is None else args.fine9_seeds)
    args.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    print("load average start:", os.getloadavg(), flush=True)

    # cost estimate: 20 units of each fine setting (and the coarse paper) per d
    total = 0.0
    for d in args.d:
        c = coarse_cfg(d, 0)
        f = fine_cfg(d, 0, 2 * c.L_sub_, args.fine_threads)
        check_scaling(c, f)
        s_f = time_units(f, 20.0)
        s_f9 = time_units(f.replace(laplacian="9pt"), 20.0)
        s_c = time_units(c, 200.0)
        s_fast = time_units(c.replace(laplacian="9pt", dt=FAST_DT[d]), 200.0)
        per_seed = ((args.relax + 2 * args.refine_relax) * s_c
                    + args.refine_relax * s_f
                    + args.T * (s_f + s_c + s_fast))
        total += per_seed * len(args.seeds) + args.T * s_f9 * len(fine9 & set(args.seeds))
        print(f"estimate d={d}: fine dt {f.dt_} ({f.dt_ / f.derived['dt_bound']:.2f} of bound) "
              f"{s_f * 1e3:.3g} ms/unit, fine 9pt dt "
              f"{f.replace(laplacian='9pt').dt_} {s_f9 * 1e3:.3g} ms/unit, coarse paper "
              f"{s_c * 1e3:.3g}, fast {s_fast * 1e3:.3g} ms/unit -> {per_seed / 60:.1f} min "
              f"per seed, + {args.T * s_f9 / 60:.1f} min per fine 9pt (+ observables)", flush=True)
    print(f"estimate total: {total / 60:.1f} min for seeds {args.seeds}, T {args.T}, relax "
          f"{args.relax:g}", flush=True)
    if args.estimate_only:
        return

    rows: list[dict[str, Any]] = []
    csv_path = args.out / f"{args.tag}.csv"
    for d in args.d:
        for s in args.seeds:
            c = coarse_cfg(d, s)
            f = fine_cfg(d, s, 2 * c.L_sub_, args.fine_threads)
            check_scaling(c, f)
            sim = rustdrops.Simulation(c)
            t0 = time.perf_counter()
            sim.relax(args.relax)
            fine0 = rustdrops.Simulation(f)
            up, diag = upsampled_state(sim, fine0)
            sim_origin = [sim.box_field(i)[1] for i in range(sim.n)]
            sim.relax(args.refine_relax)
            state_c = sim.state_bytes()
            body_c = float(body_areas(sim).mean() / (math.pi * c.R**2))
            fine0.load_fields(up)
            if any(tuple(fine0.box_field(i)[1]) != tuple(2 * v for v in sim_origin[i])
                   for i in range(sim.n)):
                raise SystemExit("fine box origins are not twice the coarse ones")
            body_up = float(body_areas(fine0).mean() / (math.pi * f.R**2))
            t1 = time.perf_counter()
            fine0.relax(args.refine_relax)
            t_fine_relax = time.perf_counter() - t1
            state_f = fine0.state_bytes()
            body_f = float(body_areas(fine0).mean() / (math.pi * f.R**2))
            pmin_f = min(float(fine0.box_field(i)[0].min()) for i in range(fine0.n))
            diag.update(body_rest_coarse=body_c, body_rest_up=body_up, body_rest_fine=body_f,
                        fine_relaxed_phi_min=pmin_f)
            print(f"d={d} seed={s}: states in {time.perf_counter() - t0:.1f} s (fine relax "
                  f"{t_fine_relax:.1f} s); " + fmt(diag), flush=True)
            adv = args.advection
            runs: list[tuple[str, rustdrops.Config, bytes]] = [
                ("fine", f.replace(advection=adv), state_f),
                ("coarse_paper", c.replace(advection=adv), state_c),
                ("coarse_fast", c.replace(laplacian="9pt", dt=FAST_DT[d], advection=adv),
                 state_c),
            ]
            if s in fine9:
                runs.append(("fine_9pt", f.replace(laplacian="9pt", advection=adv), state_f))
            ref: dict[str, Any] | None = None
            for label, cfg, state in runs:
                r = run_window(cfg, state, args.T, EVERY, args.chunk)
                bound = float(cfg.derived["dt_bound"])
                row: dict[str, Any] = dict(
                    d=d, Pe=cfg.Pe, label=label, L=cfg.L, R=cfg.R, xi=cfg.xi, M=cfg.M,
                    laplacian=cfg.laplacian_, advection=cfg.advection, dt=cfg.dt_, dt_bound=bound,
                    dt_over_bound=cfg.dt_ / bound, seed=s, threads=cfg.threads, box=r["box"],
                    N=r["n"], T=args.T, relax=args.relax, refine_relax=args.refine_relax,
                    status=r["status"], t_fail=r["t_fail"], t_done=r["t_done"],
                    steps=r["steps"], site_updates=r["site_updates"],
                    su_per_unit=r["site_updates"] / max(r["t_done"], 1e-300),
                    wall_s=r["wall"], s_per_unit=r["wall"] / max(r["t_done"], 1e-300),
                    sups=r["site_updates"] / r["wall"] if r["wall"] > 0 else math.nan,
                    mass_drift=r["mass_drift"], phi_min=r["phi_min"], phi_max=r["phi_max"],
                    **observables(cfg, r, args.T), **diag)
                if label == "fine":
                    ref = row
                if ref is not None and row["status"] == "ok" and ref["status"] == "ok":
                    row.update(errors(row, ref))
                rows.append(row)
                print(fmt(row), flush=True)
                if r["msg"]:
                    print("   ", r["msg"], flush=True)
                write_csv(rows, csv_path)
            (args.out / f"{args.tag}.txt").write_text(summary(rows, args))
    print(summary(rows, args))
    print(f"wrote {csv_path}; wall {time.perf_counter() - t_start:.0f} s; load average end:",
          os.getloadavg(), flush=True)


def summary(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    lines = [f"lever 8 (resolution), dense packing 0.67, Pe d = {PED}; coarse L = 128, R = 8, "
             f"xi = 2, M = 0.1 vs fine L = 256, R = 16, xi = 4, M = 0.4 (same continuum scene, "
             f"same times); relax {args.relax:g} + {args.refine_relax:g} (fine: upsampled "
             f"after {args.relax:g}, then {args.refine_relax:g}), window {args.T}, steady half "
             f"t >= {args.T / 2:g}; errors vs the fine run (5pt, default dt) at the same seed; "
             "fast = 9pt near its bound; s/unit: wall of the window, coarse 1 thread, fine "
             f"{args.fine_threads} threads (shared machine)", ""]
    hdr = ("| d | run | lap | dt | dt/bound | seed | status | site-upd/unit | s/unit | "
           "<V_par>/Pe | body area | area_sites | axis ratio | gamma2 | Psi' | err <V_par> | "
           "err body | err area_sites | d axis | d gamma2 | d Psi' |")
    lines += [hdr, "|" + "---|" * (hdr.count("|") - 1)]
    for r in rows:
        def g(k: str, f: str = ".3g", r: dict[str, Any] = r) -> str:
            v = r.get(k, "")
            return "" if v == "" or (isinstance(v, float) and math.isnan(v)) else format(v, f)
        st = r["status"] if r["status"] == "ok" else f"{r['status']} t={r['t_fail']:g}"
        lines.append(
            f"| {r['d']:g} | {r['label']} | {r['laplacian']} | {r['dt']:.4g} "
            f"| {r['dt_over_bound']:.2f} | {r['seed']} | {st} | {r['su_per_unit']:.3g} "
            f"| {g('s_per_unit', '.3g')} | {g('vpar', '.4f')} | {g('body', '.4f')} "
            f"| {g('area_sites', '.4f')} | {g('axis', '.4f')} | {g('gamma2', '.3f')} "
            f"| {g('psi_prime', '.3f')} | {g('err_vpar', '+.3%')} | {g('err_body', '+.3%')} "
            f"| {g('err_area_sites', '+.3%')} | {g('diff_axis', '+.4f')} "
            f"| {g('diff_gamma2', '+.3f')} | {g('diff_psi_prime', '+.3f')} |")
    lines.append("")
    seen: set[tuple[float, int]] = set()
    for r in rows:
        key = (r["d"], r["seed"])
        if key in seen:
            continue
        seen.add(key)
        lines.append(
            f"d = {r['d']:g} seed {r['seed']} states: body at rest coarse "
            f"{r['body_rest_coarse']:.4f}, upsampled {r['body_rest_up']:.4f}, fine relaxed "
            f"{r['body_rest_fine']:.4f}; upsampled phi in [{r['up_phi_min']:.4f}, "
            f"{r['up_phi_max']:.4f}] (coarse [{r['coarse_phi_min']:.4f}, "
            f"{r['coarse_phi_max']:.4f}]), mass error {r['up_mass_err']:.1e}; fine relaxed "
            f"min phi {r['fine_relaxed_phi_min']:.4f}")
    for d in sorted({r["d"] for r in rows}):
        for label in ("coarse_paper", "fine"):
            pp = [r for r in rows if r["d"] == d and r["label"] == label and r["status"] == "ok"]
            if len(pp) >= 2:
                a, b = pp[0], pp[1]
                lines.append(
                    f"d = {d:g} seed scatter ({label}, seed {a['seed']} vs {b['seed']}): "
                    f"<V_par>/Pe {(b['vpar'] - a['vpar']) / a['vpar']:+.2%}, body "
                    f"{(b['body'] - a['body']) / a['body']:+.2%}, axis "
                    f"{b['axis'] - a['axis']:+.4f}, gamma2 {b['gamma2'] - a['gamma2']:+.3f}, "
                    f"Psi' {b['psi_prime'] - a['psi_prime']:+.3f}; within-run block SE of "
                    f"<V_par>/Pe {a['vpar_se']:.2g} / {b['vpar_se']:.2g}")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
