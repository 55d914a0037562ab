"""Phase diagram from a sweep (SI "Phase Diagram Construction") and the finite-size-scaling
collapse of Psi' (SI "Finite-Size Scaling").

* :func:`find_crossing`: the Pe where an observable crosses a threshold, by linear
  interpolation between the two points (adjacent in Pe) that bracket it. Where the data cross
  more than once, the last crossing is taken: the paper calls a system yielded once <V_par> is
  above the threshold "and remains above this threshold with increasing Pe", and the same rule
  applied to gamma2 gives the last fall below 1.
* :func:`boundaries`: for each d, the crossing of the seed-averaged observable, with
  ``n_boot`` bootstrap resamples over runs (seeds drawn with replacement at each (d, Pe)); the
  boundary is the mean of the resampled crossings, its error their standard deviation (as in
  the SI). With one seed per point the bootstrap error is zero: it measures seed-to-seed
  scatter only.
* :func:`pe_d_mean`, :func:`fit_power_law`: the mean Pe*d on a boundary (paper: 0.39, 3.55) and
  the fit Pe* = A d^-b (paper: Pe* ~ 1/d).
* :func:`fss_fit`: Psi' = L^zeta f(p L^nu), p = Pe/Pe* - 1, by minimising the residual R of
  Bhattacharjee & Seno (2001) with Nelder-Mead; errors by bootstrap over data points.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize

PAPER_PE_D = {"yield": 0.39, "string": 3.55}


# ---------------------------------------------------------------------------- crossings
def find_crossing(pe: Sequence[float], obs: Sequence[float], threshold: float,
                  log_pe: bool = False) -> float:
    """The Pe where ``obs`` crosses ``threshold`` (NaN if it never does)."""
    x = np.asarray(pe, dtype=float)
    y = np.asarray(obs, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    order = np.argsort(x)
    x, y = x[order], y[order]
    s = y - threshold
    idx = [i for i in range(len(x) - 1) if s[i] == 0 or s[i] * s[i + 1] < 0]
    if len(x) and s[-1] == 0:
        return float(x[-1])
    if not idx:
        return math.nan
    i = idx[-1]
    if s[i] == 0:
        return float(x[i])
    xa, xb = (np.log(x[i]), np.log(x[i + 1])) if log_pe else (x[i], x[i + 1])
    xc = xa + (threshold - y[i]) * (xb - xa) / (y[i + 1] - y[i])
    return float(np.exp(xc) if log_pe else xc)


@dataclass
class Boundary:
    d: float
    Pe: float  # bootstrap mean
    Pe_err: float  # bootstrap standard deviation
    Pe_point: float  # crossing of the full-data means
    n_valid: int  # resamples with a crossing


def _group(d: np.ndarray, pe: np.ndarray, obs: np.ndarray) -> dict[float, dict[float, np.ndarray]]:
    out: dict[float, dict[float, list[float]]] = {}
    for di, pi, oi in zip(d, pe, obs, strict=True):
        out.setdefault(float(di), {}).setdefault(float(pi), []).append(float(oi))
    return {k: {p: np.asarray(v) for p, v in sorted(m.items())} for k, m in sorted(out.items())}


def boundaries(d: Sequence[float], pe: Sequence[float], obs: Sequence[float], threshold: float,
               n_boot: int = 500, seed: int = 0, log_pe: bool = False) -> list[Boundary]:
    """One boundary point per d; rows are runs (one per (d, Pe, seed))."""
    rng = np.random.default_rng(seed)
    groups = _group(np.asarray(d, float), np.asarray(pe, float), np.asarray(obs, float))
    out = []
    for dv, by_pe in groups.items():
        pes = np.array(list(by_pe))
        runs = [v[np.isfinite(v)] for v in by_pe.values()]
        means = np.array([v.mean() if len(v) else np.nan for v in runs])
        point = find_crossing(pes, means, threshold, log_pe)
        samples = np.empty(n_boot)
        for b in range(n_boot):
            m = np.array([rng.choice(v, len(v)).mean() if len(v) else np.nan for v in runs])
            samples[b] = find_crossing(pes, m, threshold, log_pe)
        good = samples[np.isfinite(samples)]
        out.append(Boundary(dv, float(good.mean()) if len(good) else math.nan,
                            float(good.std()) if len(good) > 1 else (0.0 if len(good) else
                                                                     math.nan),
                            point, int(len(good))))
    return out


def pe_d_mean(bs: Sequence[Boundary]) -> tuple[float, float, int]:
    """Mean and standard error of Pe*d over the d with a boundary, and how many."""
    v = np.array([b.Pe * b.d for b in bs if math.isfinite(b.Pe)])
    if not len(v):
        return math.nan, math.nan, 0
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(len(v))) if len(v) > 1 else 0.0, \
        int(len(v))


def fit_power_law(d: Sequence[float], pe: Sequence[float]) -> tuple[float, float]:
    """(A, b) of Pe* = A d^-b by least squares in log-log."""
    x = np.log(np.asarray(d, float))
    y = np.log(np.asarray(pe, float))
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return math.nan, math.nan
    slope, icpt = np.polyfit(x[ok], y[ok], 1)
    return float(math.exp(icpt)), float(-slope)


# ---------------------------------------------------------------------------- FSS
def fss_residual(params: Sequence[float], sets: Sequence[tuple[float, np.ndarray, np.ndarray]]
                 ) -> float:
    """R(Pe*, nu, zeta): mean |Psi'_jk L_j^-zeta - L_i(p_jk L_j^nu)| over pairs of sets i != j
    and points k of set j inside the rescaled range of set i (L_i: linear interpolation)."""
    pc, nu, zeta = params
    if pc <= 0:
        return 1e9
    scaled = []
    for L, pe, psi in sets:
        x = (pe / pc - 1.0) * L**nu
        y = psi * L ** (-zeta)
        o = np.argsort(x)
        scaled.append((x[o], y[o]))
    total, n = 0.0, 0
    for i, (xi, yi) in enumerate(scaled):
        for j, (xj, yj) in enumerate(scaled):
            if i == j:
                continue
            inside = (xj >= xi[0]) & (xj <= xi[-1])
            if inside.any():
                total += float(np.abs(yj[inside] - np.interp(xj[inside], xi, yi)).sum())
                n += int(inside.sum())
    if n == 0:
        return 1e9
    # divide by the scale of the data, so that zeta cannot shrink R by shrinking everything
    scale = np.mean([np.mean(np.abs(y)) for _, y in scaled]) or 1.0
    return total / n / scale


@dataclass
class FSSFit:
    Pe_star: float
    nu: float
    zeta: float
    Pe_star_err: float
    nu_err: float
    zeta_err: float
    residual: float


def _fit(sets: Sequence[tuple[float, np.ndarray, np.ndarray]], x0: Sequence[float]
         ) -> tuple[np.ndarray, float]:
    best = None
    # a few restarts: the residual is piecewise linear and Nelder-Mead can stall
    for k in range(4):
        start = np.asarray(x0, float) * (1 + 0.1 * k * np.array([1, -1, 1]))
        r = minimize(fss_residual, start, args=(sets,), method="Nelder-Mead",
                     options={"xatol": 1e-6, "fatol": 1e-10, "maxiter": 4000})
        if best is None or r.fun < best.fun:
            best = r
        x0 = best.x
    assert best is not None
    return best.x, float(best.fun)


def fss_fit(L: Sequence[float], pe: Sequence[float], psi: Sequence[float],
            x0: Sequence[float] = (1.0, -1.0, 0.2), n_boot: int = 50,
            seed: int = 0) -> FSSFit:
    """Fit the collapse of Psi'(Pe, L); errors from ``n_boot`` resamples of the points within
    each L."""
    L_ = np.asarray(L, float)
    pe_ = np.asarray(pe, float)
    psi_ = np.asarray(psi, float)
    sets = [(Lv, pe_[L_ == Lv], psi_[L_ == Lv]) for Lv in np.unique(L_)]
    if len(sets) < 2:
        raise ValueError("fss_fit: needs data at two or more L")
    x, res = _fit(sets, x0)
    rng = np.random.default_rng(seed)
    boots = []
    for _ in range(n_boot):
        bs = []
        for Lv, p, s in sets:
            k = np.unique(rng.integers(0, len(p), len(p)))
            if len(k) < 2:
                k = np.arange(len(p))
            bs.append((Lv, p[k], s[k]))
        boots.append(_fit(bs, x)[0])
    err = np.std(boots, axis=0) if boots else np.full(3, math.nan)
    return FSSFit(float(x[0]), float(x[1]), float(x[2]), float(err[0]), float(err[1]),
                  float(err[2]), res)


# ---------------------------------------------------------------------------- from a sweep
def _columns(out: Path, names: Sequence[str], select: dict[str, Any] | None = None
             ) -> dict[str, np.ndarray]:
    """Columns of a sweep's table (or of a Parquet table given as a file: one row per run,
    e.g. a study's control-subtracted points), keeping only the rows where each ``select`` key
    equals its value (e.g. {"L": 128}: runs at the same (d, Pe) count as seeds otherwise) and
    Pe > 0 (Pe = 0 runs are controls)."""
    import polars as pl

    from .errors import ConfigError
    from .sweep import load_results

    df = pl.read_parquet(out) if out.is_file() else load_results(out)
    for k, v in (select or {}).items():
        if k not in df.columns:
            raise ConfigError(f"--select: no column {k!r} in the sweep table", "--select")
        df = df.filter(pl.col(k) == v)
    if df.height == 0:
        raise ConfigError(f"phase-diagram: no runs in {out} match {select}", "--select")
    if "Pe" in df.columns:
        # a Pe = 0 run is a control (nothing drives it; its V_par is the creep of the relaxed
        # state): it would bracket a crossing between Pe = 0 and the smallest drive
        df = df.filter(pl.col("Pe").cast(float) > 0)
        if df.height == 0:
            raise ConfigError(f"phase-diagram: {out} has only Pe = 0 runs", "Pe")
    missing = [n for n in names if n not in df.columns]
    if missing:
        raise ConfigError(f"phase-diagram: {out} observables lack column(s) {missing} "
                          f"(have: {', '.join(df.columns)})", missing[0])
    return {n: df[n].cast(float).to_numpy() for n in names}


def phase_table(out: str | Path, yield_obs: str = "V_par", yield_thr: float = 2.5e-3,
                string_obs: str = "gamma2", string_thr: float = 1.0, n_boot: int = 500,
                seed: int = 0, select: dict[str, Any] | None = None) -> dict[str, Any]:
    """Both boundaries of a sweep directory, their mean Pe*d and the Pe*(d) power law. All
    runs at one (d, Pe) are treated as seeds: fix any other varying key with ``select``."""
    out = Path(out)
    c = _columns(out, ["d", "Pe", yield_obs, string_obs], select)
    res: dict[str, Any] = {"data": c}
    for name, obs, thr in (("yield", yield_obs, yield_thr), ("string", string_obs, string_thr)):
        bs = boundaries(c["d"], c["Pe"], c[obs], thr, n_boot, seed)
        res[name] = {"observable": obs, "threshold": thr, "boundaries": bs,
                     "Pe_d": pe_d_mean(bs),
                     "power_law": fit_power_law([b.d for b in bs], [b.Pe for b in bs])}
    return res


def write_boundaries(res: dict[str, Any], path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = []
    for name in ("yield", "string"):
        r = res[name]
        for b in r["boundaries"]:
            rows.append({"boundary": name, "observable": r["observable"],
                         "threshold": float(r["threshold"]), "d": b.d, "Pe": b.Pe,
                         "Pe_err": b.Pe_err, "Pe_point": b.Pe_point, "Pe_d": b.Pe * b.d,
                         "n_boot_valid": b.n_valid})
    schema = pa.schema([("boundary", pa.string()), ("observable", pa.string()),
                        ("threshold", pa.float64()), ("d", pa.float64()), ("Pe", pa.float64()),
                        ("Pe_err", pa.float64()), ("Pe_point", pa.float64()),
                        ("Pe_d", pa.float64()), ("n_boot_valid", pa.int64())])
    pq.write_table(pa.Table.from_pylist(rows, schema=schema), path)


def plot_phase_diagram(res: dict[str, Any], path: Path, title: str = "") -> None:
    """Runs coloured by phase, boundaries with bootstrap error bars, dashed Pe = <Pe d>/d."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = res["data"]
    y, s = res["yield"], res["string"]
    stuck = c[y["observable"]] < y["threshold"]
    stringlike = ~stuck & (c[s["observable"]] < s["threshold"])
    pinned = ~stuck & ~stringlike
    fig, ax = plt.subplots(figsize=(4.6, 3.8), dpi=150)
    yo, yt, so, st = y["observable"], y["threshold"], s["observable"], s["threshold"]
    for mask, col, lab in ((stuck, "#3b5fc0", f"stuck ({yo} < {yt:g})"),
                           (pinned, "#f0a030", f"self-pinned ({so} >= {st:g})"),
                           (stringlike, "#c03b3b", f"string-like ({so} < {st:g})")):
        ax.scatter(c["d"][mask], c["Pe"][mask], s=18, c=col, label=lab, zorder=3,
                   edgecolors="k", linewidths=0.3)
    dd = np.geomspace(c["d"].min() / 1.3, c["d"].max() * 1.3, 50)
    for r, col, lab in ((y, "tab:blue", "yielding"), (s, "tab:red", "string-like")):
        bs = [b for b in r["boundaries"] if math.isfinite(b.Pe)]
        if bs:
            ax.errorbar([b.d for b in bs], [b.Pe for b in bs], yerr=[b.Pe_err for b in bs],
                        color=col, lw=1.5, marker="o", ms=3, capsize=2,
                        label=f"{lab}: {r['observable']} = {r['threshold']:g}")
            m = r["Pe_d"][0]
            ax.plot(dd, m / dd, "--", color=col, lw=1,
                    label=f"Pe d = {m:.3g}")
    for name, col in (("yield", "tab:blue"), ("string", "tab:red")):
        ax.plot(dd, PAPER_PE_D[name] / dd, ":", color=col, lw=0.8, alpha=0.7)
    ax.plot([], [], ":", color="gray", label="paper: Pe d = 0.39, 3.55")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("deformability d")
    ax.set_ylabel("Pe")
    if title:
        ax.set_title(title, fontsize=8)
    ax.legend(fontsize=6, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_pe_star(res: dict[str, Any], path: Path) -> None:
    """Pe*(d) of the yielding boundary (Fig. 1b inset) with the fitted power law."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3.4, 2.8), dpi=150)
    for name, col in (("yield", "tab:blue"), ("string", "tab:red")):
        bs = [b for b in res[name]["boundaries"] if math.isfinite(b.Pe)]
        if not bs:
            continue
        d = np.array([b.d for b in bs])
        ax.errorbar(d, [b.Pe for b in bs], yerr=[b.Pe_err for b in bs], fmt="o", color=col,
                    ms=3, capsize=2, label=f"{name} ({res[name]['observable']})")
        A, b = res[name]["power_law"]
        if math.isfinite(A):
            dd = np.geomspace(d.min(), d.max(), 20)
            ax.plot(dd, A * dd**-b, "-", color=col, lw=0.8, label=f"{A:.2g} d^-{b:.2f}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("d")
    ax.set_ylabel("Pe*")
    if ax.get_legend_handles_labels()[0]:  # nothing to label where no boundary was found
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def phase_diagram_command(args: argparse.Namespace) -> int:
    out = args.out or (args.dir.parent if args.dir.is_file() else args.dir)
    out.mkdir(parents=True, exist_ok=True)
    from .config import parse_value
    from .errors import ConfigError

    select: dict[str, Any] = {}
    for item in args.select:
        if "=" not in item:
            raise ConfigError(f"--select: expected KEY=VALUE, got {item!r}", "--select")
        k, v = item.split("=", 1)
        select[k.strip()] = parse_value(v.strip())
    res = phase_table(args.dir, args.yield_observable, args.yield_threshold,
                      args.string_observable, args.string_threshold, args.bootstrap, args.seed,
                      select)
    write_boundaries(res, out / "phase_boundaries.parquet")
    plot_phase_diagram(res, out / "phase_diagram.png")
    plot_pe_star(res, out / "Pe_star.png")
    for name in ("yield", "string"):
        r = res[name]
        print(f"{name} boundary ({r['observable']} = {r['threshold']:g}):")
        c = res["data"]
        for b in r["boundaries"]:
            if math.isfinite(b.Pe):
                print(f"  d = {b.d:<6g} Pe* = {b.Pe:.4g} +- {b.Pe_err:.2g}  (Pe*d = "
                      f"{b.Pe * b.d:.3g})")
                continue
            v = c[r["observable"]][np.isclose(c["d"], b.d)]
            v = v[np.isfinite(v)]
            side = "above" if len(v) and v.min() > r["threshold"] else (
                "below" if len(v) and v.max() < r["threshold"] else "on both sides")
            print(f"  d = {b.d:<6g} no crossing: {r['observable']} {side} {r['threshold']:g} "
                  f"at all {len(v)} Pe (range {v.min():.3g} .. {v.max():.3g})" if len(v) else
                  f"  d = {b.d:<6g} no data")
        m, e, n = r["Pe_d"]
        A, bexp = r["power_law"]
        print(f"  mean Pe*d = {m:.3g} +- {e:.2g} over {n} d (paper: {PAPER_PE_D[name]}); "
              f"Pe* = {A:.3g} d^-{bexp:.3g}")
    if args.fss:
        c = _columns(args.dir, ["d", "Pe", "L", "Psi_prime"],
                     {k: v for k, v in select.items() if k != "L"})
        sel = np.ones(len(c["d"]), bool) if args.fss_d is None else np.isclose(c["d"],
                                                                              args.fss_d)
        f = fss_fit(c["L"][sel], c["Pe"][sel], c["Psi_prime"][sel])
        print(f"FSS: Pe* = {f.Pe_star:.4g}({f.Pe_star_err:.2g}), nu = {f.nu:.3g}"
              f"({f.nu_err:.2g}), zeta = {f.zeta:.3g}({f.zeta_err:.2g}), R = {f.residual:.3g} "
              "(paper at d = 0.5: 0.763(9), -1.36(1), 0.215(7))")
    print(f"wrote {out / 'phase_boundaries.parquet'}, {out / 'phase_diagram.png'}, "
          f"{out / 'Pe_star.png'}")
    return 0
