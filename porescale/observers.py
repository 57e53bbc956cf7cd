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
    and every step's diagnostics.  Each write is flushed, so a failed run keeps what was written.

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

    def _snapshot(self, sim) -> None:
        from porescale.io.fields import snapshot_fields

        extra = snapshot_fields(sim, self.selection)
        self.writer.write_snapshot(sim.time, sim.step_count, sim.particles, extra,
                                   pressure=sim.physical_pressure())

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
        self.writer.append_diagnostics(sim.time, sim.step_count, sim.last_diagnostics)
        due = [t for t in self.pending_times if sim.time >= t * (1 - 1e-12)]
        if due:
            self.pending_times = [t for t in self.pending_times if t not in due]
        if sim.step_count % self.every == 0 or due:
            self._snapshot(sim)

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
