"""A one-line progress display for long runs; silent when stderr is not a terminal (mode auto)."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, t_end: float, mode: str = "auto", stream=None, min_interval: float = 0.2):
        self.stream = stream or sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)()
        self.enabled = mode == "on" or (mode == "auto" and isatty)
        self.t_end = t_end
        self.min_interval = min_interval
        self._t0 = time.perf_counter()
        self._last = 0.0
        self._shown = False

    def update(self, sim) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < self.min_interval:
            return
        self._last = now
        rate = sim.step_count / max(now - self._t0, 1e-9)
        frac = min(sim.time / self.t_end, 1.0) if self.t_end > 0 else 1.0
        bar = "#" * int(20 * frac)
        self.stream.write(f"\r[{bar:<20s}] t = {sim.time:.4e} / {self.t_end:.4e} s  dt = {sim.dt:.3e} s  "
                          f"step {sim.step_count}  {rate:.1f} steps/s ")
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        if self.enabled and self._shown:
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False
