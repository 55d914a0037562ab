"""Observers and writers of a run (python/rustdrops/observers.py): a custom observer is sampled
with the default ones and written to its own Parquet file, across a kill and resume too."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import rustdrops
from rustdrops.observers import Sample, default_observers
from rustdrops.simulation import Simulation


class MaxH:
    """max h = max sum phi^2 over the channel at each sample time."""

    kind = "max_h"
    rows_per_sample = 1

    def before(self, sim: Simulation, index: int) -> list[pa.Table]:
        return [pa.table({"t": [sim.t], "h_max": [float(sim.h().max())]})]

    def wants_overlap(self, index: int) -> bool:
        return False

    def record(self, sample: Sample) -> list[pa.Table]:
        return []


def _cfg(**kw: object) -> rustdrops.Config:
    base: dict[str, object] = dict(L=48, packing_fraction=0.4, t_relax=50, t_sim=40,
                                   sample_every=4, Pe=5.0, flush_every=2)
    base.update(kw)
    return rustdrops.Config(**base)  # type: ignore[arg-type]


def test_custom_observer_is_written_beside_the_defaults(tmp_path: Path) -> None:
    cfg = _cfg()
    traj = rustdrops.run(cfg, tmp_path, observers=[MaxH()])
    tab = pq.read_table(tmp_path / "max_h.parquet")
    n = int(round(cfg.t_sim / cfg.sample_every)) + 1
    assert tab.num_rows == n
    assert np.allclose(tab["t"].to_numpy(), np.arange(n) * cfg.sample_every)
    # h of a dense relaxed packing exceeds a lone droplet's phi0^2 nowhere by much, but is set
    assert np.all(tab["h_max"].to_numpy() > 3.0)
    assert traj.num_rows == n * cfg.n_droplets
    # the default kinds are as before
    assert (tmp_path / "trajectory.parquet").is_file() and (tmp_path / "profiles.parquet").is_file()


def test_custom_observer_survives_a_resume(tmp_path: Path) -> None:
    cfg = _cfg(checkpoint_every=8)
    whole = tmp_path / "whole"
    rustdrops.run(cfg, whole, observers=[MaxH()])
    part = tmp_path / "part"

    def stop(done: int, total: int) -> None:
        if done == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rustdrops.run(cfg, part, observers=[MaxH()], on_sample=stop)
    rustdrops.run(cfg, part, observers=[MaxH()], resume=True)
    for k in ("max_h", "trajectory", "profiles"):
        a, b = pq.read_table(whole / f"{k}.parquet"), pq.read_table(part / f"{k}.parquet")
        assert a.equals(b), k


def test_observers_follow_the_config_and_kinds_are_unique(tmp_path: Path) -> None:
    kinds = [o.kind for o in default_observers(_cfg(overlap_every=0, snapshot_every=0))]
    assert kinds == ["trajectory", "profiles"]
    kinds = [o.kind for o in default_observers(_cfg(overlap_every=8, snapshot_every=8))]
    assert kinds == ["trajectory", "profiles", "overlap", "snapshots"]
    with pytest.raises(ValueError, match="same kind"):
        rustdrops.run(_cfg(), tmp_path, observers=[MaxH(), MaxH()])


def test_run_stops_one_velocity_window_after_the_last_sample(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the engine: tail=False ends one time unit after the last sample, tail=True a whole interval
    for tail, t_end in ((True, 20.0), (False, 11.0)):
        sim = rustdrops.Simulation(_cfg(t_relax=0))
        rb, _ = sim.sample_with_profiles(2, 10, tail=tail)
        assert sim.t == t_end
        assert sorted(set(rb.column("t").to_pylist())) == [0.0, 10.0]
    # run(): only the last sample skips its tail, so t_sim = sample_every = T costs T + 1
    calls: list[tuple[float, bool]] = []
    orig = Simulation.sample_with_profiles

    def spy(self: Simulation, *a: object, tail: bool = True, **kw: object):  # type: ignore[no-untyped-def]
        out = orig(self, *a, tail=tail, **kw)  # type: ignore[arg-type]
        calls.append((self.t, tail))
        return out

    monkeypatch.setattr(Simulation, "sample_with_profiles", spy)
    rustdrops.run(_cfg(t_sim=40, sample_every=40), tmp_path / "a")
    assert calls == [(40.0, True), (41.0, False)]
