"""``porescale compare MATRIX.yaml [--out DIR] [--scheduler ADDRESS] [--workers N]``."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path


def add_parser(sub) -> None:
    c = sub.add_parser("compare", help="run a variant matrix -> error against run time (table, CSV, plot)")
    c.add_argument("matrix", help="matrix YAML (base config + axes), e.g. configs/compare/poiseuille_solvers.yaml")
    c.add_argument("--out", default=None, help="output folder (default: out/compare/<matrix name>)")
    c.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler (default: a local cluster, one worker per core)")
    c.add_argument("--workers", type=int, default=None,
                   help="workers of the local cluster (default: cores, or cores / --threads)")
    from porescale.cli import add_threads_flag

    add_threads_flag(c)
    c.set_defaults(func=cmd_compare)


def cmd_compare(args) -> int:
    from porescale.compare.execute import require_dask, run_matrix
    from porescale.compare.matrix import load_matrix
    from porescale.compare.report import write_reports
    from porescale.errors import ConfigError

    from porescale.preflight import check_output_dir

    if args.workers is not None and args.workers < 1:
        raise ConfigError([f"--workers {args.workers}: must be at least 1"])
    from porescale.cli import check_threads

    check_threads(args.threads)  # numba threads of each run (in each Dask worker)
    require_dask("porescale compare")  # an extra (porescale[compare]): say so before any work
    matrix = load_matrix(args.matrix)
    out = Path(args.out or Path("out") / "compare" / Path(args.matrix).stem)
    check_output_dir(out, "--out" if args.out else "the output folder (default out/compare/<matrix>; set --out)")
    _precheck(matrix)
    print(f"porescale compare: {matrix.title}: {len(matrix.runs)} runs -> {out}")
    rows = run_matrix(matrix, out, scheduler=args.scheduler, n_workers=workers_for(args), stream=sys.stdout,
                      **({"threads": args.threads} if args.threads is not None else {}))
    command = "porescale compare " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if len(sys.argv) > 2 \
        else f"porescale compare {args.matrix}"
    files = write_reports(matrix, rows, out, command)
    n_fail = sum(r["status"] != "ok" for _, r in rows)
    print(f"finished: {len(rows)} runs, {n_fail} failed; " + ", ".join(str(p) for p in files.values()))
    if n_fail:
        print(f"error: {n_fail} of {len(rows)} runs failed (reasons in {files.get('md', out)})", file=sys.stderr)
        return 1
    return 0


def workers_for(args) -> int | None:
    """The local cluster's workers: ``--workers``, or with ``--threads N`` the cores / N (None: the
    default of ``run_matrix``, one per core)."""
    if args.workers is not None or args.threads is None or args.scheduler:
        return args.workers
    import os

    return max(1, (os.cpu_count() or 1) // args.threads)


def _precheck(matrix) -> None:
    """Validate every run's config before starting a cluster.

    If no run has a valid config, that is a user mistake: a ConfigError naming the distinct problems.
    Runs with an invalid config among valid ones stay in the matrix and become failed rows with
    the reason (e.g. one variant names a plugin that is not installed here).
    """
    from porescale.config import load_config
    from porescale.errors import ConfigError
    from porescale.preflight import check_config
    from porescale.registry import get_registry

    registry = get_registry()
    problems: list[str] = []
    valid = 0
    for spec in matrix.runs:
        try:
            resolved = load_config(raw=matrix.base if spec.base is None else spec.base, overrides=spec.overrides,
                                   registry=registry)
            check_config(resolved, registry)  # e.g. a resolution whose estimate exceeds the memory
            valid += 1
        except ConfigError as exc:
            for line in exc.lines:
                if line not in problems:
                    problems.append(line)
    if not valid:
        raise ConfigError([f"{matrix.path}: no run has a valid config: {p}" for p in problems])
    for p in problems:
        print(f"warning: {p} (those runs will be failed rows)", file=sys.stderr)
