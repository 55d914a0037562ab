"""Helpers shared by the test modules (plain functions: ``from conftest import cfg, fields``;
pytest puts this directory on sys.path, as for ``reference``)."""

from __future__ import annotations

import numpy as np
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
