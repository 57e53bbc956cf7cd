"""Observers of a run on the lifecycle hooks (``porescale.hookspecs``): the HDF5 output and the
progress display.  ``Simulation.run`` registers both for the duration of the run; a third-party
observer is an object with the same ``@hookimpl`` methods, passed as ``Simulation(observers=...)``.
"""

from __future__ import annotations

import functools
import logging
from pathlib import Path

from porescale.hooks import hookimpl

log = logging.getLogger("porescale")

#: writers whose file failed: kept referenced, because releasing the HDF5 objects of a file that
#: cannot be written any more makes h5py report (and retry) the failed write on every object
_FAILED_WRITERS: list = []


def _io(method):
    """Writes of the run file: an HDF5 error (disk full, file removed, permission lost) becomes an
    ``OSError`` naming the file, and the writer is dropped so that nothing writes to it again."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except (OSError, RuntimeError) as exc:
            _FAILED_WRITERS.append(self.writer)
            self.writer = None  # a failed HDF5 file is not written or flushed again
            msg = str(exc).split("(")[0].strip() or type(exc).__name__
            if "No space left" in str(exc) or "errno = 28" in str(exc):
                msg = "no space left on the device"
            raise OSError(f"{self.path.name}: {msg}") from exc

    return wrapper


class HDF5Output:
    """Writes ``run.h5`` (+ ``run.xdmf``): the initial state, a snapshot every ``every`` steps and
    at the first step at or after each of ``times`` [s], the last state of a run that did not fail,
    and every step's diagnostics.  Each write is flushed, so a failed run keeps what was written;
    ``Simulation.run`` then adds the state before the failed step (:meth:`write_last_good`).
    Nothing non-finite is written: the state is checked before each row and snapshot
    (``sim.check_finite()``, and the extra fields by ``porescale.io.fields.check_finite``).

    A snapshot holds the core fields with the *physical* pressure (``sim.physical_pressure()``)
    and the extra fields selected by ``fields`` (None: the run config's ``output.fields``; see
    :mod:`porescale.io.fields`), checked when the run starts: an unknown name stops it with one
    ``output.fields: ...`` line (``ConfigError``) before the file is created."""

    def __init__(self, path: str | Path, every: int, times=(), diagnostics_buffer: int = 1,
                 resume_step: int | None = None, fields=None):
        self.path = Path(path)
        self.resume_step = resume_step
        self.every = int(every)
        self.pending_times = sorted(float(t) for t in times)
        self.diagnostics_buffer = diagnostics_buffer
        self.fields = None if fields is None else list(fields)
        self.selection: list[str] | None = None  # the concrete extra-field names, from porescale_start
        self.writer = None
        self.last_step: int | None = None  # the step of the last snapshot written

    def _extras(self, sim) -> dict:
        """The snapshot's extra fields, checked: a non-finite one stops the run before it is written."""
        from porescale.io.fields import check_finite, snapshot_fields

        extra = snapshot_fields(sim, self.selection)
        check_finite(sim, extra)
        return extra

    def _snapshot(self, sim, extra: dict | None = None) -> None:
        if extra is None:
            extra = self._extras(sim)
        self.writer.write_snapshot(sim.time, sim.step_count, sim.particles, extra,
                                   pressure=sim.physical_pressure())
        self.last_step = int(sim.step_count)

    @_io
    def write_last_good(self, sim, last_good, failed_step: int | None) -> tuple[int, int] | None:
        """After a failure: the state before the failed step (``last_good``, an
        ``porescale.engine.LastGood``: core fields only) as the file's last snapshot, unless that
        step's snapshot is already the last one, and the file attributes ``last_good_snapshot``
        and ``failed_step``.  Returns (snapshot index, step), or None without a file."""
        if self.writer is None:
            return None
        if self.last_step != last_good.step:
            self.writer.write_snapshot(last_good.time, last_good.step, last_good, {})
            self.last_step = last_good.step
        index = self.writer.snapshot_count - 1
        self.writer.mark_last_good(index, last_good.step if failed_step is None else failed_step)
        return index, last_good.step

    @hookimpl
    def porescale_start(self, sim):
        from porescale.io.fields import resolve_selection

        names = self.fields if self.fields is not None else sim.config.output.fields
        self.selection = resolve_selection(sim, names)  # a ConfigError before anything is written
        self._start(sim)

    @_io
    def _start(self, sim):
        from porescale.io import RunWriter

        if self.resume_step is not None:  # continue the file of the checkpointed run
            self.writer = RunWriter.resume(self.path, self.resume_step, diagnostics_buffer=self.diagnostics_buffer)
            self.pending_times = [t for t in self.pending_times if t * (1 - 1e-12) > sim.time]
            return
        self.writer = RunWriter(self.path, sim.resolved.to_dict(), sim.metadata(),
                                diagnostics_buffer=self.diagnostics_buffer)
        self._snapshot(sim)
        self.writer.append_diagnostics(sim.time, sim.step_count, sim.last_diagnostics)

    @hookimpl
    @_io
    def porescale_checkpoint(self, sim):
        if self.writer is not None:
            self.writer.flush_diagnostics()

    @hookimpl(trylast=True)
    def porescale_after_step(self, sim):
        sim.check_finite()
        self._after_step(sim)

    @_io
    def _after_step(self, sim):  # an earlier observer may have changed the state: never write a bad one
        due = [t for t in self.pending_times if sim.time >= t * (1 - 1e-12)]
        snapshot = sim.step_count % self.every == 0 or bool(due)
        extra = self._extras(sim) if snapshot else None  # checked before anything of this step is written
        self.writer.append_diagnostics(sim.time, sim.step_count, sim.last_diagnostics)
        if due:
            self.pending_times = [t for t in self.pending_times if t not in due]
        if snapshot:
            self._snapshot(sim, extra)

    @hookimpl
    def porescale_finish(self, sim, summary):
        if self.writer is None:
            return
        try:
            if summary["status"] != "failed" and sim.step_count % self.every != 0:
                self._snapshot(sim)
        except (OSError, RuntimeError) as exc:
            log.error("%s: the last snapshot was not written (%s)", self.path, str(exc).split("(")[0].strip())
            _FAILED_WRITERS.append(self.writer)
            self.writer = None
        finally:
            self.close()

    def close(self) -> None:
        """Close the file (idempotent; ``Simulation.run`` calls it on any way out).  A close that
        fails (a full disk) leaves the file as it was last committed."""
        writer, self.writer = self.writer, None
        if writer is not None:
            try:
                writer.close()
            except (OSError, RuntimeError) as exc:
                log.debug("closing %s: %s", self.path, exc)


class ProgressDisplay:
    """Drives a ``porescale.progress.Progress``: its start-up status from the start of the run
    until the first step completes, the bar after each step, and at the end the bar completed to
    the limit that ended the run.  ``progress`` has the methods of ``Progress`` that it calls:
    ``start(sim)``, ``update(sim)`` and ``close(status, sim)``."""

    def __init__(self, progress):
        self.progress = progress

    @hookimpl
    def porescale_start(self, sim):
        self.progress.start(sim)

    @hookimpl
    def porescale_after_step(self, sim):
        self.progress.update(sim)

    @hookimpl
    def porescale_finish(self, sim, summary):
        self.progress.close(summary.get("status"), sim)
