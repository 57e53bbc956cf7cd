"""Where the memory of a run goes: the peak resident set, attributed to the Python function during
which it rose, for the build of a scene and for its first steps apart; and the large arrays the
simulation holds while stepping, by owner.

Method: a profile hook (``sys.setprofile``) reads the process's high-water mark ``VmHWM`` from
``/proc/self/status`` whenever a Python function returns; a rise is charged to that function and
its two callers (a rise inside a numba or C call is charged to the Python function that called
it).  The high-water mark is reset (``/proc/self/clear_refs``) after the build, so the stepping
peak is measured on its own.  The array census walks the simulation's attributes (eight levels)
and lists every numpy array of at least 1 MB once, under the first path that reaches it.

    .venv/bin/python benchmarks/bench_memory.py [--config configs/kunz2015/dynamic_drainage.yaml]
        [--across 344] [--steps 3] [--set PATH=VALUE ...]

Linux only (``/proc``).  The hook slows the Python part of the run; the numbers are bytes, not
seconds.
"""

from __future__ import annotations

import argparse
import gc
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _status_kb(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field):
                return int(line.split()[1])
    raise RuntimeError(f"{field} not in /proc/self/status")


def _reset_hwm() -> None:
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


class HighWaterTracer:
    """Charges every rise of ``VmHWM`` to the returning Python function (with two callers)."""

    def __init__(self, frames: int = 3):
        self.frames = frames
        self.rise_kb: dict[str, int] = defaultdict(int)
        self.last = _status_kb("VmHWM")

    def __call__(self, frame, event, arg):
        if event not in ("return", "c_return", "c_exception"):
            return
        hwm = _status_kb("VmHWM")
        if hwm > self.last:
            names = []
            f = frame
            for _ in range(self.frames):
                if f is None:
                    break
                names.append(f"{Path(f.f_code.co_filename).name}:{f.f_code.co_name}")
                f = f.f_back
            key = " < ".join(names)
            if event != "return":
                key = f"{getattr(arg, '__qualname__', getattr(arg, '__name__', arg))} in " + key
            self.rise_kb[key] += hwm - self.last
            self.last = hwm

    def __enter__(self):
        self.last = _status_kb("VmHWM")
        sys.setprofile(self)
        return self

    def __exit__(self, *exc):
        sys.setprofile(None)

    def table(self, top: int) -> list[str]:
        items = sorted(self.rise_kb.items(), key=lambda kv: kv[1], reverse=True)[:top]
        return [f"  {kb / 1024:8.1f} MB  {key}" for kb, key in ((v, k) for k, v in items)]


def array_census(root, min_bytes: int = 1 << 20, depth: int = 8) -> list[tuple[str, int]]:
    """(path, bytes) of every numpy array of at least ``min_bytes`` reachable from ``root`` through
    attributes, dict values and list/tuple items, each buffer once."""
    seen_obj: set[int] = set()
    seen_buf: set[int] = set()
    out: list[tuple[str, int]] = []

    def base_of(a):
        while isinstance(a.base, np.ndarray):
            a = a.base
        return a

    def walk(obj, path, d):
        if id(obj) in seen_obj:
            return
        seen_obj.add(id(obj))
        if isinstance(obj, np.ndarray):
            b = base_of(obj)
            if id(b) not in seen_buf and b.nbytes >= min_bytes:
                seen_buf.add(id(b))
                out.append((path, int(b.nbytes)))
            return
        if d == 0 or isinstance(obj, (str, bytes, int, float, type)):
            return
        if hasattr(obj, "data") and hasattr(obj, "indptr") and hasattr(obj, "indices"):  # scipy sparse
            for name in ("data", "indices", "indptr"):
                walk(getattr(obj, name), f"{path}.{name}", d - 1)
            return
        if isinstance(obj, dict):
            for k, v in list(obj.items()):
                walk(v, f"{path}[{k!r}]", d - 1)
        elif isinstance(obj, (list, tuple)):
            for i, v in enumerate(obj[:64]):
                walk(v, f"{path}[{i}]", d - 1)
        elif hasattr(obj, "__dict__"):
            for k, v in list(vars(obj).items()):
                walk(v, f"{path}.{k}", d - 1)
        elif hasattr(obj, "__slots__"):
            for k in obj.__slots__:
                if hasattr(obj, k):
                    walk(getattr(obj, k), f"{path}.{k}", d - 1)

    walk(root, "sim", depth)
    return sorted(out, key=lambda t: t[1], reverse=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="configs/kunz2015/dynamic_drainage.yaml")
    p.add_argument("--across", type=int, default=344, help="scene.params.particles_across")
    p.add_argument("--steps", type=int, default=3, help="steps after the build")
    p.add_argument("--set", action="append", default=[], help="config override PATH=VALUE")
    p.add_argument("--top", type=int, default=15, help="rows of each table")
    p.add_argument("--frames", type=int, default=3, help="Python frames named per row of the rises")
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.registry import get_registry

    reg = get_registry()
    sets = [f"scene.params.particles_across={args.across}", f"time.max_steps={args.steps}",
            "output.progress='off'", "output.every=1000000"] + args.set
    with tempfile.TemporaryDirectory(prefix="bench_memory_") as tmp:
        # compile / load the kernels on a small scene first, so that the tables show the run itself
        warm = Simulation(load_config(ROOT / args.config, sets[1:] + ["scene.params.particles_across=40"],
                                      registry=reg), reg, out_dir=Path(tmp) / "warm")
        warm.run()
        del warm
        gc.collect()
        base_mb = _status_kb("VmRSS") / 1024
        _reset_hwm()
        t0 = time.perf_counter()
        with HighWaterTracer(args.frames) as build:
            sim = Simulation(load_config(ROOT / args.config, sets, registry=reg), reg, out_dir=Path(tmp) / "run")
        build_s = time.perf_counter() - t0
        build_peak = _status_kb("VmHWM") / 1024
        after_build = _status_kb("VmRSS") / 1024
        n = int(sim.particles.count)
        if hasattr(sim, "write_checkpoint"):
            sim.write_checkpoint = lambda *a, **k: None
        _reset_hwm()
        t1 = time.perf_counter()
        with HighWaterTracer(args.frames) as stepping:
            sim.run()
        step_s = time.perf_counter() - t1
        step_peak = _status_kb("VmHWM") / 1024
        resident = _status_kb("VmRSS") / 1024
        census = array_census(sim)
    kb = 1024.0 / n
    print(f"{n} particles, {args.across} across; libraries and compiled kernels {base_mb:.0f} MB resident")
    print(f"build: {build_s:.1f} s, peak {build_peak:.0f} MB ({(build_peak - base_mb) * kb:.2f} kB a particle "
          f"above the libraries), resident after {after_build:.0f} MB")
    print(f"{args.steps} steps: {step_s:.1f} s, peak {step_peak:.0f} MB ({(step_peak - base_mb) * kb:.2f} kB a "
          f"particle above the libraries), resident after {resident:.0f} MB")
    print("rises of the high-water mark during the build (function < caller < caller):")
    print("\n".join(build.table(args.top)))
    print("rises of the high-water mark while stepping (from the post-build resident set):")
    print("\n".join(stepping.table(args.top)))
    total = sum(b for _, b in census)
    print(f"arrays of 1 MB or more held after the steps: {total / 2**20:.0f} MB "
          f"({total / n / 1024:.2f} kB a particle)")
    for path, b in census[: 2 * args.top]:
        print(f"  {b / 2**20:8.1f} MB  {b / n:7.0f} B/particle  {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
