"""The NumPy baseline of ``rustdrops bench``: the test suite's independent full-grid NumPy
implementation of the equations (``tests/reference.py``: one L x Lx array per droplet, forward
Euler, 5-point Laplacians, central-2 advection, periodic x, mirror walls), built from a Config
and stepped one droplet at a time (``Reference.step_per_droplet``), as a physicist would first
write it.

It lives outside the package (benchmark and test code, not library code) and is loaded by
``rustdrops.bench.load_numpy_baseline`` from a source checkout; one step of it agrees with the
engine to 1e-12 away from the box edges
(``tests/test_perf.py::test_numpy_baseline_matches_engine_one_step``).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Any

import numpy as np

_REFERENCE = Path(__file__).resolve().parent.parent / "tests" / "reference.py"


def _reference_module() -> Any:
    # loaded under a private name: no sys.path change, no clash with the tests' `reference`
    name = "_rustdrops_bench_reference"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, _REFERENCE)
        assert spec is not None and spec.loader is not None, _REFERENCE
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


class NumpyBaseline:
    """The Cahn-Hilliard model on the full grid from the fields ``phi`` (N, L, Lx) with the
    config's parameters and dt; ``step()`` advances one step, ``phi`` holds the fields. The
    scene's stencil, advection scheme and integrator are not modelled (5-point, central-2,
    forward Euler)."""

    def __init__(self, phi: np.ndarray, cfg: Any) -> None:
        self.ref = _reference_module().Reference(
            phi, d=cfg.d, Pe=cfg.Pe, eps=cfg.eps, M=cfg.M, xi=cfg.xi, dt=cfg.dt_, R=cfg.R)

    @property
    def phi(self) -> np.ndarray:
        return self.ref.phi

    def step(self) -> None:
        self.ref.step_per_droplet()
