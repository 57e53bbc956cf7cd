"""The ``porescale`` command line.

    porescale run CONFIG [--set PATH=VALUE ...] [--out DIR] [--overwrite]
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


def _cmd_run(args) -> int:
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.preflight import check_config, check_output_dir, check_run, memory_error_line
    from porescale.progress import Progress
    from porescale.registry import get_registry

    registry = get_registry()
    if args.resume is not None:
        if args.config is not None or args.out is not None:
            raise ConfigError(["run --resume OUT continues the run in OUT with its own config: give neither "
                               "CONFIG nor --out"])
        sim = Simulation.resume(args.resume, registry, overrides=args.set)
        resolved = sim.resolved
        print(f"porescale run: continuing {args.resume} from step {sim.resumed_at}, t = {sim.time:.6g} s")
    else:
        if args.config is None:
            raise ConfigError(["run: give a CONFIG file (or --resume OUT to continue a run)"])
        resolved = load_config(args.config, args.set, registry=registry)
        out, out_name = _out_dir(args, resolved.config)
        check_output_dir(out, out_name)  # input checks before any work (porescale.preflight)
        earlier = _earlier_run(out)
        if earlier is not None and not args.overwrite:
            raise ConfigError([f"{out_name}: {out} holds an earlier run ({earlier}); give --overwrite to replace "
                               f"it, or --resume {out} to continue it"])
        warnings = check_config(resolved, registry)
        try:
            sim = Simulation(resolved, registry, out_dir=out)
        except MemoryError as exc:  # numpy's _ArrayMemoryError included
            raise ConfigError([memory_error_line(resolved, exc, registry)]) from None
        warnings += [w for w in check_run(sim) if w not in warnings]
        for w in warnings:
            print(f"warning: {w}", file=sys.stderr)
    print(f"porescale run: scene {sim.scene.name}, {sim.particles.count} particles, dx = {sim.dx:.4g} m, "
          f"h = {sim.h:.4g} m")
    for note in sim.setup.notes:
        print(f"note: {note}")
    print(sim.plan_text())
    progress = Progress(resolved.config.time.t_end, resolved.config.output.progress)
    try:
        summary = sim.run(progress)
    finally:
        progress.close()
    steps_per_s = summary["steps"] / summary["wall_time_s"] if summary["wall_time_s"] > 0 else float("nan")
    if summary["status"] == "interrupted":
        import signal

        name = signal.Signals(summary["signal"]).name
        print(f"interrupted by {name} after step {summary['steps']}, t = {summary['time']:.6g} s; checkpoint and "
              f"output in {sim.out_dir}; continue with: porescale run --resume {sim.out_dir}", file=sys.stderr)
        return 128 + int(summary["signal"])
    print(f"finished: {summary['steps']} steps to t = {summary['time']:.6g} s in {summary['wall_time_s']:.2f} s "
          f"({steps_per_s:.1f} steps/s); status {summary['status']}")
    if summary["reference_errors"]:
        errs = ", ".join(f"{k} = {v:.3e}" for k, v in summary["reference_errors"].items())
        print(f"errors against the reference: {errs}")
    if summary["counters"].get("correction_fallbacks"):
        print(f"kernel-correction fallbacks (summed over steps): {summary['counters']['correction_fallbacks']}")
    print(f"output: {sim.out_dir}/run.h5, {sim.out_dir}/run.xdmf, {sim.out_dir}/summary.json")
    return 0


def _fmt_default(v) -> str:
    s = repr(v)
    return s if len(s) < 40 else s[:37] + "..."


def _cmd_plugins(args) -> int:
    from porescale.registry import get_registry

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
            for pname, (ptype, default) in e.parameters().items():
                print(f"        {pname}: {ptype} = {_fmt_default(default)}")
    return 0


def _cmd_schema(args) -> int:
    from porescale.config import config_schema

    print(json.dumps(config_schema(), indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="porescale", description="pore-scale two-phase flow with ISPH")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run one simulation from a YAML config")
    r.add_argument("config", nargs="?", default=None, help="run config (YAML)")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a config field by dotted path, e.g. models.kernel=cubic_spline")
    r.add_argument("--out", default=None, help="output folder (default: output.dir or out/<scene>)")
    r.add_argument("--overwrite", action="store_true", help="replace an earlier run in the output folder")
    r.add_argument("--resume", default=None, metavar="OUT", help="continue the run in OUT from its checkpoint")
    r.set_defaults(func=_cmd_run)
    pl = sub.add_parser("plugins", help="list the registered plugins with their parameters")
    pl.add_argument("--kind", default=None)
    pl.set_defaults(func=_cmd_plugins)
    s = sub.add_parser("config-schema", help="print the JSON schema of a run config")
    s.set_defaults(func=_cmd_schema)
    # comparisons and validation live in their own modules
    from porescale.compare.command import add_parser as add_compare
    from porescale.geometry_cli import add_parser as add_geometry
    from porescale.validate import add_parser as add_validate

    add_compare(sub)
    add_validate(sub)
    add_geometry(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns its exit status (argparse's own errors exit 2 by ``SystemExit``)."""
    args = build_parser().parse_args(argv)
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
