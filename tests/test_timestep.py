"""Choosing dt by a target error (``target_error``, ``rustdrops.timestep``): the estimate is
checked against the true error of a time-converged run, the choice follows the target, and a
run with it is reproducible and resumable."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import rustdrops
from rustdrops import Config, ConfigError, Simulation
from rustdrops.cli import main as cli
from rustdrops.timestep import DtChoice, dt_max, select_dt

# a small sheared scene where droplets move several sites in the pilot window
BASE = dict(L=64, packing_fraction=0.5, Pe=40.0, d=0.5, t_relax=200, seed=4, threads=1)


@pytest.fixture(scope="module")
def relaxed() -> tuple[Config, Simulation]:
    cfg = Config(**BASE)
    sim = Simulation(cfg)
    sim.relax()
    return cfg, sim


def _displacement(cfg: Config, state: bytes, dt: float, window: float) -> float:
    s = Simulation(cfg.replace(dt=dt))
    s.load_fields(state)
    x0 = s.observe().column("x").to_numpy()
    s.advance(window)
    return float(np.mean(s.observe().column("x").to_numpy() - x0))


def test_estimated_error_matches_the_true_error(relaxed) -> None:
    cfg, sim = relaxed
    ch = select_dt(sim, cfg, 1e-4, window=128)
    state = sim.state_bytes()
    ref = _displacement(cfg, state, 1 / 64, ch.window)
    for lv in ch.levels:
        true = abs(lv.displacement - ref) / abs(ref)
        # first-order Richardson from the two finest levels: within 20 % of the truth
        assert 0.8 * true <= lv.err_vpar <= 1.2 * true, (lv.dt, lv.err_vpar, true)
    # the chosen step meets the target on the true error too
    true = abs(_displacement(cfg, state, ch.dt, ch.window) - ref) / abs(ref)
    assert true <= 1.2e-4 and ch.estimated_error <= 1e-4


def test_smaller_targets_give_smaller_steps_and_loose_ones_hit_the_bound(relaxed) -> None:
    cfg, sim = relaxed
    top, what = dt_max(cfg)
    assert what == "stability" and top == 1.0  # bound 1.136 at d = 0.5
    loose = select_dt(sim, cfg, 0.1)
    assert loose.dt == top and loose.limited_by == "stability"
    dts = [select_dt(sim, cfg, t).dt for t in (1e-3, 1e-4, 1e-5, 1e-6)]
    assert all(a >= b for a, b in zip(dts[:-1], dts[1:], strict=True)) and dts[-1] < dts[0]
    tiny = select_dt(sim, cfg, 1e-7)
    assert tiny.limited_by.startswith("target_error (extrapolated")
    assert tiny.dt < tiny.levels[-1].dt and tiny.estimated_error <= 1e-7


@pytest.mark.parametrize(
    "kw,needle",
    [
        (dict(target_error=0.0), "target_error: must be in (0, 0.5]"),
        (dict(target_error=0.9), "target_error: must be in (0, 0.5]"),
        (dict(target_error=1e-3, dt=0.5), "target_error: give dt or target_error, not both"),
        (dict(target_error=1e-3, Pe=0.0), "target_error: bounds the relative error"),
    ],
)
def test_bad_target_error_is_refused(kw, needle: str) -> None:
    with pytest.raises(ConfigError) as ei:
        Config(**{**BASE, **kw})
    assert needle in str(ei.value) and ei.value.key == "target_error"


def test_target_error_needs_a_flow(relaxed) -> None:
    cfg, sim = relaxed
    with pytest.raises(ConfigError, match="needs Pe > 0"):
        select_dt(sim, cfg.replace(Pe=0.0), 1e-3)


def test_run_with_target_error_is_reproducible_and_resumable(tmp_path: Path) -> None:
    cfg = Config(**{**BASE, "t_relax": 100}, target_error=1e-4, t_sim=400, sample_every=10,
                 flush_every=5, checkpoint_every=50)
    a, b = tmp_path / "a", tmp_path / "b"
    rustdrops.run(cfg, a)
    sel = DtChoice.from_json((a / "dt_selection.json").read_text())
    assert sel.dt < 1.0 and sel.estimated_error <= 1e-4
    meta = pq.read_schema(a / "trajectory.parquet").metadata
    assert json.loads(meta[b"rustdrops.dt_selection"])["dt"] == sel.dt
    # interrupted after 25 samples, then resumed: same bytes as the uninterrupted run
    def stop(done: int, total: int) -> None:
        if done == 25:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rustdrops.run(cfg, b, on_sample=stop)
    assert (b / "checkpoint.bin").is_file() and (b / "dt_selection.json").is_file()
    rustdrops.run(cfg, b, resume=True)
    for name in ("trajectory.parquet", "profiles.parquet"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_cli_reports_the_choice(tmp_path: Path, capsys) -> None:
    rc = cli(["run", "--out", str(tmp_path / "r"), "--quiet", "--set", "L=64",
              "--set", "packing_fraction=0.5", "--set", "Pe=40", "--set", "t_relax=100",
              "--set", "t_sim=20", "--set", "sample_every=10", "--set", "target_error=1e-3"])
    assert rc == 0 and (tmp_path / "r" / "dt_selection.json").is_file()
    rc = cli(["run", "--out", str(tmp_path / "s"), "--quiet", "--set", "dt=0.5",
              "--set", "target_error=1e-3"])
    assert rc == 2
    assert "target_error: give dt or target_error" in capsys.readouterr().err
