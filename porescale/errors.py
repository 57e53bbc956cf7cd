"""User-facing errors.  The CLI prints each as one line and exits non-zero, never a traceback."""

from __future__ import annotations


class PorescaleError(Exception):
    """Base of every error caused by user input or by the simulated state; ``exit_code`` for the CLI."""

    exit_code = 1


class ConfigError(PorescaleError):
    """An invalid configuration.  ``lines`` holds one ``field.path: message`` per error."""

    exit_code = 2

    def __init__(self, lines: list[str]):
        self.lines = list(lines)
        super().__init__("\n".join(self.lines))


class PluginError(PorescaleError):
    exit_code = 2


class UnknownPluginError(PluginError):
    """A name that no installed package provides."""


class DuplicatePluginError(PluginError):
    """The same name provided by two packages."""


class SimulationError(PorescaleError):
    """The simulated state became invalid (non-finite values, CFL breach, escaped particles, ...).

    The message says at which step, at what time and why, and names the worst particles
    (``particles``: dicts with ``index``, ``ident``, ``phase``, ``position``, ``value``; see
    ``porescale.failures``); the output written before stays on disk.
    """

    exit_code = 3

    def __init__(self, message: str, step: int | None = None, time: float | None = None, cause: str = ""):
        self.step = step
        self.time = time
        self.cause = cause
        self.particles: list[dict] = []
        super().__init__(message)
