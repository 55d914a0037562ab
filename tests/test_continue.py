"""Continuing from a saved state (``run(start=)``, ``keep_state``, ``--start-from``, the sweep's
``start_from`` / ``keep_final_state``): a continued run is the run it continues, under the same
or other numerics, and a state that does not fit is refused by name."""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import rustdrops
from rustdrops import Config, ConfigError
from rustdrops.cli import main as cli
from rustdrops.sweep import SweepSpec, run_sweep

run_mod = importlib.import_module("rustdrops.run")
run, read_state, relaxed_state = run_mod.run, run_mod.read_state, run_mod.relaxed_state


def scene(**kw) -> Config:
    base = dict(L=48, packing_fraction=0.3, t_relax=200, t_sim=400, sample_every=100, seed=1,
                Pe=2.0)
    base.update(kw)
    return Config(**base)


def cols(table, *names: str) -> dict[str, np.ndarray]:
    d = table.to_pydict()
    return {k: np.asarray(d[k]) for k in names}


@pytest.mark.parametrize("flow", ["imposed", "stokes"])
def test_a_relaxed_state_as_start_gives_the_run_that_relaxed_itself(tmp_path: Path,
                                                                     flow: str) -> None:
    cfg = scene(flow=flow)
    own = cols(run(cfg, tmp_path / "own"), "x", "y", "vx", "vy", "mass")
    started = run(cfg.replace(t_relax=0), tmp_path / "start", start=relaxed_state(cfg))
    got = cols(started, "x", "y", "vx", "vy", "mass")
    for k in own:
        assert np.array_equal(own[k], got[k]), k
    meta = pq.read_schema(tmp_path / "start" / "trajectory.parquet").metadata
    assert b"rustdrops.start_sha256" in meta
    assert b"rustdrops.start_sha256" not in pq.read_schema(
        tmp_path / "own" / "trajectory.parquet").metadata


@pytest.mark.parametrize("flow", ["imposed", "stokes"])
def test_the_final_state_continues_where_the_run_ended(tmp_path: Path, flow: str) -> None:
    """The last sample measures its velocity over the time unit after it, so the final state is
    at t_sim + 1: the continuation's first positions are x(T) + vx(T) * 1, exactly, and every
    droplet keeps its mass."""
    cfg = scene(flow=flow)
    a = run(cfg, tmp_path / "a", keep_state=True)
    fin = tmp_path / "a" / "final_state.bin"
    head = run_mod.checkpoint_header(fin)
    assert head == {"samples_done": 5, "t": cfg.t_sim + 1.0}
    n = cfg.n_droplets
    last = {k: v[-n:] for k, v in cols(a, "x", "y", "vx", "vy", "mass").items()}
    b = run(cfg.replace(t_relax=0, t_sim=200), tmp_path / "b", start=fin)
    first = {k: v[:n] for k, v in cols(b, "x", "y", "mass").items()}
    assert np.array_equal(first["x"], last["x"] + last["vx"])
    assert np.array_equal(first["y"], last["y"] + last["vy"])
    np.testing.assert_allclose(first["mass"], last["mass"], rtol=1e-13)
    assert (tmp_path / "b" / "start.json").read_text().count(str(fin)) == 1
    # under other numerics (Table S1's dt and stencil) the masses carry over too
    c = run(cfg.replace(t_relax=0, t_sim=200, numerics="paper"), tmp_path / "c", start=fin)
    np.testing.assert_allclose(cols(c, "mass")["mass"][:n], last["mass"], rtol=1e-13)


def test_resuming_a_started_run_gives_the_uninterrupted_bytes(tmp_path: Path) -> None:
    cfg = scene(t_sim=1000, checkpoint_every=200, flush_every=2)
    start = relaxed_state(cfg)
    whole = run(cfg.replace(t_relax=0), tmp_path / "whole", start=start)

    class Kill(Exception):
        pass

    def kill(done: int, total: int) -> None:
        if done == 7:
            raise Kill

    d = tmp_path / "killed"
    with pytest.raises(Kill):
        run(cfg.replace(t_relax=0), d, start=start, on_sample=kill)
    assert (d / "checkpoint.bin").is_file()
    # resumed without naming the start again: the checkpoint holds the state, start.json the
    # provenance (the same metadata, so the same bytes)
    again = run(cfg.replace(t_relax=0), d, resume=True)
    assert again.equals(whole)
    assert pq.read_table(d / "trajectory.parquet").schema.metadata == whole.schema.metadata


def test_a_state_that_does_not_fit_is_refused_by_name(tmp_path: Path) -> None:
    at = [[10.0, 10.0], [30.0, 30.0], [20.0, 40.0]]
    cfg = scene(centers=at)
    st = relaxed_state(cfg)
    (tmp_path / "not_a_state.toml").write_text("L = 48\n")
    cases = [
        (scene(packing_fraction=0.45), st, "droplet count or subdomain size differs"),
        (scene(centers=at, L_sub=28), st, "the state's boxes are 32 x 32, larger than these"),
        (scene(centers=at, Lx=64), st, "channel differs: L = 48, Lx = 48 in the state"),
        (scene(centers=at, frozen=[0]), st, "droplet 0 is mobile in the state and frozen"),
        (cfg, tmp_path / "missing.bin", "cannot read"),
        (cfg, tmp_path / "not_a_state.toml", "holds no rustdrops state"),
    ]
    assert cfg.n_droplets == 3
    for c, s, needle in cases:
        with pytest.raises(ConfigError, match=needle) as e:
            run(c.replace(t_relax=0), tmp_path / "x", start=s)
        assert e.value.key == "start_from"
        assert "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="holds no rustdrops state"):
        read_state(tmp_path / "not_a_state.toml")
    assert rustdrops.read_state is read_state


def test_a_state_goes_on_in_larger_boxes(tmp_path: Path) -> None:
    """Room for a stronger drive: a state made in 32-site boxes starts a run in 44-site boxes
    (each field re-embedded where it was, the added sites holding its edge's vapour), and the
    droplets go on as they would in their own boxes."""
    at = [[10.0, 10.0], [30.0, 30.0], [20.0, 40.0]]
    cfg = scene(centers=at, t_relax=0, t_sim=1600, Pe=20.0)
    st = relaxed_state(scene(centers=at))
    own = cols(run(cfg, tmp_path / "own", start=st), "t", "x", "y")
    big = cols(run(cfg.replace(L_sub=44), tmp_path / "big", start=st), "t", "x", "y")
    assert np.array_equal(own["t"], big["t"])
    # the same positions at the start; then the droplets move by sites and the two box sizes
    # agree to 0.006 of one (measured; the tails the larger boxes keep are what differs)
    gap = np.hypot(own["x"] - big["x"], own["y"] - big["y"])
    assert gap[:3].max() < 1e-12
    assert abs(own["x"][-3:] - own["x"][:3]).max() > 2.0
    assert gap.max() < 0.01, gap.max()


def test_cli_start_from_and_keep_state(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                       ) -> None:
    cfg = scene(t_sim=200)
    cfg.save(tmp_path / "c.toml")
    assert cli(["run", str(tmp_path / "c.toml"), "--out", str(tmp_path / "a"), "--quiet",
                "--keep-state"]) == 0
    fin = tmp_path / "a" / "final_state.bin"
    assert fin.is_file()
    assert cli(["run", str(tmp_path / "c.toml"), "--out", str(tmp_path / "b"), "--quiet",
                "--set", "t_relax=0", "--start-from", str(fin)]) == 0
    assert (tmp_path / "b" / "start.json").is_file()
    assert not (tmp_path / "b" / "final_state.bin").exists()
    capsys.readouterr()
    assert cli(["run", str(tmp_path / "c.toml"), "--out", str(tmp_path / "e"), "--quiet",
                "--start-from", str(tmp_path / "none.bin")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: start_from: cannot read") and err.count("\n") == 1


def test_sweep_points_start_from_one_state_and_keep_theirs(tmp_path: Path) -> None:
    cfg = scene(t_sim=200)
    state = tmp_path / "state.bin"
    state.write_bytes(relaxed_state(cfg))
    base = {k: v for k, v in cfg.to_dict().items() if v is not None}
    base["t_relax"] = 0
    spec = SweepSpec.from_dict({"base": base, "grid": {"Pe": [1.0, 2.0]},
                      "sweep": {"start_from": str(state), "keep_final_state": True}})
    res = run_sweep(spec, tmp_path / "sw", workers=1, log=lambda m: None)
    assert all(r["status"] == "done" for r in res.values()), res
    for pe in (1.0, 2.0):
        d = tmp_path / "sw" / f"Pe={pe}"
        assert (d / "final_state.bin").is_file() and (d / "start.json").is_file()
        alone = run(cfg.replace(t_relax=0, Pe=pe), start=state)
        assert np.array_equal(cols(alone, "x")["x"],
                              cols(pq.read_table(d / "trajectory.parquet"), "x")["x"])
    for bad, needle in [({"start_from": str(state), "share_relaxation": True},
                         "cannot be combined with share_relaxation"),
                        ({"keep_final_state": 1}, "must be true or false"),
                        ({"start_from": ""}, "must be the path of a state file")]:
        with pytest.raises(ConfigError, match=needle):
            SweepSpec.from_dict({"base": base, "grid": {"Pe": [1.0]}, "sweep": bad})
