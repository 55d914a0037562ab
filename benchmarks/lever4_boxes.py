"""Issue 12, lever 4: boxes sized to the scene. L_sub = 24, 26, 28 against the automatic box
(``auto_l_sub``: 32 at Pe d = 0.4, 36 at 12.8) and L_sub = 48 (the reference), as
work-precision, with the escapes the small boxes raise.

(a) Dense scene (L = 128, packing 0.67, 55 droplets, d = 0.5, paper dt 0.5, 5-point) at
Pe d = 0.4 and 12.8. Each (box, seed) is relaxed ``--relax`` time units in its own box (the
state a user running that box gets; relaxation is at Pe = 0, so one state serves both Pe) and
then run with the flow on for ``--T-low`` / ``--T-high`` time units, sampled every ``--every``.
Observables as in ``lever3_9pt.py`` (steady half t >= T/2: <V_par>/Pe from displacements, body
area sum(phi^2)/phi0^2 / (pi R^2), axis ratio, gamma2, Psi'), plus ``margin``: the smallest
distance in sites, over droplets and the chunk ends (every ``--chunk`` samples), between the
region phi >= phi0/4 (the engine's escape level) and a box edge that is not a wall (0 = an
escape). Errors are against L_sub = 48 (``err_*``, ``diff_*``) and against the automatic box, the
paper's numerics (``*_vs_auto``), at the same seed; the seed scatter is the automatic box at two
seeds. ``--from-csv`` recomputes the errors and the summary from the CSVs without simulating.
Cost: site-updates and wall seconds per time unit, this process, 1 thread.

(b) The issue's example (L = 48, packing 0.5 (6 droplets), d = 0.5, Pe = 10, t_relax = 50,
seed = 5, t_sim = 200000, sample_every = 50), which stops with EscapeError at t = 65007 in its
automatic 34-site box, at L_sub = 24 ... 48: when (if) each box escapes.

    python benchmarks/lever4_boxes.py \
        --out benchmarks/results > benchmarks/results/lever4_boxes.log 2>&1

(c) With ``--vapour-boxes``: the mean body area against time by box (is L_sub = 48 a
converged reference for the body area?); with ``--skip-dense --escape-boxes`` alone
(writes ``lever4_boxes_vapour.csv`` / ``.txt``):

    python benchmarks/lever4_boxes.py --skip-dense \
        --escape-boxes --vapour-boxes 28 32 48 64 \
        > benchmarks/results/lever4_boxes_vapour.log 2>&1
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import rustdrops
from rustdrops.config import auto_l_sub
from rustdrops.errors import SimulationError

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
D = 0.5
SMALL = [24, 26, 28]
REF_BOX = 48


def edge_margin(sim: rustdrops.Simulation) -> float:
    """Smallest distance (sites) between a site with phi >= phi0/4 and a box edge that is not
    a wall, over all droplets (0: the body touches an open edge, an escape)."""
    L = sim.config.L
    best = math.inf
    for i in range(sim.n):
        f, (_, oy) = sim.box_field(i)
        h, w = f.shape
        rows, cols = np.nonzero(f >= 0.25 * PHI0)
        if rows.size == 0:
            continue
        m = [cols.min(), w - 1 - cols.max()] if w < sim.config.Lx_ else []
        if oy > 0:
            m.append(rows.min())
        if oy + h < L:
            m.append(h - 1 - rows.max())
        if m:
            best = min(best, float(min(m)))
    return best


def dense(args: argparse.Namespace) -> list[dict[str, Any]]:
    base = dict(L=128, packing_fraction=0.67, d=D, t_relax=0.0, threads=1)
    peds = {0.4: args.T_low, 12.8: args.T_high}
    boxes = sorted({*SMALL, REF_BOX, *(auto_l_sub(8.0, 2.0, p) for p in peds)})
    states: dict[tuple[int, int], bytes] = {}
    relax_rows: list[dict[str, Any]] = []
    for s in args.seeds:
        for b in boxes:
            cfg = rustdrops.Config(**base, Pe=0.0, seed=s, L_sub=b)
            sim = rustdrops.Simulation(cfg)
            t0 = time.perf_counter()
            try:
                sim.relax(args.relax)
                states[(b, s)] = sim.state_bytes()
                st = "ok"
            except SimulationError as e:
                st = f"{type(e).__name__} at relax t={sim.t}: {e}"
            m = edge_margin(sim)
            relax_rows.append(dict(box=b, seed=s, status=st, margin=m))
            print(f"relax box={b} seed={s}: {st}, {time.perf_counter() - t0:.1f} s, "
                  f"margin {m:g}", flush=True)
    rows: list[dict[str, Any]] = []
    for ped, T in peds.items():
        Pe = ped / D
        auto = auto_l_sub(8.0, 2.0, ped)
        for s in args.seeds:
            for b in [REF_BOX, auto, *sorted(SMALL, reverse=True)]:
                if (b, s) not in states:
                    continue
                cfg = rustdrops.Config(**base, Pe=Pe, seed=s, L_sub=b)
                assert cfg.dt_ == 0.5
                r = run_window(cfg, states[(b, s)], T, args.every, args.chunk,
                               probe=edge_margin)
                row: dict[str, Any] = dict(
                    Ped=ped, Pe=Pe, box=b, role="ref" if b == REF_BOX else
                    ("auto" if b == auto else "small"), seed=s, T=T, status=r["status"],
                    t_fail=r["t_fail"], t_done=r["t_done"], steps=r["steps"], N=r["n"],
                    site_updates=r["site_updates"],
                    su_per_unit=r["site_updates"] / max(r["t_done"], 1e-300),
                    wall_s=r["wall"], s_per_unit=r["wall"] / max(r["t_done"], 1e-300),
                    sups=r["site_updates"] / r["wall"] if r["wall"] > 0 else math.nan,
                    margin_min=float(r["probes"].min()) if len(r["probes"]) else math.nan,
                    margin_end=float(r["probes"][-1]) if len(r["probes"]) else math.nan,
                    mass_drift=r["mass_drift"], **observables(cfg, r, T))
                rows.append(row)
                print(fmt(row), flush=True)
                if r["msg"]:
                    print("   ", r["msg"], flush=True)
    return add_errors(rows)


def add_errors(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Errors against L_sub = 48 (``err_*``, ``diff_*``) and against the automatic box, the
    paper's numerics (``*_vs_auto``), at the same Pe d and seed; cost gains against auto."""
    for row in rows:
        ref = next(r for r in rows if r["Ped"] == row["Ped"] and r["seed"] == row["seed"]
                   and r["role"] == "ref")
        auto_row = next((r for r in rows if r["Ped"] == row["Ped"] and r["seed"] == row["seed"]
                         and r["role"] == "auto"), None)
        for k in KEYS_REL:
            row[f"err_{k}"] = (row[k] - ref[k]) / ref[k]
        for k in KEYS_ABS:
            row[f"diff_{k}"] = row[k] - ref[k]
        if auto_row is not None:
            for k in KEYS_REL:
                row[f"err_{k}_vs_auto"] = (row[k] - auto_row[k]) / auto_row[k]
            for k in KEYS_ABS:
                row[f"diff_{k}_vs_auto"] = row[k] - auto_row[k]
            row["su_gain_vs_auto"] = auto_row["su_per_unit"] / row["su_per_unit"]
            row["wall_gain_vs_auto"] = auto_row["s_per_unit"] / row["s_per_unit"]
    return rows


def read_csv(path: Path) -> list[dict[str, Any]]:
    def conv(v: str) -> Any:
        try:
            return int(v)
        except ValueError:
            pass
        try:
            return float(v)
        except ValueError:
            return v
    with path.open() as f:
        return [{k: conv(v) for k, v in r.items()} for r in csv.DictReader(f)]


def escape_example(args: argparse.Namespace) -> list[dict[str, Any]]:
    base = dict(L=48, packing_fraction=0.5, d=0.5, Pe=10.0, seed=5, threads=1)
    auto = rustdrops.Config(**base).L_sub_
    rows = []
    for b in args.escape_boxes:
        cfg = rustdrops.Config(**base, L_sub=b)
        r = run_window(cfg, None, args.escape_T, 50, 50, relax=50.0, probe=edge_margin)
        row = dict(box=b, auto=b == auto, status=r["status"], t_fail=r["t_fail"],
                   t_done=r["t_done"], N=r["n"], site_updates=r["site_updates"],
                   wall_s=r["wall"] + r["wall_relax"],
                   margin_min=float(r["probes"].min()) if len(r["probes"]) else math.nan,
                   msg=r["msg"])
        rows.append(row)
        print("escape example:", fmt(row), flush=True)
    return rows


def vapour(args: argparse.Namespace) -> list[dict[str, Any]]:
    """Mean body area against time, by box: the dense scene (seed 0, d = 0.5, Pe d = 0.4)
    relaxed ``--relax`` units, then run with the flow on to ``--vapour-T``, the body area
    read every ``--vapour-every`` units (is L_sub = 48 a converged reference?)."""
    rows = []
    piR2 = math.pi * 8.0**2
    for b in args.vapour_boxes:
        cfg = rustdrops.Config(L=128, packing_fraction=0.67, d=D, Pe=0.4 / D, t_relax=0.0,
                               threads=1, seed=0, L_sub=b)
        sim = rustdrops.Simulation(cfg)
        t0 = time.perf_counter()
        sim.relax(args.relax)
        rows.append(dict(box=b, t=0.0, body=float(body_areas(sim).mean() / piR2)))
        status = "ok"
        while sim.t < args.vapour_T - 1e-9:
            try:
                sim.advance(args.vapour_every)
            except SimulationError as e:
                status = f"{type(e).__name__} at t = {sim.t:g}"
                break
            rows.append(dict(box=b, t=sim.t, body=float(body_areas(sim).mean() / piR2)))
        print(f"vapour box={b}: {status}; body area / (pi R^2) "
              f"{rows[-1]['body']:.4f} at t = {sim.t:g} "
              f"({time.perf_counter() - t0:.0f} s); series: "
              + " ".join(f"{r['t']:g}:{r['body']:.4f}" for r in rows if r["box"] == b),
              flush=True)
    return rows


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, restval="")
        w.writeheader()
        w.writerows(rows)


def g(r: dict[str, Any], k: str, f: str = ".3g") -> str:
    v = r.get(k, "")
    return "" if v == "" or (isinstance(v, float) and math.isnan(v)) else format(v, f)


def summary(rows: list[dict[str, Any]], esc: list[dict[str, Any]],
            args: argparse.Namespace) -> str:
    out = [f"lever 4 (box size), dense L = 128, packing 0.67, d = {D}, dt 0.5, 5pt; relax "
           f"{args.relax:g} per box; windows {args.T_low} (Pe d 0.4) / {args.T_high} (12.8), "
           f"steady half; errors vs L_sub = {REF_BOX}, same seed", ""]
    hdr = ("| Pe d | L_sub | seed | status | min margin | site-upd per unit | s per unit | "
           "<V_par>/Pe | body area | axis ratio | gamma2 | Psi' | err <V_par> | err body | "
           "d axis | d gamma2 | d Psi' | err <V_par> vs auto | err body vs auto | d axis vs auto | "
           "d gamma2 vs auto | d Psi' vs auto | site-upd gain vs auto | wall gain vs auto |")
    out += [hdr, "|" + "---|" * (hdr.count("|") - 1)]
    for r in rows:
        st = r["status"] if r["status"] == "ok" else f"{r['status']} t={r['t_fail']:g}"
        lab = f"{r['box']}" + (" (auto)" if r["role"] == "auto" else "")
        out.append(
            f"| {r['Ped']:g} | {lab} | {r['seed']} | {st} | {g(r, 'margin_min', 'g')} "
            f"| {g(r, 'su_per_unit')} | {g(r, 's_per_unit')} | {g(r, 'vpar', '.4f')} "
            f"| {g(r, 'body', '.4f')} | {g(r, 'axis', '.4f')} | {g(r, 'gamma2', '.3f')} "
            f"| {g(r, 'psi_prime', '.3f')} | {g(r, 'err_vpar', '+.2%')} "
            f"| {g(r, 'err_body', '+.2%')} | {g(r, 'diff_axis', '+.4f')} "
            f"| {g(r, 'diff_gamma2', '+.3f')} | {g(r, 'diff_psi_prime', '+.3f')} "
            f"| {g(r, 'err_vpar_vs_auto', '+.2%')} | {g(r, 'err_body_vs_auto', '+.2%')} "
            f"| {g(r, 'diff_axis_vs_auto', '+.4f')} | {g(r, 'diff_gamma2_vs_auto', '+.3f')} "
            f"| {g(r, 'diff_psi_prime_vs_auto', '+.3f')} "
            f"| {g(r, 'su_gain_vs_auto', '.2f')} | {g(r, 'wall_gain_vs_auto', '.2f')} |")
    out.append("")
    for ped in sorted({r["Ped"] for r in rows}):
        for role in ("auto", "ref"):
            pp = [r for r in rows if r["Ped"] == ped and r["role"] == role]
            if len(pp) >= 2 and all(r["status"] == "ok" for r in pp[:2]):
                a, b = pp[0], pp[1]
                out.append(
                    f"Pe d = {ped:g} seed scatter ({role} box {a['box']}, seed {a['seed']} vs "
                    f"{b['seed']}): <V_par>/Pe {(b['vpar'] - a['vpar']) / a['vpar']:+.2%}, body "
                    f"{(b['body'] - a['body']) / a['body']:+.2%}, axis "
                    f"{b['axis'] - a['axis']:+.4f}, gamma2 {b['gamma2'] - a['gamma2']:+.3f}, "
                    f"Psi' {b['psi_prime'] - a['psi_prime']:+.3f}; block SE of <V_par>/Pe "
                    f"{a['vpar_se']:.2g} / {b['vpar_se']:.2g}")
    if esc:
        out += ["", "issue example (L = 48, packing 0.5, d = 0.5, Pe = 10, t_relax 50, seed 5, "
                f"t_sim {args.escape_T}, sample_every 50):", "",
                "| L_sub | status | t at stop | min margin | site-updates | wall s |",
                "|---|---|---|---|---|---|"]
        for r in esc:
            lab = f"{r['box']}" + (" (auto)" if r["auto"] else "")
            out.append(f"| {lab} | {r['status']} | {r['t_done']:g} | {g(r, 'margin_min', 'g')} "
                       f"| {r['site_updates']:.3g} | {r['wall_s']:.1f} |")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--relax", type=float, default=1e4)
    ap.add_argument("--T-low", type=int, default=20000)
    ap.add_argument("--T-high", type=int, default=30000)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--chunk", type=int, default=20)
    ap.add_argument("--escape-T", type=int, default=200000)
    ap.add_argument("--escape-boxes", type=int, nargs="*",
                    default=[24, 28, 32, 34, 36, 40, 44, 48])
    ap.add_argument("--skip-dense", action="store_true")
    ap.add_argument("--vapour-boxes", type=int, nargs="*", default=[],
                    help="(c) body area against time at these boxes (e.g. 28 32 48 64)")
    ap.add_argument("--vapour-T", type=float, default=1e5)
    ap.add_argument("--vapour-every", type=float, default=5000.0)
    ap.add_argument("--tag", default="lever4_boxes")
    ap.add_argument("--from-csv", action="store_true",
                    help="recompute the errors and the summary from OUT/TAG.csv and "
                         "OUT/TAG_escape.csv (no simulation)")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    if args.from_csv:
        rows = add_errors(read_csv(args.out / f"{args.tag}.csv"))
        esc_path = args.out / f"{args.tag}_escape.csv"
        esc = read_csv(esc_path) if esc_path.is_file() else []
        for r in esc:
            r["auto"] = r["auto"] in (True, "True")
        write_csv(args.out / f"{args.tag}.csv", rows)
        (args.out / f"{args.tag}.txt").write_text(summary(rows, esc, args))
        print(summary(rows, esc, args))
        return
    print("load average start:", os.getloadavg(), flush=True)
    if args.vapour_boxes:
        vap = vapour(args)
        write_csv(args.out / f"{args.tag}_vapour.csv", vap)
        lines = ["body area / (pi R^2) against time since the flow was switched on (d = 0.5, "
                 f"Pe d = 0.4, seed 0, relax {args.relax:g}), by box:", "",
                 "| t | " + " | ".join(f"L_sub = {b}" for b in args.vapour_boxes) + " |",
                 "|---|" + "---|" * len(args.vapour_boxes)]
        for t in sorted({r["t"] for r in vap}):
            vals = {r["box"]: r["body"] for r in vap if r["t"] == t}
            lines.append(f"| {t:g} | " + " | ".join(
                f"{vals[b]:.4f}" if b in vals else "" for b in args.vapour_boxes) + " |")
        (args.out / f"{args.tag}_vapour.txt").write_text("\n".join(lines) + "\n")
        print("\n".join(lines), flush=True)
    esc = escape_example(args) if args.escape_boxes else []
    if esc:
        write_csv(args.out / f"{args.tag}_escape.csv", esc)
    rows = [] if args.skip_dense else dense(args)
    if rows:
        write_csv(args.out / f"{args.tag}.csv", rows)
    if rows or esc:
        text = summary(rows, esc, args)
        (args.out / f"{args.tag}.txt").write_text(text)
        print(text)
    print(f"wall {time.perf_counter() - t_start:.0f} s; load average end:", os.getloadavg(),
          flush=True)


if __name__ == "__main__":
    main()
