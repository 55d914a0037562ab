"""Relaxation against frozen rough walls with the fluid on (issue 13, "Relaxation and controls
near the threshold"): how long until the packing's push on the asperities no longer drives the
fluid? Scene: L = 128, d = 0.5, Phi = 0.8, the study's rough walls (scenes.py: one half-disc
asperity per wall; 64 mobile droplets, seed 0), flow = "stokes" at the default eta = 680,
Pe = 0, relaxed 2e5 time units (the paper-numerics check: 5e4); every 500 units:

* F_x: the net x-force density of the mobile droplets on the fluid, summed over the channel,
  computed here in NumPy from the fields: sum over mobile i of -phi_i d_x mu_i^ov with
  mu_i^ov = 2 eps phi_i (h - phi_i^2) (central differences, periodic in x). The engine removes
  each mobile droplet's own bulk + gradient net x-force (zero in the continuum) and leaves the
  overlap forces; mobile-mobile pairs cancel up to the lattice, so F_x is the push of the
  packing on the frozen asperities (column F_frozen: the part from the frozen fields alone).
  The engine then removes the domain mean F_x / (L Lx) from the force before solving
  (flow.rs, forces_to_faces), i.e. it adds a uniform counter-drive of -F_x / (L Lx): F_x is
  compared with the drive's total force G L Lx;
* Q: the fluid's flux at Pe = 0 (Simulation.velocity(): the flow of the state now from the
  droplets' forces alone, G = 0), against the rough empty channel's flux at the study's
  smallest drive at this d, Pe*d = 0.05 (Pe = 0.1): Q_rough = 0.9021 Q0 (asperities.txt);
* <v_x>: the mobile droplets' mean x-velocity over the last 500 units (body centres), against
  the smallest drive's Pe V.

Four runs: stokes with numerics = "fast" (the study's numerics; 2e5), stokes with the paper's
numerics (the check; 5e4), both with mean_force = "remove" (the only behaviour when this was
first run), flow = "imposed" (fast, 2e5; no fluid during relaxation: the issue's "pure
Cahn-Hilliard relaxation", its F_x only), and stokes fast with mean_force = "keep" (what
"auto" does with frozen droplets: the packing's push is left for the obstacles and walls to
take). Under stokes the drag on the asperities and on the walls (`drags`) is compared with
F_x, and the engine's own net force (Simulation.net_force) with the NumPy one. Each run's name
selects it:

    python studies/yielding/relaxation.py > studies/yielding/relaxation.txt     # all three
    python studies/yielding/relaxation.py stokes-fast imposed-fast              # a subset
"""

from __future__ import annotations

import sys
import time

import numpy as np
import rustdrops
import scenes

L, D, PHI, EVERY = 128, 0.5, 0.8, 500.0
WINDOW = 25000.0  # the rms of each column is also listed per window of this length
PE_MIN = 0.05 / D
Q_ROUGH_REL = 0.9021


def net_forces(sim: rustdrops.Simulation, frozen: list[int]) -> tuple[float, float]:
    eps2 = 2.0 * sim.config.eps
    h = sim.h()
    hf = sum(sim.field(k) ** 2 for k in frozen)
    ftot = ffr = 0.0
    for i in range(sim.n):
        if i in frozen:
            continue
        p = sim.field(i)

        def dx(a: np.ndarray) -> np.ndarray:
            return 0.5 * (np.roll(a, -1, axis=1) - np.roll(a, 1, axis=1))

        ftot += float((-p * dx(eps2 * p * (h - p * p))).sum())
        ffr += float((-p * dx(eps2 * p * hf)).sum())
    return ftot, ffr


def drags(sim: rustdrops.Simulation, frozen: list[int]) -> tuple[float, float]:
    """(obstacle, walls): the x-force the fluid puts on the frozen droplets' Brinkman bodies,
    sum chi u_x with chi = 100 eta max(phi_f - 0.1 phi0, 0) / phi0 (flow.rs, obstacle_of) and
    u_x at the sites from the two faces beside each, and on the two walls, eta u_x / (1/2) on
    the rows next to them (no slip half a site away). In a steady Stokes flow their sum is the
    droplets' force kept in the solve plus G L Lx."""
    cfg = sim.config
    phi0 = 2.0
    chi = sum(100.0 * cfg.eta * np.maximum(sim.field(k) - 0.1 * phi0, 0.0) / phi0
              for k in frozen)
    ux = sim.velocity()[0]
    us = 0.5 * (ux + np.roll(ux, -1, axis=1))
    return float((chi * us).sum()), float(2.0 * cfg.eta * (ux[0].sum() + ux[-1].sum()))


def main() -> None:
    sc = scenes.rough_scene(PHI, 0, L)
    frozen = sc["frozen"]
    base = rustdrops.Config(L=L, d=D, Pe=0.0, flow="stokes", t_relax=0, threads=1, seed=0,
                            centers=sc["centers"], frozen=frozen)
    V = base.derived["V"]
    yr = np.arange(L) + 0.5
    q0_min = float((4 * PE_MIN * V * yr * (L - yr) / L**2).sum())
    q_rough_min = Q_ROUGH_REL * q0_min
    g_min = rustdrops.Config(L=L, d=D, Pe=PE_MIN, flow="stokes").derived["G"]
    g_50 = rustdrops.Config(L=L, d=D, Pe=50.0 / D, flow="stokes").derived["G"]
    drive_min = g_min * L * base.Lx_
    print(f"# L = {L}, d = {D}, Phi = {PHI}: {base.n_droplets} droplets, frozen {frozen}; "
          f"eta = {base.eta}, flow_every = {base.flow_every_}")
    print(f"# smallest drive Pe = {PE_MIN:g} (Pe d = 0.05): G = {g_min:.4e}, "
          f"G L Lx = {drive_min:.4e}; Q_rough(Pe_min) = {q_rough_min:.4e}; Pe V = "
          f"{PE_MIN * V:.4e}; the Pe d = 50 drive: G L Lx = {g_50 * L * base.Lx_:.4e}")
    mobile = [i for i in range(base.n_droplets) if i not in frozen]
    runs = (("stokes-fast", base.replace(numerics="fast", mean_force="remove"), 2e5),
            ("stokes-paper", base.replace(numerics="paper", mean_force="remove"), 5e4),
            ("imposed-fast", base.replace(numerics="fast", flow="imposed"), 2e5),
            ("stokes-fast-keep", base.replace(numerics="fast", mean_force="keep"), 2e5))
    for name, cfg, t_end in runs:
        if sys.argv[1:] and name not in sys.argv[1:]:
            continue
        sim = rustdrops.Simulation(cfg)
        series: list[tuple[float, float, float, float]] = []
        t0 = time.perf_counter()
        print(f"\n## {name} (dt = {cfg.dt_}, {cfg.laplacian_}, mean_force = "
              f"{cfg.mean_force})")
        print("| t | F_x / (G_min L Lx) | F_frozen / (G_min L Lx) | F_x / (G_50 L Lx) | "
              "Q / Q_rough(Pe_min) | <v_x> / (Pe_min V) | max overlap | obstacle drag / F_x | "
              "wall drag / F_x | engine F_x / F_x | wall s |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        x_prev = sim.observe().column("x").to_numpy()[mobile]
        first_below: dict[str, float] = {}
        t = 0.0
        while t < t_end:
            sim.relax(EVERY)
            t += EVERY
            x = sim.observe().column("x").to_numpy()[mobile]
            vx = float((x - x_prev).mean() / EVERY)
            x_prev = x
            fx, ffr = net_forces(sim, frozen)
            q = float(sim.velocity()[0].mean(axis=1).sum()) if cfg.flow == "stokes" \
                else float("nan")
            rf, rq, rv = fx / drive_min, q / q_rough_min, vx / (PE_MIN * V)
            for key, val in (("F", rf), ("Q", rq), ("v", rv)):
                if abs(val) < 0.01 and key not in first_below:
                    first_below[key] = t
                elif abs(val) >= 0.01:
                    first_below.pop(key, None)
            ov = float(sim.overlap_density().max())
            series.append((t, rf, rq, rv))
            if t % 5000 == 0 or t <= 2000 or (t <= 50000 and t % 2500 == 0):
                if cfg.flow == "stokes":
                    ob, wa = drags(sim, frozen)
                    nf = sim.net_force()
                    bal = (f"{ob / fx:+.3f} | {wa / fx:+.3f} | "
                           f"{(nf[0] if nf else float('nan')) / fx:.6f}")
                else:
                    bal = "- | - | -"
                print(f"| {t:g} | {rf:+.4f} | {ffr / drive_min:+.4f} | "
                      f"{fx / (g_50 * L * base.Lx_):+.2e} | {rq:+.4f} | {rv:+.4f} | {ov:.3g} | "
                      f"{bal} | {time.perf_counter() - t0:.0f} |", flush=True)
        print(f"# from when each stayed below 1 % of the smallest drive to the end (|F_x|, "
              f"|Q|, |<v_x>|): {first_below or 'none'}")
        a = np.array(series)
        print("| window | rms F_x / (G_min L Lx) | max abs | rms Q / Q_rough(Pe_min) | "
              "rms <v_x> / (Pe_min V) |")
        print("|---|---|---|---|---|")
        for w0 in np.arange(0.0, t_end, WINDOW):
            m = (a[:, 0] > w0) & (a[:, 0] <= w0 + WINDOW)
            rms = np.sqrt(np.nanmean(a[m, 1:] ** 2, axis=0)) if cfg.flow == "stokes" \
                else [np.sqrt(np.mean(a[m, 1] ** 2)), np.nan, np.sqrt(np.mean(a[m, 3] ** 2))]
            print(f"| {w0:g}-{w0 + WINDOW:g} | {rms[0]:.3f} | {np.abs(a[m, 1]).max():.3f} | "
                  f"{rms[1]:.3f} | {rms[2]:.3f} |", flush=True)


if __name__ == "__main__":
    main()
