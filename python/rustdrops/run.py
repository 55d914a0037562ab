"""Running a scene to disk: relaxation, sampling, Parquet outputs flushed in parts, atomic
checkpoints and resume.

Layout of a run directory::

    DIR/config.toml            the resolved configuration
    DIR/trajectory.parquet     one row per droplet per sample
    DIR/profiles.parquet       momentum and density profiles per sample (for P(y))
    DIR/overlap.parquet        overlap profiles (if overlap_every > 0)
    DIR/snapshots.parquet      compact field snapshots (if snapshot_every > 0; with the
                               streamfunction psi under flow = "stokes")
    DIR/checkpoint.bin         latest checkpoint (if checkpoint_every > 0)
    DIR/final_state.bin        the state at the end (``keep_state=True``; a checkpoint's format,
                               to continue from with ``start=``)
    DIR/start.json             where the run started from (``start=``): path, sha256, the
                               state's own flow time
    DIR/dt_selection.json      the pilot that chose dt (if target_error is set)
    DIR/parts/                 parts written while the run goes on (each a valid Parquet file);
                               merged into the files above when the run ends

A run killed at any moment leaves valid Parquet parts of every flushed block; ``resume=True``
continues from the latest checkpoint and gives the same bytes as an uninterrupted run.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
import tomli_w

from . import __version__
from .config import Config
from .errors import CheckpointError, ConfigError, SimulationError
from .observers import (
    Observer,
    PartsWriter,
    Sample,
    default_observers,
    remove_outputs,
)
from .simulation import Simulation
from .timestep import DtChoice, select_dt, selection_metadata

#: the state at the end of a run (``run(keep_state=True)``), to continue from (``start=``)
FINAL_STATE = "final_state.bin"
#: the kinds the default observers write (a fresh run removes all of them)
KINDS = ("trajectory", "profiles", "overlap", "snapshots")


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def metadata(config: Config) -> dict[bytes, bytes]:
    # the thread count is not part of the physics: same bytes whatever it is
    keys = {k: v for k, v in config.to_dict().items() if k != "threads"}
    return {
        b"rustdrops.config": tomli_w.dumps(keys).encode(),
        b"rustdrops.seed": str(config.seed).encode(),
        b"rustdrops.version": __version__.encode(),
        b"rustdrops.L": str(config.L).encode(),
        b"rustdrops.Lx": str(config.Lx_).encode(),
        # the capillary number of the Stokes flow (eta gamma_w R / sigma; see docs/model.md)
        b"rustdrops.Ca": repr(float(config.derived["Ca"])).encode(),
    }


class Progress:
    """A one-line progress bar on a terminal; silent otherwise."""

    def __init__(self, total: float, label: str, enabled: bool | None = None) -> None:
        self.total = max(total, 1e-300)
        self.label = label
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.t0 = time.monotonic()
        self.last = 0.0

    def update(self, done: float, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self.last < 0.2:
            return
        self.last = now
        frac = min(done / self.total, 1.0)
        el = now - self.t0
        eta = el / frac - el if frac > 0 else float("nan")
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        sys.stderr.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}%  {el:6.0f}s  eta {eta:6.0f}s")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            self.update(self.total, force=True)
            sys.stderr.write("\n")


def _relax(sim: Simulation, cfg: Config, bar: Progress | None = None,
           save: Callable[[], None] | None = None, save_every_s: float = 60.0) -> None:
    """A run's relaxation: t_relax at Pe = 0, in slices of whole steps (the bar moves), from
    the steps the simulation has relaxed already (a state saved part-way continues); ``save``
    is called every ``save_every_s`` wall seconds between slices (the bytes reached do not
    depend on the slicing or on when it saves)."""
    dt = float(sim.config.dt_)
    total = round(cfg.t_relax / dt)
    n_sl = max(1, min(100, total, int(cfg.t_relax // max(cfg.sample_every, 1))))
    have = int(sim._e.relax_steps)
    done_steps = 0
    last_save = time.monotonic()
    for k in range(n_sl):
        n = total // n_sl + (1 if k < total % n_sl else 0)
        end = done_steps + n
        if end > have:
            sim.relax((end - max(done_steps, have)) * dt)
            if save is not None and end < total and time.monotonic() - last_save > save_every_s:
                save()
                last_save = time.monotonic()
        done_steps = end
        if bar is not None:
            bar.update(done_steps * dt)


def relaxed_state(config: Config, partial: Path | None = None) -> bytes:
    """The state after ``config``'s relaxation, as :func:`run` would reach it (for
    ``run(..., relaxed=)``): the same bytes for every config that differs only in Pe. With
    ``partial``, the state is saved there every minute and a relaxation found there continues
    (to the same bytes); the caller removes it once the result is kept."""
    sim = Simulation(config)
    save = None
    if partial is not None:
        if partial.is_file():
            sim.load_state(partial.read_bytes())

        def save() -> None:
            _atomic_write_bytes(partial, sim.state_bytes())

    if config.t_relax > 0:
        _relax(sim, config, save=save)
    return sim.state_bytes()


def run(
    config: Config | None = None,
    out: str | Path | None = None,
    *,
    resume: bool = False,
    progress: bool | None = False,
    on_sample: Callable[[int, int], None] | None = None,
    observers: list[Observer] | None = None,
    relaxed: bytes | None = None,
    start: bytes | str | Path | None = None,
    keep_state: bool = False,
) -> pa.Table:
    """Run a scene and return its trajectory table; with ``out``, write the run directory.

    ``resume`` continues from ``out/checkpoint.bin`` if it exists (else starts afresh).
    ``observers`` are sampled besides the config's own (:func:`observers.default_observers`),
    each written to ``out/<kind>.parquet`` (see :mod:`rustdrops.observers`). ``relaxed``: the
    state of this config's relaxation made elsewhere (:func:`relaxed_state`, e.g. shared by the
    points of a sweep that differ only in Pe); a fresh run starts from it instead of relaxing,
    to the same bytes.

    ``start``: a state to start from instead of the config's placement -- a run's
    ``final_state.bin`` (``keep_state=True``), a ``checkpoint.bin`` or a sweep's
    ``_relaxed/<hash>.bin`` (a path, or its bytes: :func:`read_state`). Its fields and box
    positions are loaded under this config's numerics, dt and drive (the same droplets and
    channel; ``L_sub`` the state's or larger, each field then re-embedded where it was with its
    box edge's vapour around it; anything else raises ``ConfigError``), the clocks start at
    zero, and the run then
    relaxes ``t_relax`` (0: none) and samples ``t_sim``: continue a finished run, change the
    numerics or the drive of a state. ``keep_state`` writes ``out/final_state.bin``.
    """
    cfg = config if config is not None else Config()
    outdir = Path(out) if out is not None else None
    if start is not None and relaxed is not None:
        raise ValueError("run: start and relaxed exclude each other (both set the initial state)")
    start_bytes, start_info = _start_state(start)
    n_total = int(round(cfg.t_sim / cfg.sample_every)) + 1
    ckpt_stride = cfg.checkpoint_every // cfg.sample_every if cfg.checkpoint_every else 0
    obs: list[Observer] = default_observers(cfg) + list(observers or [])
    kinds = [o.kind for o in obs]
    if len(set(kinds)) != len(kinds):
        raise ValueError(f"observers: two observers write the same kind ({kinds})")
    writers = {
        o.kind: PartsWriter(o.kind, outdir, None if o.rows_per_sample is None
                            else cfg.flush_every * o.rows_per_sample)
        for o in obs
    }

    # with target_error, dt is chosen after the relaxation (timestep.select_dt) and kept in
    # DIR/dt_selection.json, so that a resumed run steps with the same dt
    choice: DtChoice | None = None
    sel_path = outdir / "dt_selection.json" if outdir is not None else None
    resuming = (resume and outdir is not None and (outdir / "checkpoint.bin").is_file())
    if cfg.target_error is not None and resuming and sel_path is not None and sel_path.is_file():
        choice = DtChoice.from_json(sel_path.read_text())
    run_cfg = cfg
    if cfg.target_error is not None:
        run_cfg = cfg.replace(target_error=None, dt=choice.dt if choice else None)
    sim = Simulation(run_cfg)
    meta = metadata(cfg)
    done = 0
    part = 0
    restored = False  # from this run's own checkpoint
    if outdir is not None:
        outdir.mkdir(parents=True, exist_ok=True)
        ck = outdir / "checkpoint.bin"
        parts_dir = outdir / "parts"
        final = outdir / "trajectory.parquet"
        if resume and final.is_file() and not parts_dir.exists() and not ck.is_file():
            return pq.read_table(final)  # finished already
        start_file = outdir / "start.json"
        if resume and ck.is_file():
            done, part = _load_checkpoint(ck, sim, cfg)
            restored = True
            for w in writers.values():
                w.drop_parts_from(part)
            if start_info is None and start_file.is_file():  # resumed without naming it again
                start_info = json.loads(start_file.read_text())
        else:
            remove_outputs(outdir, sorted(set(KINDS) | set(kinds)))
            for f in (ck, sel_path, start_file, outdir / FINAL_STATE):
                if f is not None:
                    f.unlink(missing_ok=True)
            if start_info is not None:
                start_file.write_text(json.dumps(start_info, indent=1) + "\n")
        parts_dir.mkdir(exist_ok=True)
        cfg.save(outdir / "config.toml")
    if start_info is not None:
        meta[b"rustdrops.start_sha256"] = str(start_info["sha256"]).encode()
    if start_bytes is not None and not restored:
        _load_start(sim, start_bytes, start_info or {})

    bar = Progress(cfg.t_relax + cfg.t_sim, "rustdrops run", progress if progress else False)
    if relaxed is not None and done == 0 and cfg.t_relax > 0 and cfg.target_error is None:
        sim.load_relaxed(relaxed)
        if sim._e.relax_steps != round(cfg.t_relax / float(sim.config.dt_)):
            raise ConfigError(f"relaxed: the state relaxed {sim._e.relax_steps} steps, t_relax = "
                              f"{cfg.t_relax:g} is {round(cfg.t_relax / float(sim.config.dt_))}",
                              "t_relax")
        bar.update(cfg.t_relax)
    if (done == 0 and sim.t == 0 and cfg.t_relax > 0
            and sim._e.relax_steps < round(cfg.t_relax / float(sim.config.dt_))):
        # a long relaxation is checkpointed too (samples_done = 0) and resumes part-way
        save = None
        if outdir is not None and ckpt_stride:
            def save() -> None:
                _save_checkpoint(outdir / "checkpoint.bin", sim, 0, 0)
        _relax(sim, cfg, bar, save=save)
    if cfg.target_error is not None and choice is None:
        choice = select_dt(sim, run_cfg, cfg.target_error)
        chosen = Simulation(run_cfg.replace(dt=choice.dt))
        chosen.load_fields(sim.state_bytes())
        sim = chosen
        if sel_path is not None:
            _atomic_write_bytes(sel_path, choice.to_json().encode())
    meta.update(selection_metadata(choice))

    def flush() -> None:
        nonlocal part
        wrote = [w.flush(part) for w in writers.values()]
        if any(wrote):
            part += 1

    error: BaseException | None = None
    try:
        while done < n_total:
            t = sim.t
            for o in obs:
                writers[o.kind].add(o.before(sim, done))
            ov = 1 if any(o.wants_overlap(done) for o in obs) else 0
            # the last sample stops after its velocity window: a run ends at t_sim + 1, not one
            # whole interval later
            last = done + 1 == n_total
            rb, extra = sim.sample_with_profiles(1, cfg.sample_every, ov, cfg.overlap_dy,
                                                 tail=not last)
            sample = Sample(t=t, index=done, rows=rb, extra=extra)
            for o in obs:
                writers[o.kind].add(o.record(sample))
            done += 1
            if on_sample is not None:
                on_sample(done, n_total)
            bar.update(cfg.t_relax + min(sim.t, cfg.t_sim))
            ck_due = outdir is not None and ckpt_stride and done % ckpt_stride == 0
            if done % cfg.flush_every == 0 or done == n_total or ck_due:
                flush()
                if ck_due and done < n_total:
                    _save_checkpoint(outdir / "checkpoint.bin", sim, done, part)
    except SimulationError as e:
        error = e
        flush()
    finally:
        bar.close()

    tables = {k: w.finish(meta) for k, w in writers.items()}
    if outdir is not None:
        shutil.rmtree(outdir / "parts", ignore_errors=True)
        if error is None:
            if keep_state:
                _save_checkpoint(outdir / FINAL_STATE, sim, done, part)
            (outdir / "checkpoint.bin").unlink(missing_ok=True)
            (outdir / "error.txt").unlink(missing_ok=True)
    if error is not None:
        if outdir is not None:
            (outdir / "error.txt").write_text(str(error) + "\n")
        raise error
    traj = tables.get("trajectory")
    if traj is None:
        from .schema import empty_trajectory

        return empty_trajectory().replace_schema_metadata(meta)
    return traj


def _save_checkpoint(path: Path, sim: Simulation, done: int, part: int) -> None:
    head = json.dumps({"samples_done": done, "part": part, "t": sim.t,
                       "version": __version__}).encode()
    _atomic_write_bytes(path, len(head).to_bytes(8, "little") + head + sim.state_bytes())


def read_state(path: str | Path) -> bytes:
    """The engine state in a state file: a ``final_state.bin`` or ``checkpoint.bin`` (their
    header dropped) or a bare state (a sweep's ``_relaxed/<hash>.bin``), for ``run(start=)``
    and :meth:`Simulation.load_fields`. ``ConfigError`` (key ``start_from``) if it cannot be
    read or holds no state."""
    return _strip_header(_read_raw(path), str(path))


def _read_raw(path: str | Path) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as e:
        raise ConfigError(f"start_from: cannot read {path} ({e.strerror or e})",
                          "start_from") from None


def _strip_header(raw: bytes, where: str) -> bytes:
    if raw[:4] == _STATE_MAGIC:
        return raw
    n = int.from_bytes(raw[:8], "little") if len(raw) >= 8 else -1
    if 0 < n < len(raw) - 8 and raw[8 + n : 12 + n] == _STATE_MAGIC:
        return raw[8 + n :]
    raise ConfigError(f"start_from: {where} holds no rustdrops state (not a final_state.bin, "
                      "checkpoint.bin or relaxed state)", "start_from")


#: the first bytes of an engine state (the engine's checkpoint magic)
_STATE_MAGIC = b"RDCK"


def _start_state(start: bytes | str | Path | None) -> tuple[bytes | None, dict[str, Any] | None]:
    if start is None:
        return None, None
    if isinstance(start, (bytes, bytearray)):
        raw, where = bytes(start), None
    else:
        raw, where = _read_raw(start), str(start)
    state = _strip_header(raw, where or "the start state")
    info: dict[str, Any] = {"path": where, "sha256": hashlib.sha256(state).hexdigest(),
                            "bytes": len(state)}
    if state is not raw and len(raw) > len(state):
        n = int.from_bytes(raw[:8], "little")
        try:
            head = json.loads(raw[8 : 8 + n])
            info["t"] = float(head["t"])  # the flow time the state had reached in its own run
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            pass
    return state, info


def _load_start(sim: Simulation, state: bytes, info: dict[str, Any]) -> None:
    try:
        sim.load_fields(state)
    except CheckpointError as e:
        where = info.get("path") or "the start state"
        raise ConfigError(f"start_from: {where} does not fit this config ({e})",
                          "start_from") from None


def checkpoint_header(path: Path) -> dict[str, Any] | None:
    """A checkpoint's header (``samples_done``: 0 while it relaxes; ``t``: flow time done),
    read without its state; None when there is none or it cannot be read."""
    try:
        with open(path, "rb") as f:
            n = int.from_bytes(f.read(8), "little")
            head = json.loads(f.read(n))
        return {"samples_done": int(head["samples_done"]), "t": float(head["t"])}
    except (OSError, ValueError, KeyError, TypeError, UnicodeDecodeError):
        return None


def _load_checkpoint(path: Path, sim: Simulation, cfg: Config) -> tuple[int, int]:
    raw = path.read_bytes()
    try:
        n = int.from_bytes(raw[:8], "little")
        head = json.loads(raw[8 : 8 + n])
        body = raw[8 + n :]
    except (ValueError, UnicodeDecodeError) as e:
        raise CheckpointError(f"checkpoint: {path} is corrupt ({e})") from None
    sim.load_state(body)
    return int(head["samples_done"]), int(head["part"])
