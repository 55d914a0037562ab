"""Column names and types of the Parquet outputs (the public interface of a run directory)."""

from __future__ import annotations

import pyarrow as pa

TRAJECTORY = pa.schema([
    ("t", pa.float64()),        # time units since the flow was switched on
    ("droplet", pa.int32()),
    ("x", pa.float64()),        # body-weighted centre of mass, unwrapped in x
    ("y", pa.float64()),
    ("vx", pa.float64()),       # (x(t + 1) - x(t)) / 1, SI definition
    ("vy", pa.float64()),
    ("mass", pa.float64()),     # sum phi_i / phi0 over the subdomain (vapour included)
    ("area", pa.float64()),     # sites with phi_i > phi0 / 2
    ("Ixx", pa.float64()),      # central second moments of the body weight
    ("Ixy", pa.float64()),
    ("Iyy", pa.float64()),
])


def empty_trajectory() -> pa.Table:
    return TRAJECTORY.empty_table()
