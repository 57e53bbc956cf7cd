"""Restart checkpoints: everything the next step needs, in one file.

A checkpoint is the pickle of the run's state in one object graph, so that references between
models survive (a controller's inlet plane is the open-boundary handler's): the particles with
their capacity, identifiers and every per-particle field (the schemes' histories among them:
``viscous_acc_prev``, ``pressure_increment``, ``density_multiplier``), the scene, every selected
model (controllers' integrals and stages, the boundaries' planes and counters, the predictor's
previous dt, the projection's failure count), and the engine's time, step count, first-step limits,
counters and timers.  Models drop what is only a cache in ``__getstate__`` (AMG hierarchies, LU
factors, an assembled PPE): it is rebuilt on the next solve.  Random states: no model draws random
numbers during a run (lattice jitter is seeded at build time).

The file is written to a temporary name and renamed, so ``checkpoint.pkl`` is always a complete
checkpoint.  With a deterministic configuration (the ``direct`` pressure solver) a continued run is
bit for bit the uninterrupted one; with an iterative solver the rebuilt hierarchy changes the
iterations, and the continued run agrees within the solver's tolerance.
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path

from porescale.errors import ConfigError

NAME = "checkpoint.pkl"
FORMAT = "porescale-checkpoint"
VERSION = 1


def path_in(out_dir: str | os.PathLike) -> Path:
    return Path(out_dir) / NAME


def write(sim, path: str | os.PathLike) -> float:
    """Write ``sim``'s checkpoint to ``path`` atomically; returns its size [bytes]."""
    from porescale import __version__

    path = Path(path)
    record = {"format": FORMAT, "version": VERSION, "porescale_version": __version__,
              "config": sim.resolved.to_dict(), "step_count": sim.step_count, "time": sim.time,
              "state": sim.checkpoint_state()}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        pickle.dump(record, f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return float(path.stat().st_size)


def read(path: str | os.PathLike) -> dict:
    """The checkpoint record at ``path``; a ConfigError names what is wrong with it."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError([f"--resume: no checkpoint {path} (a run writes one every output.checkpoint_interval "
                           f"seconds and when it stops)"])
    try:
        with open(path, "rb") as f:
            record = pickle.load(f)
    except Exception as exc:  # a truncated or foreign file
        raise ConfigError([f"--resume: {path} is not a readable checkpoint ({type(exc).__name__}: {exc})"]) from None
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise ConfigError([f"--resume: {path} is not a porescale checkpoint"])
    if record.get("version") != VERSION:
        raise ConfigError([f"--resume: {path} has checkpoint version {record.get('version')}, this porescale "
                           f"reads version {VERSION}"])
    return record
