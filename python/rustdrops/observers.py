"""Observers and writers of a run: what is sampled, and where it goes.

A run (:func:`rustdrops.run`) is the loop that advances the simulation one sample interval at a
time and hands each sample to its observers. An observer turns the state or the sample into
Arrow tables of its own kind (``trajectory``, ``profiles``, ``overlap``, ``snapshots``, or any
kind a user adds); each kind has a :class:`PartsWriter` that writes the tables in Parquet parts
while the run goes on (``DIR/parts/KIND-NNNNNN.parquet``, each a valid file) and merges them
into ``DIR/KIND.parquet`` at the end, with a fixed row-group size so that the bytes do not depend
on where a run was interrupted.

A custom observer implements :class:`Observer` (``kind``, ``before``, ``wants_overlap``,
``record``); pass it to ``rustdrops.run(..., observers=[...])``: it is sampled with the others
and written to ``DIR/<kind>.parquet``.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .simulation import Simulation

PHI0 = 2.0


@dataclass(frozen=True)
class Sample:
    """One sample: its time, the trajectory rows and the extra profiles of the Rust sampler."""

    t: float
    index: int
    rows: pa.RecordBatch
    extra: dict[str, np.ndarray]


class Observer(Protocol):
    """What a run asks of an observer."""

    kind: str
    #: rows per Parquet row group of the merged file, per flushed sample (None: one group per part)
    rows_per_sample: int | None

    def before(self, sim: Simulation, index: int) -> list[pa.Table]:
        """Tables from the state at the sample time, before the sample interval is stepped."""
        ...

    def wants_overlap(self, index: int) -> bool:
        """Whether this sample needs the overlap profile from the Rust sampler."""
        ...

    def record(self, sample: Sample) -> list[pa.Table]:
        """Tables from the sample itself."""
        ...


class _Base:
    kind = ""
    rows_per_sample: int | None = None

    def before(self, sim: Simulation, index: int) -> list[pa.Table]:
        return []

    def wants_overlap(self, index: int) -> bool:
        return False

    def record(self, sample: Sample) -> list[pa.Table]:
        return []


class Trajectory(_Base):
    """One row per droplet per sample (positions, velocities, mass, area, moments)."""

    kind = "trajectory"

    def __init__(self, n_droplets: int) -> None:
        self.rows_per_sample = n_droplets

    def record(self, sample: Sample) -> list[pa.Table]:
        return [pa.Table.from_batches([sample.rows])]


class Profiles(_Base):
    """Momentum and density profiles per sample (for P(y)), and the fluid's mean velocity
    u_x(y) on the site rows at the sample time (``u_fluid``, lattice units: the imposed profile
    under ``flow = "imposed"``, the solved flow under ``"stokes"``)."""

    kind = "profiles"

    def __init__(self, L: int) -> None:
        self.rows_per_sample = L
        self._u: np.ndarray | None = None

    def before(self, sim: Simulation, index: int) -> list[pa.Table]:
        ux, _ = sim.velocity()
        self._u = ux.mean(axis=1)
        return []

    def record(self, sample: Sample) -> list[pa.Table]:
        mom, den = sample.extra["momentum"], sample.extra["density"]
        L = mom.shape[-1]
        u = self._u if self._u is not None else np.full(L, np.nan)
        return [pa.table({
            "t": np.full(L, sample.t),
            "y": np.arange(L, dtype=np.float64) + 0.5,
            "momentum": mom.reshape(-1),
            "density": den.reshape(-1),
            "u_fluid": u,
        })]


class Overlap(_Base):
    """Overlap profiles every ``stride`` samples, binned by ``dy`` rows."""

    kind = "overlap"

    def __init__(self, stride: int, dy: int) -> None:
        self.stride, self.dy = stride, dy

    def wants_overlap(self, index: int) -> bool:
        return bool(self.stride) and index % self.stride == 0

    def record(self, sample: Sample) -> list[pa.Table]:
        if not self.wants_overlap(sample.index):
            return []
        prof = sample.extra["overlap"][0]
        nb, lx = prof.shape
        values = pa.FixedSizeListArray.from_arrays(pa.array(prof.astype(np.float32).ravel()), lx)
        return [pa.table({
            "t": np.full(nb, sample.t),
            "y0": (np.arange(nb) * self.dy).astype(np.int32),
            "O": values,
        })]


class Snapshots(_Base):
    """Compact field snapshots (droplet label and phi quantised to 8 bits) every ``stride``
    samples; with ``stream=True`` (runs with ``flow = "stokes"``) also the streamfunction of
    the state at the snapshot time, ``psi``: ``Simulation.stream_function()`` as float32,
    (L + 1) x Lx row-major, entry ``[j, i]`` at the cell corner (x = i, y = j), psi = 0 on the
    lower wall (u_x = d_y psi, u_y = -d_x psi; lattice units). Imposed-flow runs store no
    ``psi`` (their streamfunction follows from the config:
    ``rustdrops.plots.imposed_stream_function``)."""

    kind = "snapshots"

    def __init__(self, stride: int, stream: bool = False) -> None:
        self.stride = stride
        self.stream = stream

    def before(self, sim: Simulation, index: int) -> list[pa.Table]:
        if not (self.stride and index % self.stride == 0):
            return []
        label, phimax = sim.composite()
        lab = pa.array([label.astype(np.int16).ravel()], type=pa.list_(pa.int16()))
        q = np.clip(np.rint(phimax / PHI0 * 255.0), 0, 255).astype(np.uint8).ravel()
        cols: dict[str, Any] = {"t": pa.array([sim.t]), "label": lab,
                                "phi": pa.array([q], type=pa.list_(pa.uint8()))}
        if self.stream:
            psi = np.asarray(sim.stream_function(), dtype=np.float32).ravel()
            cols["psi"] = pa.array([psi], type=pa.list_(pa.float32()))
        return [pa.table(cols)]


def default_observers(cfg: Any) -> list[Observer]:
    """The observers a config asks for: trajectory and profiles always, overlap and snapshots
    at their strides (``overlap_every``, ``snapshot_every``; snapshots with the
    streamfunction ``psi`` when ``flow = "stokes"``)."""
    obs: list[Observer] = [Trajectory(cfg.n_droplets), Profiles(cfg.L)]
    ovl = cfg.overlap_every_ // cfg.sample_every
    snap = cfg.snapshot_every_ // cfg.sample_every
    if ovl:
        obs.append(Overlap(ovl, cfg.overlap_dy))
    if snap:
        obs.append(Snapshots(snap, stream=getattr(cfg, "flow", "imposed") == "stokes"))
    return obs


def atomic_write_table(path: Path, table: pa.Table, row_group_size: int | None = None) -> None:
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp, row_group_size=row_group_size, compression="zstd")
    os.replace(tmp, path)


@dataclass
class PartsWriter:
    """Parquet parts of one kind in ``parts_dir`` (or in memory without a directory), merged
    into ``outdir/<kind>.parquet`` by :meth:`finish`."""

    kind: str
    outdir: Path | None
    row_group_size: int | None = None
    pending: list[pa.Table] = field(default_factory=list)
    memory: list[pa.Table] = field(default_factory=list)

    @property
    def parts_dir(self) -> Path | None:
        return self.outdir / "parts" if self.outdir is not None else None

    def add(self, tables: list[pa.Table]) -> None:
        self.pending.extend(tables)

    def flush(self, part: int) -> bool:
        """Write what is pending as part ``part``; whether anything was written."""
        if not self.pending:
            return False
        tab = pa.concat_tables(self.pending)
        if self.parts_dir is not None:
            atomic_write_table(self.parts_dir / f"{self.kind}-{part:06d}.parquet", tab)
        else:
            self.memory.append(tab)
        self.pending = []
        return True

    def drop_parts_from(self, part: int) -> None:
        """Remove parts numbered ``part`` and later (written after the checkpoint resumed from)."""
        if self.parts_dir is None or not self.parts_dir.exists():
            return
        for p in sorted(self.parts_dir.glob(f"{self.kind}-*.parquet")):
            if int(p.stem.split("-")[1]) >= part:
                p.unlink()

    def finish(self, meta: dict[bytes, bytes]) -> pa.Table | None:
        """Merge the parts into the final file; the merged table (None if nothing was written)."""
        if self.parts_dir is not None:
            files = sorted(self.parts_dir.glob(f"{self.kind}-*.parquet"))
            parts = [pq.read_table(f) for f in files]
        else:
            parts = self.memory
        if not parts:
            return None
        tab = pa.concat_tables(parts).combine_chunks().replace_schema_metadata(meta)
        if self.outdir is not None:
            atomic_write_table(self.outdir / f"{self.kind}.parquet", tab, self.row_group_size)
        return tab


def remove_outputs(outdir: Path, kinds: list[str]) -> None:
    """A fresh start: remove the parts and the merged files of these kinds."""
    parts = outdir / "parts"
    if parts.exists():
        shutil.rmtree(parts)
    for k in kinds:
        (outdir / f"{k}.parquet").unlink(missing_ok=True)
