"""Issue 11 item 8: one droplet near a wall under flow = "stokes" beside the same scene under
"imposed" -- deformation (axis ratio), tilt, speed and lag behind the imposed flow, lateral
drift velocity dy/dt against time -- and the same at Pe = 0 (the capillary drift from the
neutral-wetting wall).

    python benchmarks/wall_droplet.py run > benchmarks/results/wall_droplet.txt
    python benchmarks/wall_droplet.py plot     # docs/figures/wall_droplet.png

`run` also writes benchmarks/results/wall_droplet_series.csv.gz (every sample of every run) and
prints the tables from it (`report` reprints them from the CSV).

Scene: L = 64 (Lx = 64 unless stated), d = 2, R = 8, one droplet, its centre y0 = 12 or 16
sites above the lower wall (gap to the wall y0 - R), relaxed 1000 time units at Pe = 0, then
T = 2e5 time units (wall strain 24) at Pe = 25 (Pe d = 50), sampled every 1000; eta for the wall
capillary number Ca = 6 eta Pe d M R / (L^2 xi) = 0.1, 0.15, 0.2, 0.3 (and 1 for the trend).
The imposed-flow droplet (eta plays no part) has no steady shape at Pe d = 50: only
Cahn-Hilliard diffusion resists the shear, so it stretches until it reaches the edge of its
subdomain (EscapeError, recorded: its series ends there).

Drift velocity v_y = dy/dt: least-squares slope of the body centre y(t) over windows
(WINDOWS below). Speed: v_x over the same windows, against the undisturbed (imposed) flow
averaged over a disc of the droplet's body radius at its centre height,
u_disc(y) = 4 vmax [y (L - y) - R_b^2 / 4] / L^2, R_b^2 = area / pi.
Checks at Ca = 0.2, y0 = 12: dt halved, L_sub 36 -> 48, Lx 64 -> 128. The flow is solved every
step (flow_every = 1, pinned: later builds derive clamp(floor(eta / 50), 1, 8) by default).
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
import rustdrops.flow
from rustdrops.errors import EscapeError

RES = Path(__file__).resolve().parent / "results"
SERIES_CSV = RES / "wall_droplet_series.csv.gz"
FIG = Path(__file__).resolve().parent.parent / "docs" / "figures" / "wall_droplet.png"

L, D, R, M, XI, PED = 64, 2.0, 8.0, 0.1, 2.0, 50.0
PE = PED / D
T, EVERY, T_RELAX = 200000.0, 1000.0, 1000.0
WINDOWS = ((0, 5000), (5000, 20000), (20000, 50000), (50000, 100000), (100000, 150000),
           (150000, 200000))


EXTRA = ("Fx", "Fy", "v_art_x", "v_art_y", "v_flow_x", "v_flow_y")


def eta_for(ca: float) -> float:
    return ca * L * L * XI / (6.0 * PED * M * R)


def shape(o: dict) -> tuple[float, float]:
    """(axis ratio, tilt of the long axis from x in degrees) from the second moments."""
    a, b, c = o["Ixx"], o["Ixy"], o["Iyy"]
    tr, det = a + c, a * c - b * b
    disc = math.sqrt(max(tr * tr / 4 - det, 0.0))
    l1, l2 = tr / 2 + disc, tr / 2 - disc
    return math.sqrt(l1 / max(l2, 1e-300)), 0.5 * math.degrees(math.atan2(2 * b, a - c))


def cases() -> list[dict]:
    out = []
    for y0 in (12.0, 16.0):
        out.append(dict(name=f"imposed Pe d 50 y0 {y0:g}", flow="imposed", Pe=PE, eta=1.0,
                        y0=y0, Ca=float("nan")))
        for ca in (0.1, 0.15, 0.2, 0.3, 1.0):
            out.append(dict(name=f"stokes Ca {ca:g} y0 {y0:g}", flow="stokes", Pe=PE,
                            eta=eta_for(ca), y0=y0, Ca=ca))
        out.append(dict(name=f"imposed Pe 0 y0 {y0:g}", flow="imposed", Pe=0.0, eta=1.0,
                        y0=y0, Ca=0.0))
        for eta in (6.8, 680.0):
            out.append(dict(name=f"stokes Pe 0 eta {eta:g} y0 {y0:g}", flow="stokes", Pe=0.0,
                            eta=eta, y0=y0, Ca=0.0))
    base = dict(flow="stokes", Pe=PE, eta=eta_for(0.2), y0=12.0, Ca=0.2)
    out.append(dict(base, name="check dt/2: stokes Ca 0.2 y0 12", dt=0.5))
    out.append(dict(base, name="check L_sub 48: stokes Ca 0.2 y0 12", L_sub=48))
    out.append(dict(base, name="check Lx 128: stokes Ca 0.2 y0 12", Lx=128))
    imp = dict(flow="imposed", Pe=PE, eta=1.0, y0=12.0, Ca=float("nan"))
    out.append(dict(imp, name="check dt/2: imposed y0 12", dt=0.5))
    out.append(dict(imp, name="check L_sub 48: imposed y0 12", L_sub=48))
    out.append(dict(base, name="check Pe 0 dt/2: stokes Pe 0 eta 6.8 y0 12", Pe=0.0, eta=6.8,
                    Ca=0.0, dt=0.5))
    out.append(dict(base, name="check Pe 0 L_sub 48: stokes Pe 0 eta 6.8 y0 12", Pe=0.0,
                    eta=6.8, Ca=0.0, L_sub=48))
    return out


def net_force_flow(s: rustdrops.Simulation) -> dict:
    """The droplet's net force F = sum of f = -phi grad mu over its subdomain (computed here
    in NumPy as the engine does: x periodic inside the box, mirrored y edges, central
    differences). f is the divergence of the Korteweg stress, so in the continuum F_x = 0 for
    any phi (the walls' share, kappa d_x phi d_y phi, vanishes with d_y phi = 0): F_x is a
    lattice error; F_y = the walls' normal stress on the diffuse interface and vapour near
    them, physical in this model, plus lattice error. v_art: the body-weighted velocity of the
    Stokes flow that F alone drives when spread over the body (the domain mean removed, as
    the engine does); v_flow: the body-weighted velocity of the engine's flow (what moves the
    droplet, up to Cahn-Hilliard diffusion)."""
    cfg = s.config
    p, _ = s.box_field(0)
    pad = np.pad(p, ((1, 1), (0, 0)), mode="edge")
    lap = pad[:-2] + pad[2:] + np.roll(p, 1, 1) + np.roll(p, -1, 1) - 4 * p
    mu = cfg.alpha * p * (p * p - 3 * p + 2) - cfg.kappa * lap
    mpad = np.pad(mu, ((1, 1), (0, 0)), mode="edge")
    fxs = float((-p * 0.5 * (np.roll(mu, -1, 1) - np.roll(mu, 1, 1))).sum())
    fys = float((-p * 0.5 * (mpad[2:] - mpad[:-2])).sum())
    w = np.maximum(s.field(0) - 0.2, 0.0)  # the body weight (PHI_BODY = 0.1 phi0)
    w /= w.sum()
    fx, fy = rustdrops.flow.sites_to_faces(fxs * (w - 1.0 / w.size), fys * (w - 1.0 / w.size))
    ux, uy, _ = rustdrops.flow.solve(fx, fy, eta=cfg.eta, G=0.0)

    def body_mean(ux: np.ndarray, uy: np.ndarray) -> tuple[float, float]:
        sx = 0.5 * (ux + np.roll(ux, -1, axis=1))
        sy = 0.5 * (uy[:-1] + uy[1:])
        return float((w * sx).sum()), float((w * sy).sum())

    ax, ay = body_mean(ux, uy)
    ex, ey = body_mean(*s.velocity())
    return dict(Fx=fxs, Fy=fys, v_art_x=ax, v_art_y=ay, v_flow_x=ex, v_flow_y=ey)


def run_case(c: dict) -> tuple[list[dict], str]:
    lx = c.get("Lx", L)
    kw = {k: c[k] for k in ("dt", "L_sub") if k in c}
    cfg = rustdrops.Config(L=L, Lx=lx, d=D, R=R, M=M, Pe=c["Pe"], flow=c["flow"],
                           eta=c["eta"], centers=[(lx / 2, c["y0"])], t_relax=T_RELAX,
                           threads=1, flow_every=1, **kw)
    s = rustdrops.Simulation(cfg)
    s.relax()
    vmax = s.derived()["vmax"]
    rows: list[dict] = []
    note = ""

    def record() -> None:
        o = s.observe().to_pylist()[0]
        ar, tilt = shape(o)
        rb2 = o["area"] / math.pi
        u_disc = 4 * vmax * (o["y"] * (L - o["y"]) - rb2 / 4) / L**2
        extra = net_force_flow(s) if c["flow"] == "stokes" else {}
        rows.append(dict(t=s.t, x=o["x"], y=o["y"], ar=ar, tilt=tilt, area=o["area"],
                         u_disc=u_disc, **extra))

    record()
    try:
        while s.t < T - 1e-9:
            s.advance(EVERY)
            record()
    except EscapeError as e:
        note = f"EscapeError at t = {s.t:g}+: {str(e).split(';')[0]}"
    return rows, note


def slope(t: np.ndarray, y: np.ndarray) -> float:
    if len(t) < 3:
        return float("nan")
    return float(np.polyfit(t, y, 1)[0])


def main_run() -> None:
    RES.mkdir(exist_ok=True)
    t_all = time.time()
    with gzip.open(SERIES_CSV, "wt", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "flow", "Pe", "eta", "Ca", "y0", "t", "x", "y", "ar", "tilt", "area",
                    "u_disc", *EXTRA, "note"])
        for c in cases():
            t0 = time.time()
            rows, note = run_case(c)
            for r in rows:
                w.writerow([c["name"], c["flow"], c["Pe"], f"{c['eta']:.6g}", c["Ca"], c["y0"],
                            r["t"], f"{r['x']:.8f}", f"{r['y']:.8f}", f"{r['ar']:.6f}",
                            f"{r['tilt']:.4f}", int(r["area"]), f"{r['u_disc']:.8e}",
                            *(f"{r[k]:.6e}" if k in r else "" for k in EXTRA), note])
            f.flush()
            print(f"# {c['name']}: {time.time() - t0:.1f} s {note}", flush=True)
    print(f"# total wall time {time.time() - t_all:.0f} s")
    report()


def load() -> dict[str, dict]:
    out: dict[str, dict] = {}
    with gzip.open(SERIES_CSV, "rt", newline="") as f:
        for r in csv.DictReader(f):
            d = out.setdefault(r["case"], dict(meta=r, rows=[]))
            d["rows"].append({k: float(r[k]) if r[k] != "" else float("nan")
                              for k in ("t", "x", "y", "ar", "tilt", "area", "u_disc", *EXTRA)})
    for d in out.values():
        d.update({k: np.array([r[k] for r in d["rows"]]) for k in d["rows"][0]})
    return out


def windows(d: dict) -> list[tuple[float, float, float, float]]:
    """[(v_y, v_x, mean u_disc, mean y)] per window (nan where the run ended before)."""
    out = []
    for a, b in WINDOWS:
        m = (d["t"] >= a) & (d["t"] <= b)
        if d["t"][-1] < b - 1e-9:
            out.append((float("nan"),) * 4)
            continue
        out.append((slope(d["t"][m], d["y"][m]), slope(d["t"][m], d["x"][m]),
                    float(d["u_disc"][m].mean()), float(d["y"][m].mean())))
    return out


def report() -> None:
    data = load()
    wn = " | ".join(f"{a / 1000:g}-{b / 1000:g}k" for a, b in WINDOWS)
    print("\n## lateral drift velocity v_y = dy/dt (1e-6 sites per time unit), least squares "
          "over each window of t (time units after the relaxation); y(T) - y0 total\n")
    print(f"| case | {wn} | y_end - y_start | end |")
    print("|---|" + "---|" * len(WINDOWS) + "---|---|")
    for name, d in data.items():
        ws = windows(d)
        vs = " | ".join("" if math.isnan(v[0]) else f"{v[0] * 1e6:+.2f}" for v in ws)
        print(f"| {name} | {vs} | {d['y'][-1] - d['y'][0]:+.4f} | t = {d['t'][-1]:g} "
              f"{'(escaped)' if d['meta']['note'] else ''} |")
    print("\n## shape and speed: mean over windows 50-100k and 150-200k (imposed: the last 10k "
          "before the end); speed v_x / u_disc(y) (the undisturbed flow over the body disc)\n")
    print("| case | axis ratio | tilt (deg) | v_x / u_disc | y |")
    print("|---|---|---|---|---|")
    for name, d in data.items():
        if float(d["meta"]["Pe"]) == 0:
            continue
        parts = []
        spans = ((50000, 100000), (150000, 200000))
        if d["t"][-1] < T - 1e-9:
            spans = ((d["t"][-1] - 10000, d["t"][-1]),)
        for a, b in spans:
            m = (d["t"] >= a) & (d["t"] <= b)
            vx = slope(d["t"][m], d["x"][m])
            parts.append((d["ar"][m].mean(), d["tilt"][m].mean(), vx / d["u_disc"][m].mean(),
                          d["y"][m].mean(), a, b))
        print(f"| {name} | " + " / ".join(f"{p[0]:.3f}" for p in parts) + " | "
              + " / ".join(f"{p[1]:+.1f}" for p in parts) + " | "
              + " / ".join(f"{p[2]:.4f}" for p in parts) + " | "
              + " / ".join(f"{p[3]:.3f}" for p in parts)
              + ("" if len(parts) > 1 else f" (t = {parts[0][4]:g}-{parts[0][5]:g})") + " |")
    print("\n## lag behind the imposed-flow droplet from the same height (same windows while "
          "it exists): 1 - v_x(stokes) / v_x(imposed); and the time series of the axis ratio\n")
    for y0 in (12.0, 16.0):
        imp = data.get(f"imposed Pe d 50 y0 {y0:g}")
        if imp is None:
            continue
        print(f"y0 = {y0:g}: imposed axis ratio at t = 5k, 10k, 20k, 30k, 40k: "
              + ", ".join(f"{np.interp(t, imp['t'], imp['ar']):.3f}"
                          for t in (5000, 10000, 20000, 30000, 40000) if t <= imp["t"][-1])
              + f"; its run ends at t = {imp['t'][-1]:g}")
        wi = windows(imp)
        for name, d in data.items():
            if not name.startswith("stokes Ca") or not name.endswith(f"y0 {y0:g}"):
                continue
            ws = windows(d)
            lags = " | ".join("" if math.isnan(a[1]) else f"{1 - b[1] / a[1]:+.4f}"
                              for a, b in zip(wi, ws, strict=True))
            print(f"| {name} | {lags} |  axis ratio at 5k, 20k, 200k: "
                  + ", ".join(f"{np.interp(t, d['t'], d['ar']):.3f}"
                              for t in (5000, 20000, 200000)) + " |")
    report_matched()


def local_drift(d: dict, span: float = 10000.0, t_min: float = 20000.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """(y, v_y): least-squares slopes of y(t) over sliding windows of `span` (centres every
    `span` / 2, from t_min), against the mean y of each window."""
    ys, vs = [], []
    a = t_min
    while a + span <= d["t"][-1] + 1e-9:
        m = (d["t"] >= a) & (d["t"] <= a + span)
        ys.append(float(d["y"][m].mean()))
        vs.append(slope(d["t"][m], d["y"][m]))
        a += span / 2
    return np.array(ys), np.array(vs)


def report_matched() -> None:
    data = load()
    heights = (13.0, 14.0, 15.0, 16.0, 16.5, 17.0, 18.0)
    print("\n## drift velocity against height: v_y (1e-6 sites per time unit) at the droplet's "
          "centre height y, from the slopes of y(t) over sliding 10k windows after t = 20k, "
          "interpolated (blank: the run does not pass that height after t = 20k)\n")
    print("| case | " + " | ".join(f"y = {h:g}" for h in heights) + " |")
    print("|---|" + "---|" * len(heights))
    for name, d in data.items():
        if not name.startswith(("stokes Ca", "check dt", "check L")) or "Pe 0" in name:
            continue
        if d["meta"]["flow"] != "stokes":
            continue
        y, v = local_drift(d)
        cells = []
        for h in heights:
            if len(y) > 1 and y.min() <= h <= y.max():
                cells.append(f"{np.interp(h, y, v) * 1e6:+.2f}")
            else:
                cells.append("")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print("\n## the initial-height check: v_y at y = 16.5 from the y0 = 16 run against the y0 = 12 "
          "run's curve extended linearly from its last 30k (1e-6 sites per time unit)\n")
    print("| Ca | y0 = 12, extended to 16.5 (from y = ...) | y0 = 16 at 16.5 | difference |")
    print("|---|---|---|---|")
    for ca in ("0.1", "0.15", "0.2", "0.3", "1"):
        lo, hi = data.get(f"stokes Ca {ca} y0 12"), data.get(f"stokes Ca {ca} y0 16")
        if lo is None or hi is None:
            continue
        y1, v1 = local_drift(lo)
        y2, v2 = local_drift(hi)
        m = y1 >= np.interp(lo["t"][-1] - 30000, lo["t"], lo["y"])
        c = np.polyfit(y1[m], v1[m], 1)
        ext, ref = np.polyval(c, 16.5), np.interp(16.5, y2, v2)
        print(f"| {ca} | {ext * 1e6:+.2f} (from {y1[m].min():.2f}-{y1[m].max():.2f}) | "
              f"{ref * 1e6:+.2f} | {(ext - ref) / ref * 100:+.1f} % |")
    print("\n## what moves the droplet (stokes runs; means over 50-100k / 150-200k): the net "
          "force F of -phi grad mu on the lattice, the velocity v_art its flow alone gives the "
          "body, the body-weighted fluid velocity v_flow; x parts over u_disc, y parts in 1e-6 "
          "sites per time unit\n")
    print("| case | F_x | F_y | v_art_x / u_disc | v_flow_x / u_disc | v_art_y | v_flow_y | "
          "dy/dt |")
    print("|---|---|---|---|---|---|---|---|")
    for name, d in data.items():
        if d["meta"]["flow"] != "stokes":
            continue
        parts = []
        for a, b in ((50000, 100000), (150000, 200000)):
            m = (d["t"] >= a) & (d["t"] <= b)
            parts.append((d["Fx"][m].mean(), d["Fy"][m].mean(),
                          (d["v_art_x"][m] / np.maximum(d["u_disc"][m], 1e-300)).mean(),
                          (d["v_flow_x"][m] / np.maximum(d["u_disc"][m], 1e-300)).mean(),
                          d["v_art_y"][m].mean() * 1e6, d["v_flow_y"][m].mean() * 1e6,
                          slope(d["t"][m], d["y"][m]) * 1e6))
        pe0 = float(d["meta"]["Pe"]) == 0

        def f(k: int, fmt: str, parts: list = parts, pe0: bool = pe0) -> str:
            if pe0 and k in (2, 3):
                return ""
            return " / ".join(f"{p[k]:{fmt}}" for p in parts)
        print(f"| {name} | {f(0, '+.2e')} | {f(1, '+.2e')} | {f(2, '+.4f')} | {f(3, '.4f')} | "
              f"{f(4, '+.2f')} | {f(5, '+.2f')} | {f(6, '+.2f')} |")


def plot() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = load()
    fig, ax = plt.subplots(1, 4, figsize=(16, 4))
    colors = dict(zip(("0.1", "0.15", "0.2", "0.3", "1"), plt.cm.viridis(np.linspace(0, 0.9, 5)),
                      strict=True))
    for name, d in data.items():
        if name.startswith("check"):
            continue
        ls = "-" if name.endswith("y0 12") else "--"
        pe = float(d["meta"]["Pe"])
        ca = name.split()[2] if name.startswith("stokes Ca") else None
        col = colors.get(ca, "k") if ca else ("r" if "imposed" in name else "gray")
        lab = name if ls == "-" else None
        if pe > 0:
            ax[0].plot(d["t"] / 1000, d["y"], ls, color=col, lw=1, label=lab)
            ax[2].plot(d["t"] / 1000, d["ar"], ls, color=col, lw=1, label=lab)
            if ca:
                y, v = local_drift(d)
                ax[1].plot(y, v * 1e6, ls, color=col, lw=1, label=lab)
        else:
            col = dict(imposed="r").get(d["meta"]["flow"], "b" if "6.8" in name else "gray")
            ax[3].plot(d["t"] / 1000, d["y"] - d["y"][0], ls, color=col, lw=1, label=name)
    ax[0].set_ylabel("centre height y (sites)")
    ax[1].set_xlabel("centre height y (sites)")
    ax[1].set_ylabel("v_y (1e-6 sites / time unit), 10k windows after 20k")
    ax[2].set_ylabel("axis ratio")
    ax[2].set_ylim(1, 5)
    ax[3].set_ylabel("y - y(0), Pe = 0")
    for k in (0, 2, 3):
        ax[k].set_xlabel("t / 1000")
    for a in ax:
        a.legend(fontsize=5)
    fig.suptitle("one droplet near a wall, L = 64, d = 2, R = 8, Pe d = 50 (solid: y0 = 12, "
                 "dashed: y0 = 16) and Pe = 0; python benchmarks/wall_droplet.py plot",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(FIG, dpi=72)
    print(FIG, FIG.stat().st_size, "bytes")


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else "run"
    {"run": main_run, "report": report, "plot": plot}[cmd]()
