"""Benchmark: cell-list neighbour search + pair cache.

For each N a fresh child process builds a jittered square lattice (spacing dx, uniform jitter
of +-0.2 dx in each coordinate, row-major order), h / dx = 2.1, Wendland C2 (search radius
2 h = 4.2 dx), non-periodic box [0, m dx]^2, and measures, per particle:

* ``nlist``: ``build_neighbours`` into fresh arrays;
* ``cache``: ``PairCache.build`` (allocation + fill);
* ``nlist (reuse)`` + ``refill``: the steady state of a time step: ``build_neighbours(...,
  reuse=previous)`` and ``cache.refill(position, nlist)``, which write into the existing
  buffers;

each the best of ``--repeats`` after a warm-up call.  Peak memory is the increase of the child's
peak resident set size (``VmHWM``, reset through ``/proc/self/clear_refs`` just before; falls back
to ``resource.getrusage`` ``ru_maxrss``) over its resident size just before one fresh
``build_neighbours`` + ``PairCache.build``, i.e. everything the two allocate, temporaries
included; positions are not counted.

It also measures the numba first-call cost: a child with ``NUMBA_CACHE_DIR`` pointing at an empty
temporary directory (cold: compiles everything) and a second child with the same directory
(warm: loads the cached machine code), each timing the first ``build_neighbours`` +
``PairCache.build`` on 2000 particles.

Usage::

    PYTHONPATH=. .venv/bin/python benchmarks/bench_neighbours.py --sizes 1e4 1e5 1e6 \\
        --markdown /tmp/neighbours.md
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

H_OVER_DX = 2.1
JITTER = 0.2


# ---------------------------------------------------------------------------------------------
# child side
# ---------------------------------------------------------------------------------------------
def _status_kb(field: str) -> int | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def _reset_peak() -> bool:
    """Reset VmHWM to the current RSS (Linux >= 4.0); False where unsupported."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def _lattice(n_target: int, seed: int = 0):
    import numpy as np

    m = max(2, int(round(n_target**0.5)))
    dx = 1.0
    rng = np.random.default_rng(seed)
    pos = np.empty((m * m, 2))
    pos[:, 0] = np.tile((np.arange(m) + 0.5) * dx, m)
    pos[:, 1] = np.repeat((np.arange(m) + 0.5) * dx, m)
    pos += rng.uniform(-JITTER * dx, JITTER * dx, pos.shape)
    return pos, dx, (0.0, 0.0), (m * dx, m * dx)


def child_size(n_target: int, repeats: int) -> dict:
    import resource

    import numpy as np

    from porescale.builtin.kernels.standard import WendlandC2
    from porescale.neighbours import build_neighbours
    from porescale.pairs import PairCache

    per = (False, False)
    kernel = WendlandC2()
    pos, dx, lo, hi = _lattice(n_target)
    n = pos.shape[0]
    h = H_OVER_DX * dx
    radius = kernel.support_radius(h)

    # warm-up (compile or load from cache) on a small set
    small, _, slo, shi = _lattice(2000, seed=1)
    PairCache.build(small, build_neighbours(small, radius, slo, shi, per), kernel, h, slo, shi, per)

    # peak memory of one fresh build
    method = "VmHWM (clear_refs reset)" if _reset_peak() and _status_kb("VmHWM") else "ru_maxrss"
    rss0 = _status_kb("VmRSS")
    nl = build_neighbours(pos, radius, lo, hi, per)
    cache = PairCache.build(pos, nl, kernel, h, lo, hi, per)
    if method.startswith("VmHWM"):
        peak_kb = _status_kb("VmHWM")
    else:
        peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    peak_bytes = (peak_kb - rss0) * 1024
    npairs = nl.npairs
    cache_bytes = cache.nbytes()
    del cache, nl

    t = time.perf_counter
    best = {"nlist": np.inf, "cache": np.inf, "nlist_reuse": np.inf, "refill": np.inf}
    for rep in range(repeats):  # fresh arrays each time (previous set freed first)
        t0 = t()
        nl = build_neighbours(pos, radius, lo, hi, per)
        t1 = t()
        cache = PairCache.build(pos, nl, kernel, h, lo, hi, per)
        t2 = t()
        best["nlist"] = min(best["nlist"], t1 - t0)
        best["cache"] = min(best["cache"], t2 - t1)
        if rep < repeats - 1:
            del cache, nl
    for _ in range(repeats):  # steady state: rebuild and refill into the existing buffers
        t0 = t()
        nl = build_neighbours(pos, radius, lo, hi, per, reuse=nl)
        t1 = t()
        cache.refill(pos, nl)
        t2 = t()
        best["nlist_reuse"] = min(best["nlist_reuse"], t1 - t0)
        best["refill"] = min(best["refill"], t2 - t1)
    us = {k: v * 1e6 / n for k, v in best.items()}
    return {
        "n": n,
        "npairs": npairs,
        "nb_per_particle": npairs / n,
        "us": us,
        "peak_mb": peak_bytes / 2**20,
        "peak_bytes_per_particle": peak_bytes / n,
        "cache_bytes_per_particle": cache_bytes / n,
        "memory_method": method,
    }


def child_compile() -> dict:
    t0 = time.perf_counter()
    from porescale.builtin.kernels.standard import WendlandC2
    from porescale.neighbours import build_neighbours
    from porescale.pairs import PairCache

    t1 = time.perf_counter()
    pos, dx, lo, hi = _lattice(2000)
    kernel = WendlandC2()
    h = H_OVER_DX * dx
    t2 = time.perf_counter()
    nl = build_neighbours(pos, kernel.support_radius(h), lo, hi, (False, False))
    PairCache.build(pos, nl, kernel, h, lo, hi, (False, False))
    t3 = time.perf_counter()
    return {"import_s": t1 - t0, "first_call_s": t3 - t2}


# ---------------------------------------------------------------------------------------------
# parent side
# ---------------------------------------------------------------------------------------------
def _run_child(args: list[str], env: dict | None = None) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), *args]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        sys.stderr.write(out.stdout + out.stderr)
        raise SystemExit(f"child {' '.join(args)} failed")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _machine() -> dict:
    import numba
    import numpy

    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "numba_threads": numba.config.NUMBA_NUM_THREADS,
        "numba": numba.__version__,
        "numpy": numpy.__version__,
        "python": platform.python_version(),
    }


def _table(rows: list[dict]) -> list[str]:
    head = (
        "| N | neighbours / particle | nlist build (us/p) | cache build (us/p) | **sum, fresh** (us/p) "
        "| nlist rebuild, reuse (us/p) | cache refill (us/p) | **sum, steady state** (us/p) "
        "| peak memory (MB) | peak (bytes/p) | pair arrays (bytes/p) |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        u = r["us"]
        lines.append(
            f"| {r['n']:,} | {r['nb_per_particle']:.2f} | {u['nlist']:.3f} | {u['cache']:.3f} "
            f"| **{u['nlist'] + u['cache']:.3f}** | {u['nlist_reuse']:.3f} | {u['refill']:.3f} "
            f"| **{u['nlist_reuse'] + u['refill']:.3f}** | {r['peak_mb']:.1f} "
            f"| {r['peak_bytes_per_particle']:.0f} | {r['cache_bytes_per_particle']:.0f} |"
        )
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", nargs="+", default=["1e4", "1e5", "1e6"], help="particle counts (1e6 or 1000000)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (best is reported)")
    ap.add_argument("--markdown", metavar="PATH", help="also write the results as a markdown section")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time measurement")
    ap.add_argument("--child", type=float, help=argparse.SUPPRESS)
    ap.add_argument("--child-compile", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.child is not None:
        print(json.dumps(child_size(int(args.child), args.repeats)))
        return 0
    if args.child_compile:
        print(json.dumps(child_compile()))
        return 0

    mach = _machine()
    print(f"machine: {mach['cpu']}, {mach['cores']} cores, numba threads {mach['numba_threads']} "
          f"(numba {mach['numba']}, numpy {mach['numpy']}, Python {mach['python']})")
    print(f"lattice with +-{JITTER} dx jitter, h/dx = {H_OVER_DX}, Wendland C2, radius 2h = "
          f"{2 * H_OVER_DX:.1f} dx, non-periodic; best of {args.repeats} after warm-up\n")

    rows = []
    for size in args.sizes:
        r = _run_child(["--child", repr(float(size)), "--repeats", str(args.repeats)])
        rows.append(r)
        u = r["us"]
        print(f"  N = {r['n']:>9,}: nlist {u['nlist']:.3f} + cache {u['cache']:.3f} = "
              f"{u['nlist'] + u['cache']:.3f} us/p fresh; {u['nlist_reuse']:.3f} + {u['refill']:.3f} = "
              f"{u['nlist_reuse'] + u['refill']:.3f} us/p steady; peak {r['peak_mb']:.1f} MB "
              f"({r['peak_bytes_per_particle']:.0f} B/p)", flush=True)
    table = _table(rows)
    print()
    print("\n".join(table))
    method = rows[0]["memory_method"] if rows else "-"

    compile_lines: list[str] = []
    if not args.no_compile:
        with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache_dir:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
            cold = _run_child(["--child-compile"], env)
            warm = _run_child(["--child-compile"], env)
        compile_lines = [
            "| numba cache | import (s) | first build_neighbours + PairCache.build, 2000 particles (s) |",
            "|---|---|---|",
            f"| cold (empty NUMBA_CACHE_DIR: compiles) | {cold['import_s']:.2f} | {cold['first_call_s']:.2f} |",
            f"| warm (same dir: loads from cache) | {warm['import_s']:.2f} | {warm['first_call_s']:.2f} |",
        ]
        print()
        print("\n".join(compile_lines))

    if args.markdown:
        cmd = "PYTHONPATH=. .venv/bin/python benchmarks/bench_neighbours.py --sizes " + " ".join(args.sizes)
        if args.repeats != 3:
            cmd += f" --repeats {args.repeats}"
        md = [
            f"Machine: {mach['cpu']}, {mach['cores']} cores, numba threads {mach['numba_threads']} "
            f"(numba {mach['numba']}, numpy {mach['numpy']}, Python {mach['python']}).",
            "",
            "```",
            cmd,
            "```",
            "",
            f"Times are per particle, best of {args.repeats} after warm-up. Peak memory: {method} "
            "increase over one fresh `build_neighbours` + `PairCache.build` (positions not counted).",
            "",
            *table,
            "",
            *compile_lines,
            "",
        ]
        with open(args.markdown, "w") as f:
            f.write("\n".join(md))
        print(f"\nwrote {args.markdown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
