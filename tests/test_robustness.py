"""Bad input, blow-ups, crashes and long runs: each failure mode is refused up front with a clear
error, or caught and reported with what was computed kept."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import rustdrops
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rustdrops import Config, ConfigError, Simulation
from rustdrops.cli import main as cli


def small(**kw) -> Config:
    base = dict(L=64, t_relax=50, t_sim=200, sample_every=10)
    base.update(kw)
    return Config(**base)


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "key,value,needle",
    [
        ("d", 0.0, "d: must be finite and > 0"),
        ("d", float("nan"), "d: must be finite"),
        ("R", -1.0, "R: must be in (0, 10000], got -1.0"),
        ("xi", 0.0, "xi: must be in (0, 10000], got 0.0"),
        ("eps", -0.1, "eps: must be finite and > 0"),
        ("M", 0.0, "M: must be finite and > 0"),
        ("packing_fraction", 0.95, "packing_fraction: must be in (0, 0.91)"),
        ("L_sub", 12, "L_sub: must be >= 2R + 4xi = 24"),
        ("dt", 2.0, "dt: 2 exceeds the explicit stability bound 1.1364"),
        ("dt", 0.3, "dt: must be 1/n"),
        ("t_sim", 105.0, "t_sim: must be >= 0 and a multiple of sample_every"),
        ("dynamics", "cahn_hilliard", "dynamics: got 'cahn_hilliard', allowed"),
        ("Pe", 1e9, "Pe: vmax dt"),
        ("L", "128", "L: must be an integer"),
        ("seed", -1, "seed: must be in [0, 2**63)"),
        ("frozen", [99], "frozen: index 99 out of range"),
    ],
)
def test_bad_values_are_refused_with_key_and_range(key: str, value, needle: str) -> None:
    with pytest.raises(ConfigError) as ei:
        small(**{key: value})
    assert needle in str(ei.value)
    assert ei.value.key == key
    assert isinstance(ei.value, ValueError)
    assert "\n" not in str(ei.value)


def test_unknown_key_suggests_the_right_one() -> None:
    with pytest.raises(ConfigError, match="did you mean 'packing_fraction'"):
        Config.from_dict({"packing_fracton": 0.5})


def test_densest_allowed_packing_is_placed() -> None:
    """Random placement lets the minimum centre distance shrink from 2R to R, so every
    packing_fraction below 0.91 is placed (overlaps are removed by the relaxation)."""
    sim = Simulation(small(packing_fraction=0.9))
    assert sim.n == round(0.9 * 64 * 64 / (math.pi * 64))


def test_cli_user_errors_are_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    cases = [
        ["run", "--set", "d=-1", "--out", str(tmp_path / "a")],
        ["run", "--set", "Pee=3", "--out", str(tmp_path / "a")],
        ["run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "a")],
        ["run", "--set", "nonsense", "--out", str(tmp_path / "a")],
        ["run"],
    ]
    bad = tmp_path / "bad.toml"
    bad.write_text("L = [1, \n")
    cases.append(["run", str(bad), "--out", str(tmp_path / "a")])
    for argv in cases:
        with pytest.raises(SystemExit) as ei:
            rc = cli(argv)
            raise SystemExit(rc)
        assert ei.value.code == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) >= 1 and err[-1].startswith("error: "), (argv, err)
        assert "Traceback" not in "\n".join(err)


def test_cli_subprocess_exit_code_and_no_traceback(tmp_path: Path) -> None:
    p = subprocess.run([sys.executable, "-m", "rustdrops.cli", "run", "--set", "xi=-2",
                        "--out", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.strip() == "error: xi: must be in (0, 10000], got -2.0"


# ---------------------------------------------------------------- property-based config checks
VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.text(max_size=8), st.lists(st.integers(-3, 3), max_size=3),
)
KEYS = st.sampled_from(["L", "Lx", "R", "xi", "eps", "M", "d", "Pe", "packing_fraction", "dt",
                        "L_sub", "t_relax", "t_sim", "sample_every", "seed", "frozen",
                        "dynamics", "area_constraint", "mu_area", "threads", "overlap_dy",
                        "centers", "bogus_key"])


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(KEYS, VALUES, max_size=4))
def test_any_input_is_accepted_and_round_trips_or_rejected_cleanly(data: dict) -> None:
    try:
        c = Config.from_dict(data)
    except rustdrops.RustdropsError as e:
        assert str(e) and "\n" not in str(e)
        return
    again = Config.from_toml(c.to_toml())
    assert again == c


@settings(max_examples=100, deadline=None)
@given(d=st.floats(0.01, 10), Pe=st.floats(0, 200), dyn=st.sampled_from(["cahn-hilliard",
                                                                          "allen-cahn"]))
def test_default_dt_is_always_stable(d: float, Pe: float, dyn: str) -> None:
    c = Config(d=d, Pe=Pe, dynamics=dyn)
    assert c.dt_ <= c.derived["dt_bound"]


# ---------------------------------------------------------------- blow-ups and escapes
def test_non_finite_field_is_caught_with_time_droplet_and_cause() -> None:
    sim = Simulation(small(centers=[(20.0, 20.0), (44.0, 40.0)]))
    sim.relax(10)
    f, _ = sim.box_field(1)
    f[10, 10] = np.nan
    sim.set_box_field(1, f)
    with pytest.raises(rustdrops.BlowupError, match=r"droplet 1: phi = NaN.*likely cause: dt"):
        sim.advance(5)


@pytest.mark.parametrize("threads", [1, 2])
def test_finite_runaway_is_caught_before_it_overflows(threads: int) -> None:
    """A finite value far above phi0 (here 1e3) is reported as such at the next check, not
    later as a NaN (the health check's poisoned sum treats |phi| >= 25 phi0 as infinite)."""
    sim = Simulation(small(centers=[(20.0, 20.0), (44.0, 40.0)], threads=threads))
    sim.relax(10)
    f, _ = sim.box_field(0)
    f[12, 12] = 1e3
    sim.set_box_field(0, f)
    with pytest.raises(rustdrops.BlowupError) as ei:
        sim.advance(1)
    msg = str(ei.value)
    assert "droplet 0" in msg and "NaN" not in msg and "inf" not in msg, msg
    v = float(msg.split("phi = ")[1].split()[0])
    assert math.isfinite(v) and abs(v) >= 50.0


def test_check_interval_is_configurable() -> None:
    """check_every = 10: a NaN planted at t = 0 is reported at the first check, t = 10."""
    sim = Simulation(small(centers=[(20.0, 20.0)], check_every=10))
    f, _ = sim.box_field(0)
    f[5, 5] = np.inf
    sim.set_box_field(0, f)
    sim.advance(5)                     # no check yet
    with pytest.raises(rustdrops.BlowupError, match=r"at t = 10 "):
        sim.advance(10)


def test_run_that_fails_midway_keeps_what_it_sampled(tmp_path: Path) -> None:
    # a soft droplet in strong shear deforms past a deliberately small subdomain
    c = Config(L=64, d=3.0, Pe=1200.0, L_sub=24, centers=[(32.0, 12.0)], t_relax=0,
               t_sim=4000, sample_every=10, flush_every=5)
    with pytest.raises(rustdrops.EscapeError):
        rustdrops.run(c, tmp_path)
    t = pq.read_table(tmp_path / "trajectory.parquet")
    assert t.num_rows > 5
    assert np.isfinite(t["x"].to_numpy()).all()
    assert "reached the edge" in (tmp_path / "error.txt").read_text()


# ---------------------------------------------------------------- hard cases
@pytest.mark.parametrize(
    "kw",
    [
        dict(d=0.05, Pe=10.0),                    # stiffest: paper dt = 0.125 at its bound
        dict(d=3.0, Pe=20.0),                     # strongly deforming
        dict(d=0.5, packing_fraction=0.8),        # very dense
        dict(d=0.5, Pe=2.0, dynamics="allen-cahn", area_constraint="lagrange"),
    ],
)
def test_hard_cases_run_stably_and_conserve_mass(kw: dict) -> None:
    c = Config(L=64, t_relax=0, t_sim=0, seed=4, **kw)
    sim = Simulation(c)
    m0 = np.array(sim.observe()["mass"])
    sim.relax(300)
    sim.advance(300)
    ob = sim.observe()
    m1 = np.array(ob["mass"])
    assert np.isfinite(np.array(ob["x"])).all()
    assert np.abs(m1 / m0 - 1).max() < 1e-12


def _triangle(sep: float) -> list[list[float]]:
    """Three discs (R = 8) a distance ``sep`` from the channel centre: a deep triple overlap."""
    a = np.arange(3) * 2 * np.pi / 3
    return [[round(24 + sep * math.cos(x), 3), round(24 + sep * math.sin(x), 3)] for x in a]


@pytest.mark.parametrize("threads", [1, 2])
def test_a_placement_that_runs_away_at_the_fast_dt_relaxes_after_a_warm_up(
        threads: int) -> None:
    """Sharp discs in a triple overlap run away in the first steps at numerics = "fast"
    (dt = 2, 0.9 of the bound for relaxed fields; the yielding study's dense placements hit
    it). Simulation.relax starts again from the placement with a warm-up at dt / 4: the
    relaxation then conserves each droplet's mass, ends on the paper numerics' fields within
    the fast numerics' own error on a scene that needs no warm-up, and does not depend on
    how it is sliced; a scene that does not run away is stepped as before."""
    from rustdrops.errors import BlowupError
    from rustdrops.run import _relax, relaxed_state

    def cfg(sep: float, **kw) -> Config:
        return Config(**{"L": 48, "centers": _triangle(sep), "t_relax": 200, "t_sim": 0,
                         "flow": "imposed", "numerics": "fast", "threads": threads, **kw})

    hard = cfg(6.0)
    assert hard.dt_ == 2.0
    bare = Simulation(hard)
    with pytest.raises(BlowupError, match=r"in the relaxation at t_relax = \d+ \(relaxation "
                       r"step \d+\) in droplet \d: phi = .*explicit bound [0-9.]+$"):
        bare._e.relax(200.0)  # the engine alone; the error names the relaxation's clock
    assert bare._e.relax_steps <= 20
    sim = Simulation(hard)
    m0 = np.array(sim.observe()["mass"])
    sim.relax(200.0)
    assert sim._e.relax_steps == 100 and sim.t == 0
    assert np.abs(np.array(sim.observe()["mass"]) / m0 - 1).max() < 1e-12
    sliced = Simulation(hard)
    for _ in range(20):
        sliced.relax(10.0)  # the run-away is in the second slice
    assert sliced.state_bytes() == sim.state_bytes()
    assert relaxed_state(hard) == sim.state_bytes()  # run()'s relaxation
    # the warm-up costs no accuracy: against the paper numerics (dt = 0.5, 5-point)
    ref = Simulation(hard.replace(numerics="paper"))
    ref.relax(200.0)
    err_hard = np.abs(sim.fields() - ref.fields()).max()
    easy = cfg(8.0)
    a, b = Simulation(easy), Simulation(easy.replace(numerics="paper"))
    a.relax(200.0)
    b.relax(200.0)
    err_easy = np.abs(a.fields() - b.fields()).max()
    assert err_hard < 2 * err_easy, (err_hard, err_easy)
    untouched = Simulation(easy)
    untouched._e.relax(200.0)
    assert untouched.state_bytes() == a.state_bytes()
    # a run-away that a warm-up does not cure is reported, naming it
    worst = Simulation(cfg(0.5))
    with pytest.raises(BlowupError, match="after a warm-up at dt = 0.5"):
        _relax(worst, worst.config)


def test_advective_cfl_is_refused_up_front() -> None:
    with pytest.raises(ConfigError, match=r"Pe: vmax dt = .* exceeds the advective limit"):
        Config(L=64, d=1.0, Pe=5e4)


def test_large_scene_memory_budget() -> None:
    """L = 512, about 870 droplets, a few hundred steps: state < 60 kB per droplet."""
    c = Config(L=512, t_relax=0, t_sim=0, threads=2)
    sim = Simulation(c)
    assert 850 <= sim.n <= 890
    state = len(sim.state_bytes())
    per_droplet = state / sim.n
    assert per_droplet < 9_000                     # 32 x 32 f64 + header in a checkpoint
    sim.step(200)
    assert np.isfinite(np.array(sim.observe()["mass"])).all()


# ---------------------------------------------------------------- checkpoints, kill -9, resume
def _script(out: Path, cfg: Config) -> list[str]:
    code = ("import sys, rustdrops; c = rustdrops.Config.load(sys.argv[1]); "
            "rustdrops.run(c, sys.argv[2], resume=True)")
    cfg_path = out.parent / (out.name + ".toml")
    cfg.save(cfg_path)
    return [sys.executable, "-c", code, str(cfg_path), str(out)]


def test_kill_9_then_resume_gives_identical_bytes(tmp_path: Path) -> None:
    cfg = Config(L=64, d=0.5, Pe=20.0, t_relax=100, t_sim=3000, sample_every=10,
                 flush_every=10, checkpoint_every=200, seed=9, threads=1)
    ref = tmp_path / "ref"
    rustdrops.run(cfg, ref)
    # start, wait for a few checkpoints, kill -9
    run_dir = tmp_path / "killed"
    p = subprocess.Popen(_script(run_dir, cfg))
    ck = run_dir / "checkpoint.bin"
    t0 = time.time()
    while not (ck.exists() and len(list((run_dir / "parts").glob("trajectory-*"))) >= 3):
        assert time.time() - t0 < 120 and p.poll() is None
        time.sleep(0.02)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    # what is on disk is valid Parquet
    parts = sorted((run_dir / "parts").glob("trajectory-*.parquet"))
    assert parts and all(pq.read_table(f).num_rows > 0 for f in parts)
    assert not (run_dir / "trajectory.parquet").exists()
    # resume through the CLI
    rc = cli(["run", str(run_dir.parent / (run_dir.name + ".toml")), "--out", str(run_dir),
              "--resume", "--quiet"])
    assert rc == 0
    for name in ("trajectory.parquet", "profiles.parquet", "overlap.parquet",
                 "snapshots.parquet"):
        assert (run_dir / name).read_bytes() == (ref / name).read_bytes(), name


def test_checkpoint_with_other_parameters_is_refused(tmp_path: Path) -> None:
    a = Simulation(small())
    b = Simulation(small(Pe=3.0))
    with pytest.raises(rustdrops.CheckpointError, match="different parameters"):
        b.load_state(a.state_bytes())
    with pytest.raises(rustdrops.CheckpointError, match="bad magic|truncated"):
        b.load_state(b"garbage")
    st_ = a.state_bytes()
    with pytest.raises(rustdrops.CheckpointError, match="truncated"):
        a.load_state(st_[: len(st_) // 2])


def test_state_round_trip_continues_identically() -> None:
    a = Simulation(small(Pe=50.0))
    a.relax(50)
    s = a.state_bytes()
    a.advance(100)
    b = Simulation(small(Pe=50.0))
    b.load_state(s)
    b.advance(100)
    assert a.t == b.t and math.isclose(a.t, 100.0)
    assert np.array_equal(a.fields(), b.fields())
