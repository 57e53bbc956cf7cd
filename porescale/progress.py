"""The progress bar of a run (tqdm), on stderr; silent when stderr is not a terminal (mode auto).

Before the first step completes it shows what the run is doing (``status``: building the scene,
compiling the numba kernels on a first run, the first step) with a running clock.  After each
step: the simulated time against ``time.t_end``, or the steps against ``time.max_steps`` when
that limit will end the run first (estimated from the current ``dt``), steps per second (from
the steps after the first, whose compile would skew it), the elapsed time and the remaining time.
The bar is as wide as the terminal at each refresh and never wider (tqdm's dynamic width), so
every refresh overwrites its line.  ``close`` completes the bar to the limit that ended the run
(100 % at ``max_steps`` as at ``t_end``) and leaves it on its line.
"""

from __future__ import annotations

import sys
import threading
import time

#: shown from the start of the run until its first step completes
STARTUP = "compiling numba kernels / first step..."
BUILDING = "building the scene / compiling numba kernels..."


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def _escape(text: str) -> str:
    return text.replace("{", "{{").replace("}", "}}")


class Progress:
    """The progress of one run: ``status(text)`` before it, ``start(sim)`` at its start,
    ``update(sim)`` after each step, ``close(status, sim)`` at its end (idempotent).

    ``t_end`` and ``max_steps`` are the limits of the run; ``start(sim)`` takes them from the
    run's config when given a simulation.  ``mode``: "on", "off" or "auto" (on when ``stream``,
    stderr by default, is a terminal)."""

    def __init__(self, t_end: float | None = None, mode: str = "auto", stream=None, min_interval: float = 0.2,
                 max_steps: int | None = None):
        self.stream = stream or sys.stderr
        self.enabled = mode == "on" or (mode == "auto" and _is_terminal(self.stream))
        self.t_end = float(t_end) if t_end is not None else None
        self.max_steps = max_steps
        self.min_interval = min_interval
        self._bar = None
        self._t0 = time.perf_counter()
        self._last = 0.0
        self._first: tuple[float, int, float] | None = None  # (wall, step, time) after the first step
        self._sim = None
        self._ticker: threading.Thread | None = None
        self._stop_ticker = threading.Event()
        self.limit: str | None = None  # "time" or "steps": what the bar counts

    # ---- before the first step ------------------------------------------------------------
    def _open(self):
        from tqdm import tqdm

        if self._bar is None:
            self._t0 = time.perf_counter()
            self._bar = tqdm(total=None, file=self.stream, dynamic_ncols=True, leave=True, mininterval=0,
                             miniters=0, bar_format="{desc}", desc="")
        return self._bar

    def status(self, text: str) -> None:
        """Show ``text`` with a running clock until the first step completes."""
        if not self.enabled or self._first is not None:
            return
        bar = self._open()
        bar.bar_format = _escape(f"porescale: {text}") + " [{elapsed}]"
        bar.refresh()
        if self._ticker is None:  # the clock runs while the kernels compile
            self._ticker = threading.Thread(target=self._tick, name="porescale-progress", daemon=True)
            self._ticker.start()

    def _tick(self) -> None:
        while not self._stop_ticker.wait(1.0):
            bar = self._bar
            if bar is None or self._first is not None:
                return
            try:
                bar.refresh()
            except Exception:  # pragma: no cover - a closed stream
                return

    def _end_ticker(self) -> None:
        self._stop_ticker.set()
        if self._ticker is not None and self._ticker is not threading.current_thread():
            self._ticker.join(timeout=2.0)
        self._ticker = None

    def start(self, sim=None) -> None:
        """The run starts (``porescale_start``): its limits, and the status until the first step."""
        if sim is not None:
            cfg = sim.config.time
            self.t_end = float(cfg.t_end)
            self.max_steps = cfg.max_steps
        self.status(STARTUP)

    # ---- during the run -------------------------------------------------------------------
    def _which_limit(self, sim) -> str:
        """"steps" when ``max_steps`` ends the run before ``t_end`` at the current dt, else "time"."""
        if self.max_steps is None:
            return "time"
        if self.t_end is None:
            return "steps"
        steps_left = self.max_steps - sim.step_count
        dt = float(sim.dt or 0.0)
        if dt <= 0.0:
            return "steps"
        return "steps" if steps_left <= (self.t_end - sim.time) / dt else "time"

    def _render(self, sim, limit: str | None = None, complete: bool = False) -> None:
        from tqdm import tqdm

        bar = self._open()
        now = time.perf_counter()
        limit = limit or self._which_limit(sim)
        self.limit = limit
        w0, s0, t0 = self._first or (now, sim.step_count, sim.time)
        wall = now - w0
        steps_per_s = (sim.step_count - s0) / wall if wall > 0 and sim.step_count > s0 else None
        rate = "..." if steps_per_s is None else f"{steps_per_s:.3g}"
        if limit == "steps":
            total, n = float(self.max_steps), float(sim.step_count)
            left = (self.max_steps - sim.step_count) / steps_per_s if steps_per_s else None
            desc = f"step {sim.step_count}/{self.max_steps}"
            where = f"t {sim.time:.4g} s"
        else:
            total = self.t_end if self.t_end and self.t_end > 0 else 1.0
            n = total if complete else min(sim.time, total)
            sim_rate = (sim.time - t0) / wall if wall > 0 and sim.time > t0 else None
            left = (total - sim.time) / sim_rate if sim_rate else None
            desc = f"t {n:.4g}/{total:.4g} s"
            where = f"step {sim.step_count}"
        if complete:
            n, left = total, 0.0
        eta = "?" if left is None else tqdm.format_interval(max(left, 0.0))
        elapsed = tqdm.format_interval(now - self._t0)
        bar.total = total
        bar.n = min(n, total)
        bar.bar_format = (_escape(desc) + " {percentage:3.0f}%|{bar}| "
                          + _escape(f"{where} [{elapsed}<{eta}, {rate} steps/s]"))
        bar.refresh()
        self._last = now

    def update(self, sim) -> None:
        """After a step: refresh the bar (at most every ``min_interval`` seconds; at once after
        the first step, which ends the start-up status)."""
        if not self.enabled:
            return
        self._sim = sim
        if self._first is None:
            self._first = (time.perf_counter(), sim.step_count, sim.time)
            self._end_ticker()
            self._render(sim)
            return
        if time.perf_counter() - self._last < self.min_interval:
            return
        self._render(sim)

    def close(self, status: str | None = None, sim=None) -> None:
        """End the display.  ``status`` is how the run ended (the summary's): "max_steps" completes
        the bar to ``max_steps``, "finished" to ``t_end``; otherwise (interrupted, failed, stopped)
        the bar stays where the run stopped.  Without any step shown, the status line is cleared."""
        self._end_ticker()
        bar, self._bar = self._bar, None
        if bar is None:
            return
        sim = sim if sim is not None else self._sim
        try:
            if self._first is None or sim is None:
                bar.leave = False  # only the start-up status: nothing to keep
            else:
                self._bar = bar
                if status == "max_steps" and self.max_steps is not None:
                    self._render(sim, "steps", complete=True)
                elif status == "finished":
                    self._render(sim, "time", complete=True)
                else:
                    self._render(sim, self.limit)
                self._bar = None
        finally:
            bar.close()
