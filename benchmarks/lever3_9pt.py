"""Issue 12, lever 3: the 9-point Laplacian at a dt near its own explicit bound, against the
paper's numerics (Table S1 dt, 5-point Laplacian, f64, the automatic box), as work-precision.

Dense scene (L = 128, packing 0.67, 55 droplets) at d = 0.05, 0.5, 3, each at Pe d = 3.2
(flowing). For every d and seed the scene is relaxed ``--relax`` time units with the paper's
numerics; every run of that seed starts from this state (``Simulation.load_fields``) and runs
``--T`` time units with the flow on, sampled every ``PLAN[d]["every"]`` (10, or 30 at d = 3 so
that every dt divides it). The observables are averaged over the second half of the window
(t >= T/2, the default steady state of ``rustdrops analyze``):

* ``vpar``: <V_par>/Pe from the mean x-displacement of the droplets over the steady half, in
  units of V (so Pe V = vmax); ``vpar_samples`` the same from the sampled v_x, ``vpar_se`` the
  block standard error (10 blocks) of V_par(t)/Pe within the run;
* ``body``: mean body area sum(phi^2)/phi0^2 / (pi R^2), read from the boxes every
  ``--chunk`` samples; ``area_sites``: sites with phi > phi0/2, / (pi R^2);
* ``axis``: mean axis ratio sqrt(lmax/lmin) of the body moments; ``gamma2`` (speeds) and
  ``gamma2_vx``: excess kurtosis pooled over droplets and steady samples; ``psi_prime``: the
  paper's Psi' (Delaunay neighbours, at most 250 steady frames); ``gamma2_w``,
  ``psi_prime_w``: the same from velocities over one sample interval (the engine's velocity
  window is one step when dt > 1);
* stability: the run's status (ok / BlowupError / EscapeError and when), the total mass drift,
  min and max phi over all boxes at the end, the largest h = sum phi_j^2 seen (``hmax``) and
  dt over the bound recomputed with the overlap stiffness 2 eps hmax (``dt_over_eff_bound``);
  every setting at >= 0.8 of its bound is also advanced ``PLAN[d]["stab_T"]`` units at every
  seed (``stab_*``: status, min phi, max h).

Runs per d, each at every seed: the paper's numerics (their difference is the seed scatter),
9pt at the legal dts (1/n or whole) nearest 0.65-0.98 of its bound (a dt above the bound is
refused by the config), and at d >= 0.5 5pt at dt near the 5pt bound (the step gain available
without changing the stencil); at seed 0 only: the paper's numerics with one droplet's field
scaled by 1 + 1e-9 (the chaotic floor of any comparison from one state) and 9pt at the paper's
dt (the stencil's own spatial change). Errors are against the paper's numerics at the same
seed. Cost: steps x boxes x box sites (site-updates); wall seconds per time unit of the
sampling window (``s_per_unit``) and, for the gains, the median of ``--rounds`` interleaved
rounds of plain stepping from seed 0's state (``s_per_unit_timed``, ``wall_gain``), all in
this one process, 1 thread (noisy on a shared machine).

    python benchmarks/lever3_9pt.py \
        --out benchmarks/results > benchmarks/results/lever3_9pt.log 2>&1
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pyarrow as pa
import rustdrops
from rustdrops.errors import SimulationError
from rustdrops.observables import (
    axis_ratio,
    excess_kurtosis,
    neighbour_observables,
    trajectory_from_frame,
)

PHI0 = 2.0
PED = 3.2
SCENE = dict(L=128, packing_fraction=0.67, t_relax=0.0, threads=1)

# per d: Table S1's dt, 9pt dts (first = the one nearest its bound, run at every seed) and
# 5pt dts near the 5pt bound (beyond the paper's). dt must be 1/n or whole, and a dt above the
# bound is refused by the config (no above-bound probe is possible)
# (every: a multiple of every dt of that d, so that samples fall on steps; stab_T: the length
# of the long stability runs of every setting at >= 0.8 of its bound, at every seed; time_T:
# the interleaved timing segment)
PLAN: dict[float, dict[str, Any]] = {
    0.05: dict(paper_dt=0.125, nine=[0.25, 0.2], five=[], every=10, stab_T=3e4, time_T=1500),
    0.5: dict(paper_dt=0.5, nine=[2.0, 1.0], five=[1.0], every=10, stab_T=1e5, time_T=5000),
    3.0: dict(paper_dt=1.0, nine=[6.0, 5.0, 4.0], five=[3.0], every=30, stab_T=1e5,
              time_T=10000),
}


def body_areas(sim: rustdrops.Simulation) -> np.ndarray:
    return np.array([float((sim.box_field(i)[0] ** 2).sum()) / PHI0**2 for i in range(sim.n)])


def run_window(cfg: rustdrops.Config, state: bytes | None, T: int, every: int, chunk: int,
               perturb: float = 0.0, relax: float = 0.0,
               probe: Callable[[rustdrops.Simulation], float] | None = None) -> dict[str, Any]:
    """Run T time units with the flow on from ``state`` (or after relaxing ``relax`` units),
    sampling every ``every`` in chunks of ``chunk`` samples; stop at the first
    SimulationError. ``probe(sim)`` is recorded after every chunk (outside the timed part).
    Returns the raw series, cost and status."""
    sim = rustdrops.Simulation(cfg)
    t_relax_wall = 0.0
    if state is not None:
        sim.load_fields(state)
    else:
        t0 = time.perf_counter()
        sim.relax(relax)
        t_relax_wall = time.perf_counter() - t0
    if perturb:
        f = sim.box_field(0)[0]
        sim.set_box_field(0, f * (1.0 + perturb))
    steps0 = sim.step_count
    mass0 = float(np.sum(np.asarray(sim.observe()["mass"])))
    tabs: list[pa.Table] = []
    body: list[np.ndarray] = []
    tbody: list[float] = []
    probes: list[float] = []
    wall = 0.0
    status, t_fail, msg = "ok", math.nan, ""
    for _ in range(T // (every * chunk)):
        t0 = time.perf_counter()
        try:
            tab = sim.sample(count=chunk, every=every)
        except SimulationError as e:
            wall += time.perf_counter() - t0
            status, t_fail, msg = type(e).__name__, sim.t, str(e)
            break
        wall += time.perf_counter() - t0
        tabs.append(tab)
        body.append(body_areas(sim))
        tbody.append(sim.t)
        if probe is not None:
            probes.append(probe(sim))
    bh, bw = sim.box_shape
    steps = sim.step_count - steps0
    fields = [sim.box_field(i)[0] for i in range(sim.n)]
    finite = all(np.isfinite(f).all() for f in fields)
    mass1 = float(np.sum(np.asarray(sim.observe()["mass"]))) if finite else math.nan
    return dict(sim=sim, tabs=tabs, body=np.array(body), tbody=np.array(tbody),
                probes=np.array(probes),
                wall=wall, wall_relax=t_relax_wall, steps=steps, n=sim.n, box=bh,
                site_updates=steps * sim.n * bh * bw, t_done=sim.t,
                status=status, t_fail=t_fail, msg=msg,
                mass_drift=(mass1 - mass0) / mass0,
                phi_min=float(min(f.min() for f in fields)) if finite else math.nan,
                phi_max=float(max(f.max() for f in fields)) if finite else math.nan)


def observables(cfg: rustdrops.Config, r: dict[str, Any], T: int, psi_frames: int = 250
                ) -> dict[str, float]:
    """Steady-half (t >= T/2) observables of one run (NaN where the run stopped before)."""
    nan = math.nan
    out = dict(vpar=nan, vpar_all=nan, vpar_samples=nan, vpar_se=nan, body=nan,
               area_sites=nan, axis=nan, gamma2=nan, gamma2_vx=nan, psi_prime=nan,
               gamma2_w=nan, psi_prime_w=nan)
    if not r["tabs"]:
        return out
    tr = trajectory_from_frame(pl.from_arrow(pa.concat_tables(r["tabs"])), cfg)
    piR2 = math.pi * cfg.R**2
    scale = cfg.V * cfg.Pe
    out["vpar_all"] = float((tr.x[-1] - tr.x[0]).mean() / (tr.t[-1] - tr.t[0]) / scale)
    st = tr.t >= T / 2
    if st.sum() < 2:
        return out
    ts, xs = tr.t[st], tr.x[st]
    out["vpar"] = float((xs[-1] - xs[0]).mean() / (ts[-1] - ts[0]) / scale)
    vpar_t = tr.vx[st].mean(axis=1) / scale
    out["vpar_samples"] = float(vpar_t.mean())
    blocks = np.array_split(vpar_t, 10)
    out["vpar_se"] = float(np.std([b.mean() for b in blocks], ddof=1) / math.sqrt(len(blocks)))
    bst = r["tbody"] >= T / 2
    if bst.any():
        out["body"] = float(r["body"][bst].mean() / piR2)
    out["area_sites"] = float(tr.area[st].mean() / piR2)
    ar = axis_ratio(tr.Ixx[st], tr.Ixy[st], tr.Iyy[st])
    out["axis"] = float(np.nanmean(np.where(np.isfinite(ar), ar, np.nan)))
    speed = np.hypot(tr.vx[st], tr.vy[st]) / cfg.V
    out["gamma2"] = excess_kurtosis(speed)
    out["gamma2_vx"] = excess_kurtosis(tr.vx[st] / cfg.V)
    idx = np.flatnonzero(st)
    frames = idx[:: max(1, math.ceil(len(idx) / psi_frames))]
    nr = neighbour_observables(tr, frames, threads=1)
    pp = nr.psi_prime[np.isfinite(nr.psi_prime)]
    out["psi_prime"] = float(abs(pp.mean())) if len(pp) else nan
    # the same two from velocities over one sample interval (x(t + every) - x(t)) / every:
    # comparable between dts (the engine's window is one time unit, or one step when dt > 1)
    w = float(tr.t[1] - tr.t[0])
    trw = replace(tr, t=tr.t[:-1], x=tr.x[:-1], y=tr.y[:-1], vx=np.diff(tr.x, axis=0) / w,
                  vy=np.diff(tr.y, axis=0) / w)
    stw = trw.t >= T / 2
    out["gamma2_w"] = excess_kurtosis(np.hypot(trw.vx[stw], trw.vy[stw]) / cfg.V)
    idx = np.flatnonzero(stw)
    nr = neighbour_observables(trw, idx[:: max(1, math.ceil(len(idx) / psi_frames))], threads=1)
    pp = nr.psi_prime[np.isfinite(nr.psi_prime)]
    out["psi_prime_w"] = float(abs(pp.mean())) if len(pp) else nan
    return out


def hmax(sim: rustdrops.Simulation) -> float:
    """max over the channel of h = sum_j phi_j^2: the largest overlap weight a droplet can
    see (the explicit bound assumes h - phi_i^2 <= phi0^2, one neighbour at phi0)."""
    return float(sim.h().max())


def effective_bound(cfg: rustdrops.Config, h: float) -> float:
    """The explicit-Euler CH bound with the overlap stiffness 2 eps h instead of 8 eps."""
    lam = 8.0 if cfg.laplacian_ == "5pt" else 16.0 / 3.0
    return 2.0 / (cfg.M * lam * (2 * cfg.alpha + 2 * cfg.eps * h + cfg.kappa * lam))


def stability_run(cfg: rustdrops.Config, state: bytes, T: float, chunk: float
                  ) -> dict[str, Any]:
    """Advance T time units in chunks (no sampling); after each chunk the min phi over all
    boxes and max h. Stops at the first SimulationError."""
    sim = rustdrops.Simulation(cfg)
    sim.load_fields(state)
    status, t_fail, pmin, hm = "ok", math.nan, math.inf, 0.0
    t0 = time.perf_counter()
    while sim.t < T - 1e-9:
        try:
            sim.advance(chunk)
        except SimulationError as e:
            status, t_fail = type(e).__name__, sim.t
            print("   ", e, flush=True)
            break
        pmin = min(pmin, min(float(sim.box_field(i)[0].min()) for i in range(sim.n)))
        hm = max(hm, hmax(sim))
    return dict(stab_T=T, stab_status=status, stab_t_fail=t_fail, stab_phi_min=pmin,
                stab_hmax=hm, stab_wall_s=time.perf_counter() - t0)


KEYS_REL = ("vpar", "body", "area_sites")
KEYS_ABS = ("axis", "gamma2", "gamma2_vx", "psi_prime", "gamma2_w", "psi_prime_w")


def errors(row: dict[str, Any], ref: dict[str, Any]) -> dict[str, float]:
    e: dict[str, float] = {}
    for k in KEYS_REL:
        e[f"err_{k}"] = (row[k] - ref[k]) / ref[k]
    for k in KEYS_ABS:
        e[f"diff_{k}"] = row[k] - ref[k]
    e["su_gain"] = ref["su_per_unit"] / row["su_per_unit"]
    e["wall_gain_window"] = ref["s_per_unit"] / row["s_per_unit"]
    return e


def fmt(row: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v:.5g}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in row.items())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--d", type=float, nargs="+", default=list(PLAN))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--relax", type=float, default=1e4)
    ap.add_argument("--T", type=int, default=12000)
    ap.add_argument("--chunk", type=int, default=20)
    ap.add_argument("--rounds", type=int, default=3, help="interleaved timing rounds")
    ap.add_argument("--stab-scale", type=float, default=1.0, help="scales every stab_T")
    ap.add_argument("--time-scale", type=float, default=1.0, help="scales every time_T")
    ap.add_argument("--tag", default="lever3_9pt")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    print("load average start:", os.getloadavg(), flush=True)
    rows: list[dict[str, Any]] = []
    for d in args.d:
        p = PLAN[d]
        Pe = PED / d
        base = dict(SCENE, d=d, Pe=Pe)
        states: dict[int, bytes] = {}
        for s in args.seeds:
            cfg = rustdrops.Config(**base, seed=s)
            sim = rustdrops.Simulation(cfg)
            t0 = time.perf_counter()
            sim.relax(args.relax)
            states[s] = sim.state_bytes()
            print(f"d={d} seed={s}: relaxed {args.relax} in {time.perf_counter() - t0:.1f} s "
                  f"(dt {cfg.dt_}, box {cfg.L_sub_}, N {sim.n}, 5pt bound "
                  f"{sim.derived()['dt_bound']:.4g})", flush=True)
        runs: list[tuple[str, str, float, int, float]] = []  # label, stencil, dt, seed, perturb
        for s in args.seeds:
            runs.append(("paper", "5pt", p["paper_dt"], s, 0.0))
        runs.append(("paper_perturbed", "5pt", p["paper_dt"], args.seeds[0], 1e-9))
        runs.append(("9pt_paper_dt", "9pt", p["paper_dt"], args.seeds[0], 0.0))
        for stencil, dts in (("9pt", p["nine"]), ("5pt", p["five"])):
            for dt in dts:
                for s in args.seeds:
                    runs.append((f"{stencil}_dt{dt:g}", stencil, dt, s, 0.0))
        paper: dict[int, dict[str, Any]] = {}
        d_rows: list[dict[str, Any]] = []
        for label, stencil, dt, s, pert in runs:
            cfg = rustdrops.Config(**base, seed=s, dt=dt, laplacian=stencil)
            r = run_window(cfg, states[s], args.T, p["every"], args.chunk, perturb=pert,
                           probe=hmax)
            bound = float(cfg.derived["dt_bound"])
            hm = float(r["probes"].max()) if len(r["probes"]) else math.nan
            row: dict[str, Any] = dict(
                d=d, Pe=Pe, label=label, laplacian=stencil, dt=dt, dt_bound=bound,
                dt_over_bound=dt / bound, seed=s, box=r["box"], N=r["n"], T=args.T,
                every=p["every"], status=r["status"], t_fail=r["t_fail"],
                t_done=r["t_done"], steps=r["steps"], site_updates=r["site_updates"],
                su_per_unit=r["site_updates"] / max(r["t_done"], 1e-300),
                wall_s=r["wall"], s_per_unit=r["wall"] / max(r["t_done"], 1e-300),
                sups=r["site_updates"] / r["wall"] if r["wall"] > 0 else math.nan,
                mass_drift=r["mass_drift"], phi_min=r["phi_min"], phi_max=r["phi_max"],
                hmax=hm, dt_over_eff_bound=dt / effective_bound(cfg, hm),
                **observables(cfg, r, args.T))
            if label == "paper":
                paper[s] = row
            ref = paper.get(s)
            if ref is not None and row["status"] == "ok":
                row.update(errors(row, ref))
            d_rows.append(row)
            print(fmt(row), flush=True)
            if r["msg"]:
                print("   ", r["msg"], flush=True)
        # long stability runs of the settings at >= 0.8 of their bound, every seed
        for row in d_rows:
            if row["dt_over_bound"] >= 0.8 and row["label"] != "paper_perturbed":
                cfg = rustdrops.Config(**base, seed=row["seed"], dt=row["dt"],
                                       laplacian=row["laplacian"])
                T = p["stab_T"] * args.stab_scale
                row.update(stability_run(cfg, states[row["seed"]], T, 1000.0))
                print(f"stability d={d} {row['label']} seed={row['seed']}: "
                      f"{row['stab_status']} t_fail={row['stab_t_fail']} "
                      f"phi_min={row['stab_phi_min']:.4g} hmax={row['stab_hmax']:.4g} "
                      f"({row['stab_wall_s']:.1f} s)", flush=True)
        # interleaved timing of every setting (seed 0's state, stepping only, no sampling)
        settings = sorted({(r["laplacian"], r["dt"]) for r in d_rows})
        walls: dict[tuple[str, float], list[float]] = {k: [] for k in settings}
        tt = p["time_T"] * args.time_scale
        for _ in range(args.rounds):
            for stencil, dt in settings:
                cfg = rustdrops.Config(**base, seed=args.seeds[0], dt=dt, laplacian=stencil)
                sim = rustdrops.Simulation(cfg)
                sim.load_fields(states[args.seeds[0]])
                t0 = time.perf_counter()
                try:
                    sim.advance(tt)
                except SimulationError:
                    walls[(stencil, dt)].append(math.nan)
                    continue
                walls[(stencil, dt)].append((time.perf_counter() - t0) / tt)
        med = {k: float(np.median(v)) for k, v in walls.items()}
        paper_s = med[("5pt", p["paper_dt"])]
        for row in d_rows:
            k = (row["laplacian"], row["dt"])
            row["s_per_unit_timed"] = med[k]
            row["s_per_unit_timed_all"] = " ".join(f"{w:.4g}" for w in walls[k])
            row["wall_gain"] = paper_s / med[k]
        print(f"timing d={d} (median of {args.rounds} interleaved rounds of {tt:g} units):",
              {f"{a}/{b:g}": f"{v:.4g}" for (a, b), v in med.items()}, flush=True)
        rows += d_rows
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    path = args.out / f"{args.tag}.csv"
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, restval="")
        w.writeheader()
        w.writerows(rows)
    (args.out / f"{args.tag}.txt").write_text(summary(rows, args))
    print(summary(rows, args))
    print(f"wrote {path}; wall {time.perf_counter() - t_start:.0f} s; load average end:",
          os.getloadavg(), flush=True)


def summary(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    lines = [f"lever 3 (9pt Laplacian), dense L = 128, packing 0.67, Pe d = {PED}; relax "
             f"{args.relax:g}, window {args.T}, steady half t >= {args.T / 2:g}; errors vs "
             "the paper's numerics (5pt, Table S1 dt) at the same seed; gamma2_w / Psi'_w from "
             "velocities over one sample interval", ""]
    hdr = ("| d | run | dt | dt/bound | seed | status (window) | stability run | site-upd "
           "gain | wall gain (timed) | <V_par>/Pe | body area | axis ratio | gamma2_w | "
           "Psi'_w | err <V_par> | err body | d axis | d gamma2_w | d Psi'_w |")
    lines += [hdr, "|" + "---|" * (hdr.count("|") - 1)]
    for r in rows:
        def g(k: str, f: str = ".3g", r: dict[str, Any] = r) -> str:
            v = r.get(k, "")
            return "" if v == "" or (isinstance(v, float) and math.isnan(v)) else format(v, f)
        st = r["status"] if r["status"] == "ok" else f"{r['status']} t={r['t_fail']:g}"
        stab = ""
        if r.get("stab_status"):
            stab = (f"{r['stab_status']} to {r['stab_T']:g}" if r["stab_status"] == "ok" else
                    f"{r['stab_status']} t={r['stab_t_fail']:g}")
            stab += f", phi_min {r['stab_phi_min']:.3g}"
        lines.append(
            f"| {r['d']:g} | {r['label']} | {r['dt']:.4g} | {r['dt_over_bound']:.2f} "
            f"| {r['seed']} | {st} | {stab} | {g('su_gain', '.2f')} | {g('wall_gain', '.2f')} "
            f"| {g('vpar', '.4f')} | {g('body', '.4f')} | {g('axis', '.4f')} "
            f"| {g('gamma2_w', '.3f')} | {g('psi_prime_w', '.3f')} | {g('err_vpar', '+.3%')} "
            f"| {g('err_body', '+.3%')} | {g('diff_axis', '+.4f')} "
            f"| {g('diff_gamma2_w', '+.3f')} | {g('diff_psi_prime_w', '+.3f')} |")
    lines.append("")
    for d in sorted({r["d"] for r in rows}):
        pp = [r for r in rows if r["d"] == d and r["label"] == "paper"]
        if len(pp) >= 2:
            a, b = pp[0], pp[1]
            lines.append(
                f"d = {d:g} seed scatter (paper, seed {a['seed']} vs {b['seed']}): "
                f"<V_par>/Pe {(b['vpar'] - a['vpar']) / a['vpar']:+.2%}, body "
                f"{(b['body'] - a['body']) / a['body']:+.2%}, axis {b['axis'] - a['axis']:+.4f},"
                f" gamma2 {b['gamma2'] - a['gamma2']:+.3f} (gamma2_w "
                f"{b['gamma2_w'] - a['gamma2_w']:+.3f}), Psi' "
                f"{b['psi_prime'] - a['psi_prime']:+.3f} (Psi'_w "
                f"{b['psi_prime_w'] - a['psi_prime_w']:+.3f}); within-run block SE of "
                f"<V_par>/Pe {a['vpar_se']:.2g} / {b['vpar_se']:.2g}; paper s per unit timed "
                f"{a['s_per_unit_timed']:.3g} ({a['s_per_unit_timed_all']})")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
