"""The ``porescale`` command line.

    porescale [--version] [-q | -v] COMMAND ...
    porescale run CONFIG [--set PATH=VALUE ...] [--out DIR] [--overwrite] [--threads N]
    porescale run --resume OUT [--set time.t_end=...]
    porescale plugins [--kind KIND]
    porescale config-schema
    porescale compare MATRIX.yaml [--out DIR] [--scheduler ADDRESS] [--workers N]
    porescale validate [--quick] [--case NAME ...] [--doc PATH]
    porescale geometry micromodel [--seed N --png PATH ...]

User mistakes (bad config, unknown plugin, unphysical parameter, unwritable output) and
simulation failures end with one line per problem on stderr and a non-zero exit (2 for input,
3 for a failed run, 1 for a failed comparison or validation and for an internal error, whose
traceback ``PORESCALE_TRACEBACK=1`` shows).  ``porescale run`` checks every input before any work:
the config (porescale.config), the output folder, the estimated memory, then the built scene
and the time step at t = 0 (porescale.preflight).

Messages go through ``logging`` (porescale.logs): ``-q`` shows warnings and errors only, the
default info, ``-v`` debug, on stderr.  ``porescale run`` prints its header, notes and plan on
stdout when stdout is a terminal and logs them otherwise (so a piped stdout holds the results
only), shows a progress bar on stderr when stderr is a terminal (porescale.progress), and writes
everything, down to debug, into ``run.log`` beside ``run.h5``.  ``--threads N`` sets numba's
thread count (at most the ``NUMBA_NUM_THREADS`` numba started with).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from porescale.errors import ConfigError, PorescaleError

#: set to 1 to see the traceback of an internal error instead of its one line
DEBUG_ENV = "PORESCALE_TRACEBACK"


def _out_dir(args, cfg) -> tuple[Path, str]:
    """The output folder of a run and the name of the setting it comes from."""
    if args.out:
        return Path(args.out), "--out"
    if cfg.output.dir:
        return Path(cfg.output.dir), "output.dir"
    return Path("out") / cfg.scene.name, "the output folder (default out/<scene>; set --out)"


def _earlier_run(out) -> str | None:
    """The file of an earlier run in the folder ``out``, if any."""
    from pathlib import Path

    from porescale.checkpoint import NAME

    for name in ("run.h5", "summary.json", NAME):
        if (Path(out) / name).exists():
            return name
    return None


def check_threads(n: int | None, flag: str = "--threads") -> None:
    """``--threads N`` is a thread count numba can run here: a one-line ``ConfigError`` otherwise."""
    if n is None:
        return
    if n < 1:
        raise ConfigError([f"{flag} {n}: must be at least 1"])
    import numba

    most = int(numba.config.NUMBA_NUM_THREADS)
    if n > most:
        raise ConfigError([f"{flag} {n}: at most {most} here (the threads numba starts with: NUMBA_NUM_THREADS, "
                           f"by default the number of cores)"])


def set_threads(n: int | None) -> None:
    """numba's thread count in this process (``--threads N``; None leaves it as it is)."""
    check_threads(n)
    if n is not None:
        import numba

        numba.set_num_threads(int(n))


def _progress_mode(mode: str) -> str:
    from porescale import logs

    return "off" if mode == "auto" and logs.quiet() else mode


def _cmd_run(args) -> int:
    from porescale import logs
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.preflight import check_config, check_output_dir, check_run, memory_error_line
    from porescale.progress import BUILDING, Progress
    from porescale.registry import get_registry

    set_threads(args.threads)
    registry = get_registry()
    progress = None
    header: list[str] = []
    warnings: list[str] = []
    try:
        if args.resume is not None:
            if args.config is not None or args.out is not None:
                raise ConfigError(["run --resume OUT continues the run in OUT with its own config: give neither "
                                   "CONFIG nor --out"])
            progress = Progress(mode=_progress_mode("auto"))
            progress.status(BUILDING)
            with logs.console_held(lambda: sim.setup.notes):
                sim = Simulation.resume(args.resume, registry, overrides=args.set)
            resolved = sim.resolved
            mode = _progress_mode(resolved.config.output.progress)
            if mode != "auto":
                progress.close()
                progress = Progress(mode=mode)
            header.append(f"porescale run: continuing {args.resume} from step {sim.resumed_at}, "
                          f"t = {sim.time:.6g} s")
        else:
            if args.config is None:
                raise ConfigError(["run: give a CONFIG file (or --resume OUT to continue a run)"])
            resolved = load_config(args.config, args.set, registry=registry)
            out, out_name = _out_dir(args, resolved.config)
            check_output_dir(out, out_name)  # input checks before any work (porescale.preflight)
            earlier = _earlier_run(out)
            if earlier is not None and not args.overwrite:
                raise ConfigError([f"{out_name}: {out} holds an earlier run ({earlier}); give --overwrite to "
                                   f"replace it, or --resume {out} to continue it"])
            warnings = check_config(resolved, registry)
            tcfg = resolved.config.time
            progress = Progress(tcfg.t_end, _progress_mode(resolved.config.output.progress),
                                max_steps=tcfg.max_steps)
            progress.status(BUILDING)  # the first run compiles the numba kernels here
            with logs.console_held(lambda: list(sim.setup.notes) + warnings):
                try:
                    sim = Simulation(resolved, registry, out_dir=out)
                except MemoryError as exc:  # numpy's _ArrayMemoryError included
                    raise ConfigError([memory_error_line(resolved, exc, registry)]) from None
                warnings += [w for w in check_run(sim) if w not in warnings]
        with logs.run_log(sim.out_dir, append=args.resume is not None):
            for w in warnings:
                logs.log.warning(w)
            for line in header:
                logs.report(line)
            logs.report(f"porescale run: scene {sim.scene.name}, {sim.particles.count} particles, "
                        f"dx = {sim.dx:.4g} m, h = {sim.h:.4g} m")
            for note in sim.setup.notes:
                logs.report(f"note: {note}")
            logs.report(sim.plan_text())
            summary = sim.run(progress)
            progress.close()
            return _report_run(sim, summary)
    finally:
        if progress is not None:
            progress.close()


def _report_run(sim, summary) -> int:
    """The result lines of a run (stdout, and the run log)."""
    from porescale.logs import echo

    steps_per_s = summary["steps"] / summary["wall_time_s"] if summary["wall_time_s"] > 0 else float("nan")
    if summary["status"] == "interrupted":
        import signal

        name = signal.Signals(summary["signal"]).name
        echo(f"interrupted by {name} after step {summary['steps']}, t = {summary['time']:.6g} s; checkpoint and "
             f"output in {sim.out_dir}; continue with: porescale run --resume {sim.out_dir}", sys.stderr)
        return 128 + int(summary["signal"])
    echo(f"finished: {summary['steps']} steps to t = {summary['time']:.6g} s in {summary['wall_time_s']:.2f} s "
         f"({steps_per_s:.1f} steps/s); status {summary['status']}")
    if summary["reference_errors"]:
        errs = ", ".join(f"{k} = {v:.3e}" for k, v in summary["reference_errors"].items())
        echo(f"errors against the reference: {errs}")
    if summary["counters"].get("correction_fallbacks"):
        echo(f"kernel-correction fallbacks (summed over steps): {summary['counters']['correction_fallbacks']}")
    echo(f"output: {sim.out_dir}/run.h5, {sim.out_dir}/run.xdmf, {sim.out_dir}/summary.json, {sim.out_dir}/run.log")
    return 0


def _fmt_default(v) -> str:
    s = repr(v)
    return s if len(s) < 40 else s[:37] + "..."


def _cmd_plugins(args) -> int:
    """Every plugin of every kind (or of ``--kind``) with one line per parameter: its type (a
    Literal's allowed values), bounds, default, unit (the description's trailing "[unit]") and
    description."""
    from porescale.registry import get_registry
    from porescale.reports_cli import parameter_lines

    reg = get_registry()
    kinds = [args.kind] if args.kind else reg.kinds()
    if args.kind is not None and args.kind not in reg.kinds():
        import difflib

        close = difflib.get_close_matches(args.kind, reg.kinds(), n=1, cutoff=0.5)
        raise ConfigError([f"--kind {args.kind}: unknown kind; kinds: {', '.join(reg.kinds())}"
                           + (f"; did you mean {close[0]!r}?" if close else "")])
    for kind in kinds:
        entries = reg.entries(kind)
        print(f"{kind}:")
        if not entries:
            print("    (none installed)")
        for e in entries:
            print(f"    {e.name:<22s} {e.package} {e.version}  - {e.cls.describe()}")
            for line in parameter_lines(e.cls.Params):
                print(f"        {line}")
    return 0


def _cmd_schema(args) -> int:
    from porescale.config import config_schema

    print(json.dumps(config_schema(), indent=2))
    return 0


def add_threads_flag(parser) -> None:
    """``--threads N`` (run, compare, validate)."""
    parser.add_argument("--threads", type=int, default=None, metavar="N",
                        help="numba threads per run (default: NUMBA_NUM_THREADS, the cores, for run; 1 per Dask "
                             "worker for compare and validate)")


def _add_global_flags(parser, shared: bool = False) -> None:
    """``-q`` / ``-v``; on the subcommands (``shared``) they default to nothing, so that the flag
    may come before or after the subcommand."""
    g = parser.add_mutually_exclusive_group()
    kw = {"default": argparse.SUPPRESS} if shared else {}
    g.add_argument("-q", "--quiet", dest="verbosity", action="store_const", const=-1, **kw,
                   help="warnings and errors only (no plan, no progress bar)")
    g.add_argument("-v", "--verbose", dest="verbosity", action="store_const", const=1, **kw,
                   help="debug messages too")
    if not shared:
        parser.set_defaults(verbosity=0)


def _share_global_flags(parser) -> None:
    """The global flags on every subcommand (and theirs), unless one defines them itself."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sp in action.choices.values():
                if not any(o in sp._option_string_actions for o in ("-q", "-v", "--quiet", "--verbose")):
                    _add_global_flags(sp, shared=True)
                _share_global_flags(sp)


def build_parser() -> argparse.ArgumentParser:
    from porescale import __version__

    p = argparse.ArgumentParser(prog="porescale", description="pore-scale two-phase flow with ISPH")
    p.add_argument("--version", action="version", version=f"porescale {__version__}")
    _add_global_flags(p)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one simulation from a YAML config")
    r.add_argument("config", nargs="?", default=None, help="run config (YAML)")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a config field by dotted path, e.g. models.kernel=cubic_spline")
    r.add_argument("--out", default=None, help="output folder (default: output.dir or out/<scene>)")
    r.add_argument("--overwrite", action="store_true", help="replace an earlier run in the output folder")
    r.add_argument("--resume", default=None, metavar="OUT", help="continue the run in OUT from its checkpoint")
    add_threads_flag(r)
    r.set_defaults(func=_cmd_run)
    pl = sub.add_parser("plugins", help="list the registered plugins with their parameters")
    pl.add_argument("--kind", default=None)
    pl.set_defaults(func=_cmd_plugins)
    s = sub.add_parser("config-schema", help="print the JSON schema of a run config")
    s.set_defaults(func=_cmd_schema)
    # comparisons and validation live in their own modules
    from porescale.compare.command import add_parser as add_compare
    from porescale.export_cli import add_parser as add_export
    from porescale.geometry_cli import add_parser as add_geometry
    from porescale.validate import add_parser as add_validate
    from porescale.stability import add_parser as add_stability

    add_compare(sub)
    add_export(sub)
    from porescale.reports_cli import add_parsers; add_parsers(sub)  # noqa: E702
    from porescale.examples import add_parser as add_examples; add_examples(sub)  # noqa: E702
    add_validate(sub)
    add_stability(sub)
    add_geometry(sub)
    _share_global_flags(p)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns its exit status (argparse's own errors exit 2 by ``SystemExit``)."""
    from porescale import logs

    args = build_parser().parse_args(argv)
    logs.configure(getattr(args, "verbosity", 0))
    try:
        return _call(args)
    finally:
        logs.reset()


def _call(args) -> int:
    """The command of ``args``; its errors as one line each (see the module's docstring)."""
    try:
        return args.func(args)
    except PorescaleError as exc:
        lines = getattr(exc, "lines", None) or str(exc).splitlines() or [type(exc).__name__]
        for line in lines:
            print(f"error: {line}", file=sys.stderr)
        if getattr(exc, "cause", None) == "I/O error":
            # an HDF5 file whose write failed (a full disk) makes the HDF5 library fail again when
            # it closes its files at interpreter exit (a segmentation fault): end here instead
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(exc.exit_code)
        return exc.exit_code
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except MemoryError as exc:
        print(f"error: out of memory{(': ' + ' '.join(str(exc).split())) if str(exc) else ''}; use a coarser "
              f"resolution (resolution.dx or the scene's particles_across)", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug, not an input: one line; the traceback with PORESCALE_TRACEBACK=1
        if os.environ.get(DEBUG_ENV, "") not in ("", "0"):
            raise
        text = " ".join(str(exc).split())
        print(f"error: internal error: {type(exc).__name__}{(': ' + text) if text else ''} "
              f"(set {DEBUG_ENV}=1 for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
