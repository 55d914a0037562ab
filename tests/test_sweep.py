"""Sweeps (on a real Dask LocalCluster), the phase-boundary finder with its bootstrap, and the
finite-size-scaling fit."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import polars as pl
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import rustdrops
from rustdrops import Config
from rustdrops.cli import main
from rustdrops.errors import ConfigError
from rustdrops.phase import (
    boundaries,
    find_crossing,
    fit_power_law,
    fss_fit,
    fss_residual,
    pe_d_mean,
    phase_table,
)
from rustdrops.run import run
from rustdrops.sweep import (
    StepCost,
    SweepSpec,
    cost_key,
    dry_run,
    expand,
    format_value,
    harmonise,
    load_results,
    measure_cost,
    measure_costs,
    measure_overhead,
    overhead_key,
    pack_longest_first,
    point_state,
    run_sweep,
    site_updates,
    unify_observables,
)

TINY = {"L": 48, "t_relax": 50, "t_sim": 200, "sample_every": 10}


# ---------------------------------------------------------------------------- layout
def test_expand_layout_formatting_and_dedupe() -> None:
    spec = SweepSpec.from_dict({
        "base": TINY,
        "grid": {"seed": [0, 1]},
        "points": [{"d": 0.1, "Pe": [1, 2.5]}, {"d": 1, "Pe": 3}, {"d": 0.1, "Pe": 1.0}],
    })
    pts = expand(spec)
    rels = [p.relpath for p in pts]
    # points keys first, then grid keys; floats always as their repr (int-valued too)
    assert rels == ["d=0.1/Pe=1.0/seed=0", "d=0.1/Pe=1.0/seed=1", "d=0.1/Pe=2.5/seed=0",
                    "d=0.1/Pe=2.5/seed=1", "d=1.0/Pe=3.0/seed=0", "d=1.0/Pe=3.0/seed=1"]
    assert all(p.config.checkpoint_every > 0 for p in pts)  # killed points can resume
    assert format_value("L", 64) == "64" and format_value("eps", 1e-5) == "1e-05"
    spec2 = SweepSpec.from_dict({"base": TINY, "grid": {"Pe": [1, 2], "d": [0.5]},
                                 "sweep": {"layout": ["d", "Pe"]}})
    assert expand(spec2)[0].relpath == "d=0.5/Pe=1.0"
    with pytest.raises(ConfigError, match="unknown config key"):
        SweepSpec.from_dict({"grid": {"Pee": [1]}})
    with pytest.raises(ConfigError, match="only be set in"):
        SweepSpec.from_dict({"grid": {"frozen": [[0]]}})
    with pytest.raises(ConfigError, match="point"):
        expand(SweepSpec.from_dict({"base": TINY, "grid": {"d": [-1.0]}}))
    assert site_updates(pts[0].config) == pts[0].config.n_droplets * pts[0].config.L_sub_**2 \
        * math.ceil(250 / pts[0].config.dt_)


def test_hive_scan_has_one_dtype_per_column(tmp_path: Path) -> None:
    # an observables file whose hive columns have other types than the path implies (an int
    # Pe, a string seed) is harmonised to the config's types; then one scan reads all
    for pe, seed in ((2.0, 0), (2.5, 1)):
        d = tmp_path / f"Pe={format_value('Pe', pe)}" / f"seed={seed}"
        d.mkdir(parents=True)
        f = d / "observables.parquet"
        pq.write_table(pa.table({"Pe": [int(pe)], "seed": [str(seed)], "V_par": [0.1]}), f)
        harmonise(f, {"Pe": pe, "seed": seed})
    df = load_results(tmp_path)
    assert df.schema["Pe"] == pl.Float64 and df.schema["seed"] == pl.Int64
    assert sorted(df["Pe"].to_list()) == [2.0, 2.5]
    # files with different columns (an optional config key set in one run only, an int in one
    # and a float in the other) cannot share a plain scan until unified
    f0, f1 = sorted(tmp_path.glob("**/observables.parquet"))
    pq.write_table(pq.read_table(f0).append_column("mu_area", pa.array([1.0]))
                   .append_column("n", pa.array([3])), f0)
    pq.write_table(pq.read_table(f1).append_column("n", pa.array([2.5])), f1)
    with pytest.raises(pl.exceptions.PolarsError):
        pl.scan_parquet(str(tmp_path / "**" / "observables.parquet"),
                        hive_partitioning=True).collect()
    assert unify_observables(tmp_path) == 2
    df = pl.scan_parquet(str(tmp_path / "**" / "observables.parquet"),
                         hive_partitioning=True).collect().sort("Pe")
    assert df["mu_area"].to_list() == [1.0, None] and df.schema["n"] == pl.Float64
    assert unify_observables(tmp_path) == 0


# ---------------------------------------------------------------------------- end to end
KILL_SCRIPT = """
import os, signal, sys
from rustdrops import Config
from rustdrops.run import run
cfg = Config.load(sys.argv[1])
stride = cfg.checkpoint_every // cfg.sample_every
def bomb(done, total):
    if done == 2 * stride + 1:  # after the second checkpoint: a real kill -9 mid-run
        os.kill(os.getpid(), signal.SIGKILL)
run(cfg, sys.argv[2], on_sample=bomb)
"""


def test_sweep_end_to_end_on_localcluster_with_kill_and_resume(tmp_path: Path) -> None:
    spec = SweepSpec.from_dict({
        "base": {**TINY, "checkpoint_every": 40},
        "grid": {"d": [0.5, 1.0], "Pe": [2.0, 4.0]},
        "analysis": {"t_eq": 50},
    })
    out = tmp_path / "sweep"
    pts = {p.relpath: p for p in expand(spec)}
    killed = pts["d=0.5/Pe=2.0"]
    kdir = out / killed.relpath
    kdir.mkdir(parents=True)
    cfgfile = tmp_path / "killed.toml"
    killed.config.replace(threads=1).save(cfgfile)
    proc = subprocess.run([sys.executable, "-c", KILL_SCRIPT, str(cfgfile), str(kdir)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == -9, proc.stderr
    assert (kdir / "checkpoint.bin").is_file() and not (kdir / "trajectory.parquet").exists()
    assert point_state(kdir) == "resume"
    # a point whose directory holds another run fails, and must not stop the others
    bad = out / "d=1.0/Pe=4.0"
    bad.mkdir(parents=True)
    Config(**TINY, d=1.0, Pe=4.0, seed=7).save(bad / "config.toml")

    logs: list[str] = []
    assert dry_run(spec, out, workers=2, rate=1e8, log=logs.append)["todo"] == 4
    res = run_sweep(spec, out, workers=2, log=logs.append)
    assert res["d=0.5/Pe=2.0"]["status"] == "resumed"
    assert res["d=0.5/Pe=4.0"]["status"] == "done" and res["d=1.0/Pe=2.0"]["status"] == "done"
    assert res["d=1.0/Pe=4.0"]["status"] == "failed"
    assert "different config" in (bad / "error.txt").read_text()
    assert any("[4/4]" in s for s in logs)
    status = pl.read_parquet(out / "sweep_status.parquet")
    assert status.filter(pl.col("path") == "d=1.0/Pe=4.0")["status"][0] == "failed"

    # the resumed trajectory equals an uninterrupted run's
    ref = run(killed.config.replace(threads=1), tmp_path / "ref")
    got = pq.read_table(kdir / "trajectory.parquet")
    assert got.equals(ref)

    df = load_results(out).sort("d", "Pe")
    assert df.height == 3
    assert df.schema["d"] == pl.Float64 and df.schema["Pe"] == pl.Float64
    assert df.select("d", "Pe").rows() == [(0.5, 2.0), (0.5, 4.0), (1.0, 2.0)]
    # no stuck regime in this model: droplets move with a fraction of the flow
    assert (df["V_par"] / df["Pe"]).min() > 0.3
    # re-running skips the finished points and does not start a cluster for them
    # (the failed point is retried from scratch once its conflicting run is gone)
    (bad / "config.toml").unlink()
    assert point_state(bad) == "failed"
    # ... and joins a running scheduler given its address
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0") as ext:
        again = run_sweep(spec, out, scheduler=ext.scheduler_address, log=logs.append)
    assert [again[k]["status"] for k in sorted(again)] == ["skipped", "skipped", "skipped",
                                                           "done"]
    assert not (bad / "error.txt").exists() and point_state(bad) == "done"


def test_finished_run_of_another_config_is_a_conflict_not_a_result(tmp_path: Path) -> None:
    # same directory (layout keys equal), a key outside the layout differs: never skipped
    spec = SweepSpec.from_dict({"base": {**TINY, "eps": 0.04}, "grid": {"Pe": [1.0]}})
    d = tmp_path / "Pe=1.0"
    d.mkdir()
    cfg = expand(spec)[0].config
    # the area terms do not enter Cahn-Hilliard: not a conflict
    cfg.replace(mu_area=3.0, area_constraint="lagrange").save(d / "config.toml")
    pq.write_table(pa.table({"Pe": [1.0]}), d / "observables.parquet")
    assert run_sweep(spec, tmp_path, log=lambda s: None)["Pe=1.0"]["status"] == "skipped"
    cfg.replace(eps=0.05).save(d / "config.toml")
    pq.write_table(pa.table({"Pe": [1.0]}), d / "observables.parquet")
    res = run_sweep(spec, tmp_path, workers=1, log=lambda s: None)
    assert res["Pe=1.0"]["status"] == "failed" and "different config" in res["Pe=1.0"]["error"]


def test_cli_sweep_dry_run_and_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                      ) -> None:
    f = tmp_path / "s.toml"
    f.write_text(textwrap.dedent("""
        [base]
        L = 48
        t_relax = 50
        t_sim = 100
        sample_every = 10
        [grid]
        Pe = [1.0, 2.0]
    """))
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--dry-run"]) == 0
    o = capsys.readouterr().out
    assert "Pe=1.0" in o and "site-updates" in o and "2 to run" in o
    # measured for real: one class (Pe does not change the cost), said in the summary
    assert "estimated from a short measured rate of each point's own numerics (1 class " \
        "measured" in o
    f.write_text("[grid]\nPee = [1.0]\n")
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--dry-run"]) == 2
    assert "error: grid.Pee: unknown config key" in capsys.readouterr().err


# ---------------------------------------------------------------------------- dry-run cost
def _fake_cost(s_per_step: float) -> StepCost:
    return StepCost(s_per_step=s_per_step, s_per_relax_step=s_per_step / 2, s_per_sample=1e-3,
                    s_per_heavy_sample=5e-3, site_rate=1.0 / s_per_step, steps_timed=100,
                    seconds=0.01)


def test_dry_run_estimates_each_point_from_its_own_class(tmp_path: Path) -> None:
    # d = 0.1 (dt 0.25) and d = 1 (dt 1): two classes; Pe and seed change nothing per step
    base = {**TINY, "snapshot_every": 50, "overlap_every": 0}
    spec = SweepSpec.from_dict({"base": base, "grid": {"seed": [0, 1]},
                                "points": [{"d": [0.1, 1.0], "Pe": [1.0, 2.0]}]})
    rates = {0.25: 2e-3, 1.0: 5e-3}  # seconds per step, known
    calls: list[Config] = []

    def fake(cfg: Config) -> StepCost:
        calls.append(cfg)
        assert cfg.threads == 1  # as a sweep worker runs it
        return _fake_cost(rates[cfg.dt_])

    logs: list[str] = []
    res = dry_run(spec, tmp_path / "o", workers=3, log=logs.append, measure=fake)
    assert len(calls) == 2 and len(res["classes"]) == 2
    assert sorted(c["points"] for c in res["classes"]) == [4, 4]
    for p in expand(spec):
        dt = p.config.dt_
        s = rates[dt]
        # 50 relax steps at half the cost, t_sim + 1 with the flow on, 21 samples of which 5
        # (every 50 time units from t = 0) take a snapshot
        want = (50 / dt) * s / 2 + (201 / dt) * s + 21 * 1e-3 + 5 * 5e-3
        assert res["estimates"][p.relpath] == pytest.approx(want)
        assert res["classes"][res["class_of"][p.relpath]]["s_per_step"] == s
        line = next(x for x in logs if x.strip().startswith(p.relpath))
        assert f"est {want:.3g} s" in line and f"{s:.3g} s/step" in line
    est = sorted(res["estimates"].values(), reverse=True)
    assert est[0] != est[-1]  # the two classes differ
    assert res["core_seconds"] == pytest.approx(sum(est))
    # longest first onto 3 workers: the four d = 0.1 points (1.9 s each) and the four
    # d = 1 points (1.2 s each): loads 1.9 + 1.9, 1.9 + 1.2 + 1.2 twice (in some order)
    assert res["wall_seconds"] == pytest.approx(est[0] + est[4] + est[6])
    assert res["wall_seconds"] > res["core_seconds"] / 3
    assert "each point's own numerics (2 classes measured" in logs[-1]
    assert "on 3 worker(s)" in logs[-1]
    # a point resumed from its checkpoint costs what is left of it
    p = expand(spec)[0]
    d = tmp_path / "o" / p.relpath
    d.mkdir(parents=True)
    head = json.dumps({"samples_done": 10, "part": 0, "t": 100.0}).encode()
    (d / "checkpoint.bin").write_bytes(len(head).to_bytes(8, "little") + head + b"state")
    again = dry_run(spec, tmp_path / "o", workers=3, log=lambda s: None, measure=fake)
    s = rates[p.config.dt_]
    left = (101 / p.config.dt_) * s + 11 * 1e-3 + 3 * 5e-3
    assert again["estimates"][p.relpath] == pytest.approx(left)
    # a given rate is used for every point, as before, and said so; nothing is measured
    calls.clear()
    glob = dry_run(spec, tmp_path / "g", workers=2, rate=1e8, log=logs.append, measure=fake)
    assert not calls and glob["classes"] == [] and glob["rate"] == 1e8
    for q in expand(spec):
        assert glob["estimates"][q.relpath] == pytest.approx(site_updates(q.config) / 1e8)
    assert "given rate" in logs[-1] and "own numerics" not in logs[-1]


def test_cost_key_groups_what_costs_the_same() -> None:
    c = Config(**TINY, d=0.5, Pe=1.0, threads=1)
    same = [c.replace(Pe=2.0), c.replace(seed=3), c.replace(t_sim=400, t_relax=10),
            c.replace(eps=0.04, M=0.2)]  # dt stays 0.5
    assert all(cost_key(x) == cost_key(c) for x in same)
    other = [c.replace(d=0.1),                      # dt 0.25
             c.replace(flow="stokes"),              # the solve
             c.replace(Pe=12.8 / 0.5),              # a larger box at Pe d = 12.8
             c.replace(integrator="imex"), c.replace(laplacian="9pt"), c.replace(L=64),
             c.replace(threads=2)]
    assert {cost_key(x) for x in other} | {cost_key(c)} == {cost_key(x) for x in [c, *other]}
    assert all(cost_key(x) != cost_key(c) for x in other)
    assert len({cost_key(x) for x in other}) == len(other)


def test_pack_longest_first() -> None:
    loads = pack_longest_first([1.0, 10.0, 1.0], 2)
    assert sorted(loads) == [2.0, 10.0]  # total / 2 = 6 would hide the long point
    loads = pack_longest_first([5.0, 4.0, 3.0, 3.0, 3.0], 2)
    assert sum(loads) == 18.0 and max(loads) == 10.0  # LPT (optimum 9, bound 4/3)
    assert pack_longest_first([], 3) == [0.0, 0.0, 0.0]


def test_measure_cost_on_a_tiny_scene() -> None:
    cfg = Config(**TINY, threads=1)
    c = measure_cost(cfg, seconds=0.1)
    assert 0 < c.s_per_step < 0.1 and math.isfinite(c.site_rate) and c.site_rate > 0
    assert c.site_rate == pytest.approx(cfg.n_droplets * cfg.L_sub_**2 / c.s_per_step)
    assert c.s_per_relax_step > 0 and c.s_per_sample >= 0 and c.s_per_heavy_sample >= 0
    assert c.steps_timed >= 3 * 16 and 0 < c.seconds < 30
    assert c.point_seconds(cfg) > (TINY["t_sim"] / cfg.dt_) * c.s_per_step
    # interleaved over two classes (the dry-run's default): one cost each, in order
    both = measure_costs([cfg, cfg.replace(d=1.0)], seconds=0.1)
    assert len(both) == 2 and all(b.s_per_step > 0 and b.steps_timed > 0 for b in both)
    assert both[0].steps_timed % (5 * 2) == 0  # five chunks of whole time units (dt 0.5)


# ---------------------------------------------------------------------------- boundaries
def test_find_crossing_interpolates_and_takes_last_crossing() -> None:
    pe = [1.0, 2.0, 4.0, 8.0]
    assert find_crossing(pe, [0.0, 1.0, 3.0, 7.0], 2.0) == pytest.approx(3.0)
    # unsorted input, decreasing observable
    assert find_crossing([4.0, 1.0, 2.0], [0.5, 3.0, 2.0], 1.0) == pytest.approx(10 / 3)
    # rises, falls back, rises again: "remains above with increasing Pe" -> last crossing
    assert find_crossing(pe, [0.0, 2.0, 0.0, 2.0], 1.0) == pytest.approx(6.0)
    assert math.isnan(find_crossing(pe, [0.0, 0.1, 0.2, 0.3], 1.0))
    assert find_crossing([1.0, 4.0], [0.0, 2.0], 1.0, log_pe=True) == pytest.approx(2.0)


def test_bootstrap_boundaries_recover_known_crossings() -> None:
    rng = np.random.default_rng(1)
    ds, pes, obs = [], [], []
    truth = {d: 0.39 / d for d in (0.1, 0.5, 1.0, 3.0)}
    for d, pc in truth.items():
        for pe in pc * np.array([0.25, 0.5, 0.8, 1.25, 2.0, 4.0]):
            for _ in range(8):  # seeds: observable linear in Pe plus seed-to-seed noise
                ds.append(d)
                pes.append(pe)
                obs.append(1e-3 * (pe / pc) + rng.normal(0, 2e-4))
    bs = boundaries(ds, pes, obs, threshold=1e-3, n_boot=500, seed=0)
    for b in bs:
        pc = truth[b.d]
        assert b.n_valid == 500
        assert 0 < b.Pe_err < 0.2 * pc
        assert abs(b.Pe - pc) < 3 * b.Pe_err + 0.02 * pc
    m, e, n = pe_d_mean(bs)
    assert n == 4 and abs(m - 0.39) < 0.05
    A, b = fit_power_law([x.d for x in bs], [x.Pe for x in bs])
    assert b == pytest.approx(1.0, abs=0.1)
    # one seed per point: the bootstrap has nothing to resample
    one = boundaries([1.0] * 3, [1.0, 2.0, 3.0], [0.0, 1.0, 2.0], 0.5, n_boot=20)
    assert one[0].Pe == pytest.approx(1.5) and one[0].Pe_err == 0.0


# ---------------------------------------------------------------------------- FSS
def test_fss_fit_recovers_known_exponents() -> None:
    pc, nu, zeta = 0.76, 0.5, 0.2
    L, P, S = [], [], []
    for Lv in (32.0, 64.0, 128.0):
        pe = pc * (1 + np.linspace(-0.5, 0.5, 15))
        x = (pe / pc - 1) * Lv**nu
        L += [Lv] * len(pe)
        P += list(pe)
        S += list(Lv**zeta / (1 + np.exp(-x)))
    sets = [(Lv, np.array(P[i * 15:(i + 1) * 15]), np.array(S[i * 15:(i + 1) * 15]))
            for i, Lv in enumerate((32.0, 64.0, 128.0))]
    assert fss_residual((pc, nu, zeta), sets) < fss_residual((pc * 1.05, nu, zeta), sets)
    f = fss_fit(L, P, S, x0=(0.9, 0.7, 0.1), n_boot=4)
    assert f.Pe_star == pytest.approx(pc, rel=0.01)
    assert f.nu == pytest.approx(nu, abs=0.03)
    assert f.zeta == pytest.approx(zeta, abs=0.02)
    assert np.isfinite([f.Pe_star_err, f.nu_err, f.zeta_err]).all()


def test_phase_diagram_cli_on_synthetic_sweep(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    # a hive-layout sweep directory with known boundaries: V_par crosses 2.5e-3 at Pe d = 0.4
    # and gamma2 crosses 1 at Pe d = 4
    for d in (0.1, 1.0):
        for x in (0.1, 0.2, 0.8, 2.0, 3.0, 5.0, 16.0):
            pe = x / d
            for seed in (0, 1):
                run_dir = tmp_path / f"d={d!r}" / f"Pe={pe!r}" / f"seed={seed}"
                run_dir.mkdir(parents=True)
                v = 2.5e-3 * x / 0.4 * (1 + 0.01 * seed)
                g = 1.0 * 4.0 / x
                pq.write_table(pa.table({"d": [d], "Pe": [pe], "seed": [seed],
                                         "V_par": [v], "gamma2": [g]}),
                               run_dir / "observables.parquet")
    # a Pe = 0 control beside them is left out (its V_par is the creep, not a response)
    for seed in (0, 1):
        ctrl = tmp_path / "d=0.1" / "Pe=0.0" / f"seed={seed}"
        ctrl.mkdir(parents=True)
        pq.write_table(pa.table({"d": [0.1], "Pe": [0.0], "seed": [seed], "V_par": [0.0],
                                 "gamma2": [50.0]}), ctrl / "observables.parquet")
    data = phase_table(tmp_path, n_boot=5)["data"]
    assert len(data["Pe"]) == 2 * 2 * 7 and data["Pe"].min() > 0
    assert main(["phase-diagram", str(tmp_path), "--bootstrap", "50"]) == 0
    out = capsys.readouterr().out
    assert "mean Pe*d" in out
    t = pl.read_parquet(tmp_path / "phase_boundaries.parquet")
    y = t.filter(pl.col("boundary") == "yield")
    s = t.filter(pl.col("boundary") == "string")
    assert np.allclose(y["Pe_d"].to_numpy(), 0.4, rtol=0.02)
    assert np.allclose(s["Pe_d"].to_numpy(), 4.25)  # linear interpolation of 4/x
    assert (tmp_path / "phase_diagram.png").stat().st_size > 1000
    assert (tmp_path / "Pe_star.png").is_file()
    assert main(["phase-diagram", str(tmp_path), "--bootstrap", "5", "--select", "seed=1",
                 "--out", str(tmp_path / "s1")]) == 0
    assert pl.read_parquet(tmp_path / "s1" / "phase_boundaries.parquet").height == 4
    capsys.readouterr()
    assert main(["phase-diagram", str(tmp_path), "--select", "seed=9"]) == 2
    assert "no runs" in capsys.readouterr().err
    # the same runs as one Parquet table (a study's own, e.g. control-subtracted, points):
    # the same boundaries, written beside the table
    table = tmp_path / "tab" / "points.parquet"
    table.parent.mkdir()
    load_results(tmp_path).write_parquet(table)
    assert main(["phase-diagram", str(table), "--bootstrap", "50"]) == 0
    t2 = pl.read_parquet(table.parent / "phase_boundaries.parquet")
    assert np.allclose(t2.filter(pl.col("boundary") == "yield")["Pe_d"].to_numpy(), 0.4,
                       rtol=0.02)


def test_phase_diagram_without_a_crossing_says_so(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    # every run flows and none is string-like: no boundary, said per d, and the figures are
    # written without a warning (the Pe* plot has nothing to label)
    rows = [{"d": 0.5, "Pe": pe, "seed": s, "V_par": 0.6 * pe, "gamma2": -0.5}
            for pe in (0.1, 0.4, 1.6, 6.4) for s in (0, 1, 2)]
    table = tmp_path / "points.parquet"
    pl.DataFrame(rows).write_parquet(table)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["phase-diagram", str(table), "--bootstrap", "20"]) == 0
    out = capsys.readouterr().out
    assert "no crossing: V_par above 0.0025 at all 12 Pe" in out
    assert "no crossing: gamma2 below 1 at all 12 Pe" in out
    assert (tmp_path / "Pe_star.png").stat().st_size > 1000


def test_slurm_section_builds_a_job_script() -> None:
    """No SLURM needed: the cluster object only writes the job script it would submit (the
    test extra installs dask-jobqueue, so this runs in CI)."""
    from rustdrops.sweep import slurm_cluster

    c = slurm_cluster({"type": "slurm", "queue": "compute", "cores": 4, "memory": "8GB",
                       "walltime": "01:00:00", "jobs": 2, "account": "proj"})
    try:
        script = c.job_script()
    finally:
        c.close()
    assert "-p compute" in script and "-A proj" in script and "-t 01:00:00" in script
    assert "--nthreads 1" in script and "--nworkers 4" in script  # one thread per simulation
    with pytest.raises(ConfigError, match="only 'slurm'"):
        slurm_cluster({"type": "pbs"})


def test_point_overhead_enters_every_point_and_is_measured_per_output_class(tmp_path: Path
                                                                         ) -> None:
    """The set-up, output files and analysis of a point (StepCost.s_per_point and
    s_per_output_sample) add to the estimate once per point and once per sample (all of them:
    the analysis reads the whole trajectory, also for a resumed point); measure_overhead runs
    the point itself, cut to a few steps, and measures both as non-negative numbers; points
    that differ only in their numerics share one overhead class."""
    cfg = Config(**TINY)
    bare = _fake_cost(1e-3)
    with_over = StepCost(**{**bare.__dict__, "s_per_point": 2.0, "s_per_output_sample": 0.01})
    n = 21  # samples of t_sim = 200 every 10
    assert with_over.point_seconds(cfg) - bare.point_seconds(cfg) == pytest.approx(2.0 + 0.01 * n)
    resumed = (with_over.point_seconds(cfg, t_done=100.0, samples_done=10)
               - bare.point_seconds(cfg, t_done=100.0, samples_done=10))
    assert resumed == pytest.approx(2.0 + 0.01 * n)
    one = cfg.replace(threads=1)
    fixed, per = measure_overhead(one, measure_cost(one))
    assert math.isfinite(fixed) and math.isfinite(per) and fixed >= 0 and per >= 0
    assert fixed + per * n > 0  # writing and analysing a run is not free
    assert overhead_key(cfg) == overhead_key(cfg.replace(numerics="fast", d=2.0, Pe=0.5))
    assert overhead_key(cfg) != overhead_key(cfg.replace(L=64))
    assert overhead_key(cfg) != overhead_key(cfg.replace(snapshot_every=0))


def test_run_sweep_starts_the_longest_points_first(tmp_path: Path) -> None:
    """One worker runs the points longest first (site-updates), the order the dry run's
    packing assumes: the file lists the short point first."""
    spec = SweepSpec.from_dict({"base": {**TINY, "t_sim": 20}, "sweep": {"layout": ["t_sim"]},
                                "points": [{"t_sim": [20.0]}, {"t_sim": [200.0]}]})
    logs: list[str] = []
    run_sweep(spec, tmp_path, workers=1, log=logs.append)
    done = [s.split()[1] for s in logs if s.startswith("[")]
    assert done == ["t_sim=200.0", "t_sim=20.0"]


def test_shared_relaxation_gives_the_same_bytes(tmp_path: Path) -> None:
    """[sweep] share_relaxation: points that differ only in Pe start from one relaxation made
    once; their trajectories are the bytes of points that relaxed themselves."""
    base = {**TINY, "t_relax": 30, "t_sim": 60}
    spec = {"base": base, "grid": {"Pe": [1.0, 3.0]}}
    shared = SweepSpec.from_dict({**spec, "sweep": {"share_relaxation": True}})
    logs: list[str] = []
    run_sweep(shared, tmp_path / "s", workers=1, log=logs.append)
    run_sweep(SweepSpec.from_dict(spec), tmp_path / "o", workers=1, log=lambda s: None)
    assert any("2 points share 1 relaxation" in s for s in logs)
    assert len(list((tmp_path / "s" / "_relaxed").glob("*.bin"))) == 1
    for pe in ("Pe=1.0", "Pe=3.0"):
        a = pq.read_table(tmp_path / "s" / pe / "trajectory.parquet")
        b = pq.read_table(tmp_path / "o" / pe / "trajectory.parquet")
        assert a.equals(b)
    # a lone point later finds the state in _relaxed/ and starts from it (not relaxing again)
    lone = {"base": base, "grid": {"Pe": [2.0]}}
    logs = []
    run_sweep(SweepSpec.from_dict({**lone, "sweep": {"share_relaxation": True}}),
              tmp_path / "s", workers=1, log=logs.append)
    run_sweep(SweepSpec.from_dict(lone), tmp_path / "o2", workers=1, log=lambda s: None)
    assert any("1 points share 1 relaxation" in s for s in logs)
    assert pq.read_table(tmp_path / "s" / "Pe=2.0" / "trajectory.parquet").equals(
        pq.read_table(tmp_path / "o2" / "Pe=2.0" / "trajectory.parquet"))
    with pytest.raises(ConfigError, match="share_relaxation: must be true or false"):
        SweepSpec.from_dict({**spec, "sweep": {"share_relaxation": "yes"}})


def test_dry_run_counts_a_shared_relaxation_once(tmp_path: Path) -> None:
    # three points that differ only in Pe and one at another d (its own relaxation, alone)
    base = {**TINY, "t_relax": 50, "snapshot_every": 0, "overlap_every": 0}
    plain = {"base": base, "points": [{"d": 1.0, "Pe": [1.0, 2.0, 3.0]},
                                      {"d": 0.5, "Pe": [1.0]}]}
    shared = SweepSpec.from_dict({**plain, "sweep": {"share_relaxation": True}})
    s_step = 5e-3

    def fake(cfg: Config) -> StepCost:
        return _fake_cost(s_step)

    logs: list[str] = []
    res = dry_run(shared, tmp_path / "o", workers=1, log=logs.append, measure=fake)
    ref = dry_run(SweepSpec.from_dict(plain), tmp_path / "o", workers=1, log=lambda s: None,
                  measure=fake)
    relax = [k for k in res["estimates"] if k.startswith("_relaxed/")]
    assert len(relax) == 1  # the lone d = 0.5 point relaxes itself, as run_sweep does
    one = (50 / 1.0) * s_step / 2  # 50 relax steps at half the cost (_fake_cost)
    assert res["estimates"][relax[0]] == pytest.approx(one)
    for p in expand(shared):
        own = p.values["d"] == 0.5
        assert res["estimates"][p.relpath] == pytest.approx(
            ref["estimates"][p.relpath] - (0.0 if own else one))
    assert res["core_seconds"] == pytest.approx(ref["core_seconds"] - 2 * one)
    assert any("shared by 3" in s for s in logs)
    # once the shared state exists it costs nothing more
    (tmp_path / "o" / relax[0]).parent.mkdir(parents=True)
    (tmp_path / "o" / f"{relax[0]}.bin").write_bytes(b"state")
    again = dry_run(shared, tmp_path / "o", workers=1, log=lambda s: None, measure=fake)
    assert relax[0] not in again["estimates"]
    assert again["core_seconds"] == pytest.approx(ref["core_seconds"] - 3 * one)


def test_a_killed_relaxation_continues_to_the_same_bytes(tmp_path: Path) -> None:
    """A relaxation saved part-way (at a step that is no slice boundary) continues to the
    bytes of an uninterrupted one: the shared state (make_relaxed's .partial) and a run's own
    (checkpoint.bin with no sample done)."""
    from rustdrops.run import _save_checkpoint, relaxed_state
    from rustdrops.sweep import make_relaxed

    cfg = Config(**{**TINY, "t_relax": 40, "t_sim": 30, "checkpoint_every": 10})
    whole = relaxed_state(cfg)
    part = rustdrops.Simulation(cfg)
    part.relax(17.0)
    partial = tmp_path / "r.bin.partial"
    partial.write_bytes(part.state_bytes())
    assert relaxed_state(cfg, partial=partial) == whole
    assert relaxed_state(cfg, partial=tmp_path / "none.partial") == whole
    target = tmp_path / "r.bin"
    make_relaxed(cfg.to_dict(), str(target))  # the .partial above is picked up, then removed
    assert target.read_bytes() == whole and not partial.exists()
    # saving part-way changes nothing (here between every slice)
    from rustdrops.run import _relax

    saves: list[int] = []
    sim = rustdrops.Simulation(cfg)
    _relax(sim, cfg, save=lambda: saves.append(sim._e.relax_steps), save_every_s=0.0)
    assert sim.state_bytes() == whole and len(saves) >= 3 and saves == sorted(saves)
    # a run killed during its own relaxation
    ref = run(cfg, tmp_path / "ref")
    d = tmp_path / "killed"
    run(cfg.replace(t_sim=0.0), d)  # the directory and config of a run...
    cfg.save(d / "config.toml")
    _save_checkpoint(d / "checkpoint.bin", part, 0, 0)  # ...that stopped at relax step 17
    assert run(cfg, d, resume=True).equals(ref)


def test_points_killed_before_their_first_sample_take_the_shared_relaxation(
        tmp_path: Path) -> None:
    """A point killed before its first sample (an empty parts/ and no checkpoint, or a
    checkpoint saved during its own relaxation) joins its group's shared relaxation instead
    of relaxing again; one that has sampled resumes from its checkpoint and stays out."""
    from rustdrops.run import _save_checkpoint
    from rustdrops.sweep import shared_relaxations, worker_config

    base = {**TINY, "t_relax": 30, "t_sim": 60, "checkpoint_every": 10}
    plain = {"base": base, "grid": {"Pe": [1.0, 2.0, 3.0]}}
    spec = SweepSpec.from_dict({**plain, "sweep": {"share_relaxation": True}})
    out = tmp_path / "s"
    pts = {p.values["Pe"]: p for p in expand(spec)}
    for pe, done in ((1.0, None), (2.0, 0), (3.0, 2)):
        cfg = worker_config(spec, pts[pe])
        d = out / pts[pe].relpath
        (d / "parts").mkdir(parents=True)
        cfg.save(d / "config.toml")
        if done is not None:
            sim = rustdrops.Simulation(cfg)
            sim.relax(12.0)
            _save_checkpoint(d / "checkpoint.bin", sim, done, 0)
    groups = shared_relaxations(spec, list(pts.values()), out)
    assert [sorted(p.values["Pe"] for p in g) for g in groups.values()] == [[1.0, 2.0]]
    shutil.rmtree(out / pts[3.0].relpath)  # a fake sampled checkpoint cannot be resumed
    logs: list[str] = []
    run_sweep(spec, out, workers=1, log=logs.append)
    run_sweep(SweepSpec.from_dict(plain), tmp_path / "o", workers=1, log=lambda s: None)
    assert any("3 points share 1 relaxation" in s for s in logs)
    for p in pts.values():
        a = pq.read_table(out / p.relpath / "trajectory.parquet")
        assert a.equals(pq.read_table(tmp_path / "o" / p.relpath / "trajectory.parquet"))


def test_load_relaxed_refuses_another_config_or_flow_time() -> None:
    from rustdrops.errors import CheckpointError
    from rustdrops.run import relaxed_state

    cfg = Config(**{**TINY, "t_relax": 10})
    state = relaxed_state(cfg.replace(Pe=0.0))
    sim = rustdrops.Simulation(cfg.replace(Pe=5.0))
    sim.load_relaxed(state)  # Pe is not read by the relaxation
    with pytest.raises(CheckpointError, match="d = "):
        rustdrops.Simulation(cfg.replace(d=1.0)).load_relaxed(state)
    sim.advance(2)
    with pytest.raises(CheckpointError, match="flow time"):
        rustdrops.Simulation(cfg).load_relaxed(sim.state_bytes())
