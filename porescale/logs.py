"""Logging of porescale: the console (stderr, set by the CLI's ``-q`` / ``-v``), the messages of a
run for its user, and the run log ``run.log`` written beside ``run.h5``.

* :func:`configure` (the CLI) puts one handler on the ``porescale`` logger that writes to stderr:
  warnings and errors only (``-q``), info (default) or debug (``-v``).  It writes through
  ``tqdm.write``, so a message never lands inside the progress bar.
* :func:`report` is a message of the run for its user (the ``porescale run: ...`` header, the
  notes, the plan): printed on stdout when stdout is a terminal, logged at INFO otherwise (stderr
  at the default verbosity; never on a piped stdout).  Either way it is in ``run.log``.
* :func:`echo` prints a line (a result, the interruption notice) on a stream as before and copies
  it into ``run.log`` only.
* :func:`run_log` is the run log of one run: a ``FileHandler`` at DEBUG on the ``porescale``
  logger for the duration of the run.  Other handlers keep seeing exactly what they saw before
  (the logger's own level, Python's last-resort handler for warnings when nothing is
  configured), although the logger passes DEBUG records to the file meanwhile.

A record with ``extra={CONSOLE: False}`` goes to the run log only (it was printed already, or it
is bookkeeping of the file).
"""

from __future__ import annotations

import contextlib
import datetime
import logging
import sys
from pathlib import Path

LOGGER = "porescale"
RUN_LOG = "run.log"
#: the attribute of a record that keeps it off the console (``extra={CONSOLE: False}``)
CONSOLE = "porescale_console"
FILE_ONLY = {CONSOLE: False}

log = logging.getLogger(LOGGER)

#: verbosity (the CLI's -q / default / -v) -> level of the console
LEVELS = {-1: logging.WARNING, 0: logging.INFO, 1: logging.DEBUG}

_console: "_ConsoleHandler | None" = None
_level_before = logging.NOTSET
_active: dict[Path, logging.Handler] = {}  # the run logs open now, by file


def _write(text: str, stream) -> None:
    """Write a line on ``stream`` without breaking a progress bar on the terminal (tqdm clears it,
    writes, and draws it again)."""
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        stream.write(text + "\n")
        stream.flush()
        return
    tqdm.write(text, file=stream)
    stream.flush()


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class _ConsoleFormatter(logging.Formatter):
    """``message`` at INFO, ``warning: message``, ``error: message``, ``debug: message``."""

    def format(self, record: logging.LogRecord) -> str:
        text = super().format(record)
        if record.levelno == logging.INFO:
            return text
        prefix = {logging.DEBUG: "debug"}.get(record.levelno) or (
            "error" if record.levelno >= logging.ERROR else "warning")
        return f"{prefix}: {text}"


class _ConsoleHandler(logging.Handler):
    """Writes to the current ``sys.stderr`` (so that a test's captured stderr sees it)."""

    def filter(self, record):
        return getattr(record, CONSOLE, True) and super().filter(record)

    def emit(self, record):
        try:
            _write(self.format(record), sys.stderr)
        except Exception:  # pragma: no cover - logging never raises
            self.handleError(record)


def configure(verbosity: int = 0) -> logging.Handler:
    """The console of the CLI: a handler on stderr for the ``porescale`` logger at warnings
    (``verbosity`` -1, ``-q``), info (0) or debug (1, ``-v``).  Called again, it replaces its
    handler of the earlier call (one handler however often ``main`` runs in a process)."""
    global _console, _level_before
    level = LEVELS[max(-1, min(1, int(verbosity)))]
    if _console is not None:
        log.removeHandler(_console)
    else:
        _level_before = log.level
    _console = _ConsoleHandler(level)
    _console.setFormatter(_ConsoleFormatter("%(message)s"))
    log.addHandler(_console)
    log.setLevel(level)
    return _console


def reset() -> None:
    """Undo :func:`configure` (the end of ``main``: a process that calls it again, a test, keeps
    its own logging as it was)."""
    global _console
    if _console is not None:
        log.removeHandler(_console)
        log.setLevel(_level_before)
        _console = None


def quiet() -> bool:
    """Whether the console shows warnings only (``-q``)."""
    return _console is not None and _console.level > logging.INFO


def report(text: str) -> None:
    """A message of the run for its user: on stdout when stdout is a terminal (nothing with
    ``-q``), otherwise logged at INFO (the console on stderr); always in the run log."""
    on_terminal = _is_terminal(sys.stdout)
    if on_terminal and not quiet():
        _write(text, sys.stdout)
    log.info(text, extra={CONSOLE: not on_terminal})


def echo(text: str, stream=None) -> None:
    """Print ``text`` on ``stream`` (stdout by default) and copy it into the run log."""
    _write(text, stream or sys.stdout)
    log.info(text, extra=FILE_ONLY)


class _RunLogHandler(logging.FileHandler):
    """The file of a run log.  A write that fails (a full disk) stops it quietly: the run's own
    failure is what is reported, not a traceback of the logging module."""

    failed = False

    def emit(self, record):
        if not self.failed:
            super().emit(record)

    def handleError(self, record):
        self.failed = True


class _Hold(logging.Filter):
    def __init__(self):
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def filter(self, record):
        if record.levelno < logging.ERROR:
            self.records.append(record)
            return False
        return True


@contextlib.contextmanager
def console_held(skip=lambda: ()):
    """Hold back the console's records below ERROR during the block, then show them, except those
    whose message is in ``skip()`` (called at the end): the CLI builds a run and then reports its
    notes and warnings itself, once each, after the header."""
    hold = _Hold()
    console = _console
    if console is None:
        yield
        return
    console.addFilter(hold)
    try:
        yield
    finally:
        console.removeFilter(hold)
        try:
            seen = set(skip())
        except Exception:  # the block failed before what skip() reads was made
            seen = set()
        for record in hold.records:
            if record.getMessage() not in seen:
                console.handle(record)


class _Forward(logging.Handler):
    """While a run log lowers the logger to DEBUG, hands each record on as the logger would have
    without it: only at or above the earlier effective level, to the handlers above the logger,
    or to Python's last-resort handler when no handler at all was there."""

    def __init__(self, logger: logging.Logger, level: int, others: list[logging.Handler], propagate: bool):
        super().__init__(logging.NOTSET)
        self.logger, self.threshold, self.others, self.propagate = logger, level, others, propagate

    def emit(self, record):
        if record.levelno < self.threshold or not getattr(record, CONSOLE, True):
            return
        found = len(self.others)
        c = self.logger.parent if self.propagate else None
        while c is not None:
            for h in c.handlers:
                found += 1
                if record.levelno >= h.level:
                    h.handle(record)
            c = c.parent if c.propagate else None
        if not found and logging.lastResort is not None and record.levelno >= logging.lastResort.level:
            logging.lastResort.handle(record)


class _AsBefore(logging.Filter):
    """Lets through what a handler of the logger saw before the run log: at or above the earlier
    level, and nothing meant for the run log only."""

    def __init__(self, level: int):
        super().__init__()
        self.level = level

    def filter(self, record):
        return record.levelno >= self.level and getattr(record, CONSOLE, True)


def _command_line() -> str:
    argv = list(sys.argv) or ["python"]
    if Path(argv[0]).name in ("__main__.py", "porescale"):  # python -m porescale, the console script
        argv[0] = "porescale"
    return " ".join(argv)


@contextlib.contextmanager
def run_log(out_dir: str | Path, append: bool = False, preamble: str | None = None):
    """The run log ``out_dir/run.log`` for the duration of the ``with`` block: every record of
    the ``porescale`` loggers down to DEBUG, with time and level.  ``append`` continues an
    earlier log (a resumed run); otherwise the file is replaced.  ``preamble`` (the plan) is
    written into the file first.  An exception that leaves the block is recorded in the file.

    Re-entrant: inside a block for the same folder (the CLI opens it around ``Simulation.run``,
    which opens it itself for library users) it does nothing."""
    path = (Path(out_dir) / RUN_LOG).absolute()
    if path in _active:
        yield path
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    handler = _RunLogHandler(path, mode="a" if append else "w", encoding="utf-8")
    handler.setLevel(logging.DEBUG)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)-7s %(name)s: %(message)s"))
    level_before = log.getEffectiveLevel()
    own_level, propagate = log.level, log.propagate
    others = list(log.handlers)
    at_least = _AsBefore(level_before)
    for h in others:  # they see what they saw before although the logger now passes DEBUG
        h.addFilter(at_least)
    forward = _Forward(log, level_before, others, propagate)
    log.addHandler(handler)
    log.addHandler(forward)
    log.propagate = False
    log.setLevel(logging.DEBUG)
    _active[path] = handler
    try:
        from porescale import __version__

        log.debug("run log of %s: porescale %s, %s, command: %s", Path(out_dir), __version__,
                  datetime.datetime.now().isoformat(timespec="seconds"), _command_line(), extra=FILE_ONLY)
        if preamble:
            log.debug("%s", preamble, extra=FILE_ONLY)
        yield path
    except BaseException as exc:
        text = " ".join(str(exc).split())
        log.error("the run ended with %s%s", type(exc).__name__, f": {text}" if text else "", extra=FILE_ONLY)
        raise
    finally:
        _active.pop(path, None)
        log.removeHandler(forward)
        log.removeHandler(handler)
        handler.close()
        for h in others:
            h.removeFilter(at_least)
        log.propagate = propagate
        log.setLevel(own_level)
