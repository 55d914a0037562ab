"""Helpers shared by the test modules (plain functions: ``from conftest import cfg, fields``;
pytest puts this directory on sys.path, as for ``reference``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rustdrops
from rustdrops import Config, Simulation


def cfg(**kw: object) -> Config:
    """A Config that neither relaxes nor runs by default (t_relax = t_sim = 0, sample_every = 1):
    the tests drive the Simulation themselves."""
    base: dict[str, object] = dict(t_relax=0, t_sim=0, sample_every=1)
    base.update(kw)
    return Config(**base)  # type: ignore[arg-type]


def fields(sim: Simulation) -> np.ndarray:
    """Every droplet's box interior, stacked: shape (N, box rows, box columns)."""
    return np.stack([sim.box_field(i)[0] for i in range(sim.n)])


def masses(sim: Simulation) -> np.ndarray:
    """Per droplet, the sum of phi over its box."""
    return fields(sim).sum(axis=(1, 2))


def whole_and_resumed(config: Config, tmp: Path, stop_at: int = 5) -> tuple[Path, Path]:
    """Run ``config`` to the end in ``tmp/whole``; in ``tmp/part``, stop it (KeyboardInterrupt)
    after sample ``stop_at`` and ``--resume`` it to the end. Returns the two run directories."""
    whole, part = tmp / "whole", tmp / "part"
    rustdrops.run(config, whole)

    def stop(done: int, total: int) -> None:
        if done == stop_at:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        rustdrops.run(config, part, on_sample=stop)
    rustdrops.run(config, part, resume=True)
    return whole, part
