"""Observers of a run on the lifecycle hooks (``porescale.hookspecs``): the HDF5 output and the
progress display.  ``Simulation.run`` registers both for the duration of the run; a third-party
observer is an object with the same ``@hookimpl`` methods, passed as ``Simulation(observers=...)``.
"""

from __future__ import annotations

from pathlib import Path

from porescale.hooks import hookimpl


class HDF5Output:
    """Writes ``run.h5`` (+ ``run.xdmf``): the initial state, a snapshot every ``every`` steps and
    at the first step at or after each of ``times`` [s], the last state of a run that did not fail,
    and every step's diagnostics.  Each write is flushed, so a failed run keeps what was written."""

    def __init__(self, path: str | Path, every: int, times=(), diagnostics_buffer: int = 1):
        self.path = Path(path)
        self.every = int(every)
        self.pending_times = sorted(float(t) for t in times)
        self.diagnostics_buffer = diagnostics_buffer
        self.writer = None

    def _snapshot(self, sim) -> None:
        self.writer.write_snapshot(sim.time, sim.step_count, sim.particles, sim.snapshot_extras())

    @hookimpl
    def porescale_start(self, sim):
        from porescale.io import RunWriter

        self.writer = RunWriter(self.path, sim.resolved.to_dict(), sim.metadata(),
                                diagnostics_buffer=self.diagnostics_buffer)
        self.writer.__enter__()
        self._snapshot(sim)
        self.writer.append_diagnostics(sim.time, sim.step_count, sim.last_diagnostics)

    @hookimpl(trylast=True)
    def porescale_after_step(self, sim):
        sim.check_finite()  # an earlier observer may have changed the state: never write a bad one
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
        finally:
            self.close()

    def close(self) -> None:
        """Close the file (idempotent; ``Simulation.run`` calls it on any way out)."""
        if self.writer is not None:
            self.writer.__exit__(None, None, None)
            self.writer = None


class ProgressDisplay:
    """Shows a ``porescale.progress.Progress`` line after each step; closes it at the end."""

    def __init__(self, progress):
        self.progress = progress

    @hookimpl
    def porescale_after_step(self, sim):
        self.progress.update(sim)

    @hookimpl
    def porescale_finish(self, sim, summary):
        self.progress.close()
