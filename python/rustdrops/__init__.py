"""rustdrops: multiphase-field simulations of dense suspensions of deformable droplets in a
channel (Rust engine, Python analysis).

>>> import rustdrops
>>> cfg = rustdrops.Config(L=64, t_relax=100, t_sim=100, sample_every=10)
>>> table = rustdrops.run(cfg)            # pyarrow.Table, one row per droplet per sample
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rustdrops")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+src"

from .config import Config  # noqa: E402
from .errors import (  # noqa: E402
    BlowupError,
    CheckpointError,
    ConfigError,
    EscapeError,
    RustdropsError,
    SimulationError,
)
from .run import read_state, run  # noqa: E402
from .simulation import Simulation  # noqa: E402

__all__ = [
    "BlowupError",
    "CheckpointError",
    "Config",
    "ConfigError",
    "EscapeError",
    "RustdropsError",
    "Simulation",
    "SimulationError",
    "__version__",
    "read_state",
    "run",
]
