"""The ``porescale`` command line.

    porescale run CONFIG [--set PATH=VALUE ...] [--out DIR]
    porescale plugins [--kind KIND]
    porescale config-schema
    porescale compare MATRIX.yaml [--out DIR] [--scheduler ADDRESS] [--workers N]
    porescale validate [--quick] [--case NAME ...] [--doc PATH]
    porescale geometry micromodel [--seed N --png PATH ...]

User mistakes (bad config, unknown plugin, unphysical parameter) and simulation failures end
with one line per problem on stderr and a non-zero exit (2 for input, 3 for a failed run).
"""

from __future__ import annotations

import argparse
import json
import sys

from porescale.errors import PorescaleError


def _cmd_run(args) -> int:
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.progress import Progress
    from porescale.registry import get_registry

    registry = get_registry()
    resolved = load_config(args.config, args.set, registry=registry)
    sim = Simulation(resolved, registry, out_dir=args.out)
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
    for kind in kinds:
        if kind not in reg.kinds():
            raise PorescaleError(f"unknown kind {kind!r}; kinds: {', '.join(reg.kinds())}")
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
    r.add_argument("config")
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                   help="override a config field by dotted path, e.g. models.kernel=cubic_spline")
    r.add_argument("--out", default=None, help="output folder (default: output.dir or out/<scene>)")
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
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except PorescaleError as exc:
        lines = getattr(exc, "lines", None) or str(exc).splitlines() or [type(exc).__name__]
        for line in lines:
            print(f"error: {line}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
