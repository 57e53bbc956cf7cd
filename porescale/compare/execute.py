"""Run the runs of a matrix on Dask distributed: one task per run, each with its own folder.

* Default cluster: a ``LocalCluster`` with one single-threaded worker *process* per core
  (``NUMBA_NUM_THREADS=1`` in every worker by default, ``--threads N`` for more, so runs do not
  fight over cores).  ``scheduler``
  connects to an existing cluster instead (its workers must import porescale and see the output
  folder).
* Each run writes ``<out>/runs/<run_id>/`` (``run.h5``, ``summary.json``).  A run that raises
  (a blow-up: ``SimulationError``; a bad config; a bug) is caught inside its task and becomes a
  failed row with the reason.  A run whose worker *process* dies is rescheduled once by the
  scheduler (``distributed.scheduler.allowed-failures = 1`` on the local cluster); if it dies
  again it is a failed row.  The other runs are unaffected.
* Resumable: a run whose folder holds a valid ``summary.json`` (finished, or failed inside the
  simulation, which is deterministic) is not run again; its row is rebuilt from the folder.
  Runs that failed for other reasons (worker death, config errors: ``failure.json``) are retried.
* Progress: one line per finished run, ``[k/n]``, on ``stream``.
* Compile warm-up: the first run on a worker would pay numba's compilation in its wall time (and
  skew the work-precision plot).  Before it is timed, each run does a warm-up on its worker: the
  same config for ``WARMUP_STEPS`` steps into a scratch folder, once per worker process and set of
  models (scene + ``models``).  Its wall time (compilation + set-up + those steps) is the row's
  ``compile_time_s`` (0 when the worker had already compiled for those models), a column of
  ``results.csv`` apart from ``wall_time_s``, which is the run's own time loop.
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
import time
from pathlib import Path

from porescale.compare.matrix import Matrix, RunSpec
from porescale.hooks import hookimpl

ATTEMPTS_FILE = "attempts"
SUBMISSION_FILE = "submission"
FAILURE_FILE = "failure.json"
WARMUP_FILE = "warmup.json"
#: steps of the compile warm-up before a run is timed
WARMUP_STEPS = 2
#: the (scene, models) this worker process has compiled for
_WARMED: set[str] = set()


# ---------------------------------------------------------------------------------------------
# the task (runs in a worker process)
# ---------------------------------------------------------------------------------------------
class _KillOwnWorker:
    """Test hook: kill this process (SIGKILL, like the OOM killer) after step ``at_step``."""

    def __init__(self, at_step: int):
        self.at_step = at_step

    @hookimpl
    def porescale_after_step(self, sim):
        if sim.step_count >= self.at_step:
            import signal

            os.kill(os.getpid(), signal.SIGKILL)


def _submission_of(run_dir: Path) -> str | None:
    try:
        return (run_dir / SUBMISSION_FILE).read_text().strip()
    except OSError:
        return None


def _bump_attempts(run_dir: Path) -> int:
    f = run_dir / ATTEMPTS_FILE
    try:
        n = int(f.read_text().strip()) + 1
    except (OSError, ValueError):
        n = 1
    f.write_text(f"{n}\n")
    return n


def warm_up(base: dict, overrides: list[str], resolved, run_dir: Path) -> float:
    """Compile on this worker before the run is timed: the same config for ``WARMUP_STEPS`` steps
    in a scratch folder (removed), once per worker process and (scene, models).  Returns its wall
    time (0.0 when already compiled), also written to ``run_dir/warmup.json``.  Never raises: a
    config that cannot run fails in the timed run itself, with its reason."""
    import shutil
    import tempfile

    from porescale.config import load_config
    from porescale.engine import Simulation

    cfg = resolved.config
    key = json.dumps([cfg.scene.name, cfg.models.model_dump(mode="json")], sort_keys=True, default=str)
    seconds = 0.0
    if key not in _WARMED:
        scratch = Path(tempfile.mkdtemp(prefix=".warmup-", dir=run_dir))
        t0 = time.perf_counter()
        try:
            warm = load_config(raw=base, overrides=[*overrides, f"time.max_steps={WARMUP_STEPS}",
                                                    "output.every=1000000", "output.times=[]",
                                                    "output.progress=off"])
            Simulation(warm, out_dir=scratch).run()
        except Exception:  # noqa: BLE001 - the timed run reports what is wrong
            pass
        finally:
            seconds = time.perf_counter() - t0
            shutil.rmtree(scratch, ignore_errors=True)
        _WARMED.add(key)
    (run_dir / WARMUP_FILE).write_text(json.dumps({"compile_time_s": seconds, "steps": WARMUP_STEPS}) + "\n")
    return seconds


def run_task(base: dict, run_id: str, overrides: list[str], run_dir: str, testing: dict | None = None,
             submission: str | None = None, threads: int = 1) -> dict:
    """Run one simulation into ``run_dir`` and return its row (never raises for a failed run).

    ``submission`` names the driver's submission of this task.  Dask recomputes a task whose
    *result* was lost with a dead worker, even though the task itself finished there; a task
    that finds a complete summary written under its own submission returns that run's row
    instead of running it again (the attempt counter is not bumped)."""
    os.environ.setdefault("NUMBA_NUM_THREADS", str(threads))
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.errors import PorescaleError, SimulationError
    from porescale.preflight import check_config, check_run, memory_error_line

    try:
        import numba

        numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))
    except Exception:  # pragma: no cover - numba without threading layer
        pass
    d = Path(run_dir)
    d.mkdir(parents=True, exist_ok=True)
    if submission is not None and _submission_of(d) == submission and valid_summary(d) is not None:
        return collect_row(d)
    if submission is not None:
        (d / SUBMISSION_FILE).write_text(f"{submission}\n")
    for stale in ("summary.json", FAILURE_FILE, WARMUP_FILE):
        (d / stale).unlink(missing_ok=True)
    attempt = _bump_attempts(d)
    observers = []
    kill = (testing or {}).get("kill_worker")
    if kill and attempt <= kill["attempts"]:
        observers.append(_KillOwnWorker(kill["at_step"]))
    t0 = time.perf_counter()
    resolved = None
    try:
        resolved = load_config(raw=base, overrides=overrides)
        check_config(resolved)  # the input checks of `porescale run` (porescale.preflight)
        warm_up(base, overrides, resolved, d)  # numba compiles here, not in the timed run
        sim = Simulation(resolved, out_dir=d, observers=observers)
        check_run(sim)
        sim.run()
    except SimulationError:
        pass  # the engine wrote summary.json with status "failed" and the reason
    except PorescaleError as exc:
        _write_failure(d, "; ".join(getattr(exc, "lines", None) or [str(exc)]), time.perf_counter() - t0)
    except MemoryError as exc:
        reason = memory_error_line(resolved, exc) if resolved is not None else f"out of memory: {exc}"
        _write_failure(d, reason, time.perf_counter() - t0)
    except Exception as exc:  # a bug in a model: still a row, with the reason
        _write_failure(d, f"internal error: {type(exc).__name__}: {exc}", time.perf_counter() - t0)
    return collect_row(d, attempts=attempt)


def _write_failure(d: Path, reason: str, wall: float) -> None:
    (d / FAILURE_FILE).write_text(json.dumps({"reason": reason, "wall_time_s": wall}) + "\n")


# ---------------------------------------------------------------------------------------------
# rows
# ---------------------------------------------------------------------------------------------
def valid_summary(run_dir: Path) -> dict | None:
    """The summary of a completed run folder, or None (missing, truncated, not a summary)."""
    from porescale.io import read_summary

    try:
        s = read_summary(Path(run_dir) / "summary.json")
    except (OSError, ValueError):
        return None
    if not isinstance(s, dict) or s.get("status") not in ("finished", "max_steps", "stopped", "failed"):
        return None
    return s


def _mean_ppe_iterations(h5: Path) -> float:
    from porescale.io import open_run

    try:
        with open_run(h5) as run:
            d = run.diagnostics
            if "ppe_iterations" not in d:
                return math.nan
            its = d["ppe_iterations"][d["step"] > 0]
            return float(its.mean()) if its.size else math.nan
    except Exception:
        return math.nan


def collect_row(run_dir: Path, attempts: int | None = None) -> dict:
    """The row of one run from its folder (summary.json, run.h5, failure.json)."""
    d = Path(run_dir)
    if attempts is None:
        try:
            attempts = int((d / ATTEMPTS_FILE).read_text().strip())
        except (OSError, ValueError):
            attempts = 0
    s = valid_summary(d)
    if s is None:
        try:
            f = json.loads((d / FAILURE_FILE).read_text())
        except (OSError, ValueError):
            f = {"reason": "no summary.json: the run did not complete"}
        return failed_row(f["reason"], attempts, f.get("wall_time_s", math.nan))
    try:
        compile_time = float(json.loads((d / WARMUP_FILE).read_text())["compile_time_s"])
    except (OSError, ValueError, KeyError, TypeError):
        compile_time = math.nan  # a run folder from before the warm-up
    errors = {k: float(v) for k, v in (s.get("reference_errors") or {}).items()}
    failed = s["status"] == "failed"
    stable = not failed and all(math.isfinite(v) for v in errors.values())
    reason = (s.get("failure") or {}).get("message", "") if failed else ""
    return {"status": "failed" if failed else "ok", "stable": stable, "failure": reason,
            "wall_time_s": float(s.get("wall_time_s", math.nan)), "steps": int(s.get("steps", 0)),
            "particles": int(s.get("particles", 0)), "ppe_iterations_mean": _mean_ppe_iterations(d / "run.h5"),
            "compile_time_s": compile_time, "errors": errors, "attempts": attempts}


def failed_row(reason: str, attempts: int = 0, wall: float = math.nan) -> dict:
    return {"status": "failed", "stable": False, "failure": reason, "wall_time_s": wall, "steps": 0,
            "particles": 0, "ppe_iterations_mean": math.nan, "compile_time_s": math.nan, "errors": {},
            "attempts": attempts}


# ---------------------------------------------------------------------------------------------
# the driver
# ---------------------------------------------------------------------------------------------
#: how to install what the driver needs (Dask is an extra: a single `porescale run` needs none of it)
DASK_INSTALL = "pip install 'porescale[compare]'"


def require_dask(command: str = "porescale compare / validate") -> None:
    """Dask distributed importable, or a one-line ``ConfigError`` (exit 2) saying how to install it.

    Dask is imported only here and in the driver below, never at module import, so that every
    other command works without it."""
    import importlib

    try:
        for module in ("dask", "distributed"):
            importlib.import_module(module)
    except ImportError as exc:
        from porescale.errors import ConfigError

        what = getattr(exc, "name", None) or "dask"
        raise ConfigError([f"{command}: runs on Dask distributed, which is not installed (no module {what!r}); "
                           f"install it with {DASK_INSTALL}"]) from None


def _local_client(n_workers: int | None, threads: int = 1):
    import dask
    from distributed import Client, LocalCluster

    n = n_workers or os.cpu_count() or 1
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.worker.daemon": False}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.CRITICAL, env={"NUMBA_NUM_THREADS": str(threads)})
        return Client(cluster), cluster


def run_matrix(matrix: Matrix, out_dir: str | Path, scheduler: str | None = None, n_workers: int | None = None,
               stream=None, threads: int = 1) -> list[tuple[RunSpec, dict]]:
    """Run (or resume) every run of ``matrix`` under ``out_dir``; rows in matrix order; each run
    with ``threads`` numba threads in its worker."""
    stream = stream or sys.stderr
    runs_dir = Path(out_dir).resolve() / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    rows: dict[str, dict] = {}
    todo: list[RunSpec] = []
    for spec in matrix.runs:
        d = runs_dir / spec.run_id
        if valid_summary(d) is not None:
            rows[spec.run_id] = dict(collect_row(d), resumed=True)
        else:
            todo.append(spec)
    n = len(matrix.runs)
    done = len(rows)
    if rows:
        print(f"compare: {done} of {n} runs already finished in {runs_dir} (skipped)", file=stream, flush=True)
    if todo:
        require_dask()
        from distributed import Client, as_completed

        if scheduler:
            client, cluster = Client(scheduler), None
        else:
            client, cluster = _local_client(n_workers, threads)
        try:
            nw = len(client.scheduler_info().get("workers", {}))
            print(f"compare: {len(todo)} runs on {nw} Dask workers ({scheduler or 'local cluster'})",
                  file=stream, flush=True)
            futures = {}
            for spec in todo:
                base = matrix.base if spec.base is None else spec.base
                key = f"porescale-run-{spec.run_id}-{time.time_ns()}"
                fut = client.submit(run_task, base, spec.run_id, spec.overrides, str(runs_dir / spec.run_id),
                                    spec.testing, key, threads, key=key, pure=False)
                futures[fut] = spec
            for fut in as_completed(list(futures)):
                spec = futures[fut]
                try:
                    row = fut.result()
                except Exception as exc:
                    row = collect_row(runs_dir / spec.run_id)
                    if row["status"] == "ok":
                        pass  # the run completed although its result was lost
                    elif "KilledWorker" in type(exc).__name__:
                        row = failed_row("its worker process died on every attempt (killed, out of memory or "
                                         "crashed); retried once", row["attempts"])
                    else:
                        row = failed_row(f"task error: {type(exc).__name__}: {exc}", row["attempts"])
                rows[spec.run_id] = row
                done += 1
                state = "ok" if row["status"] == "ok" else f"FAILED ({row['failure'][:80]})"
                label = (spec.variant_label if spec.variant else spec.run_id) + \
                    (f" @ {spec.resolution_label}" if spec.resolution_label else "")
                print(f"compare: [{done}/{n}] {label}: {row['wall_time_s']:.1f} s, {state}", file=stream, flush=True)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return [(spec, rows[spec.run_id]) for spec in matrix.runs]
