"""``porescale export``: copies of a run for tools without porescale (``porescale.io.export``).

    porescale export RUN --vtk OUT_DIR [--stem run]    # RUN_<index>.vtu per snapshot + run.pvd
    porescale export RUN --csv FILE                    # the diagnostics, units in the header

``RUN`` is a run folder or its ``run.h5``; it may still be running or have been killed.  ParaView
opens ``OUT_DIR/run.pvd`` (or the run's own ``run.xdmf``); meshio and VTK read each ``.vtu``.  A bad
argument is one ``error: ...`` line and exit status 2.
"""

from __future__ import annotations

from pathlib import Path

from porescale.errors import ConfigError


def add_parser(sub) -> None:
    e = sub.add_parser("export", help="write a run as VTK files (.vtu + .pvd) or its diagnostics as CSV")
    e.add_argument("run", help="run folder or run.h5")
    e.add_argument("--vtk", default=None, metavar="OUT_DIR", help="write one .vtu per snapshot and a .pvd here")
    e.add_argument("--stem", default="run", help="file name stem of the .vtu / .pvd files")
    e.add_argument("--csv", default=None, metavar="FILE", help="write the diagnostics as CSV (units in the header)")
    e.set_defaults(func=cmd_export)


def _run_file(arg: str) -> Path:
    p = Path(arg)
    if p.is_dir():
        p = p / "run.h5"
    if not p.is_file():
        raise ConfigError([f"RUN: no run file at {p}"])
    return p


def cmd_export(args) -> int:
    from porescale.preflight import check_output_dir, check_output_file

    if args.vtk is None and args.csv is None:
        raise ConfigError(["export: nothing to write: give --vtk OUT_DIR and/or --csv FILE"])
    path = _run_file(args.run)
    if args.vtk is not None:
        check_output_dir(args.vtk, "--vtk")
    if args.csv is not None:
        check_output_file(args.csv, "--csv")
    if not args.stem or "/" in args.stem or args.stem in (".", ".."):
        raise ConfigError([f"--stem: {args.stem!r} is not a file name stem"])

    from porescale.io import open_run
    from porescale.io.export import export_vtk, write_diagnostics_csv

    try:
        run = open_run(path)
    except (OSError, ValueError) as exc:
        raise ConfigError([f"RUN: {path} cannot be read as a run file: {' '.join(str(exc).split())}"]) from None
    with run:
        if args.vtk is not None:
            files = export_vtk(run, args.vtk, stem=args.stem)
            print(f"{len(files) - 1} snapshots -> {Path(args.vtk) / (args.stem + '.pvd')}")
        if args.csv is not None:
            target = write_diagnostics_csv(run, args.csv)
            print(f"{len(run.diagnostics['time'])} diagnostics rows -> {target}")
    return 0
