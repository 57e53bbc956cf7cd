"""The reports of finished runs as ``porescale`` subcommands.

    porescale report drainage OUT [PREFIX] [--a A --b B --c C --every N]
    porescale report throats OUT [--snapshot K --dp PA --json FILE]
    porescale report sweep OUT [OUT ...] --out PREFIX [--quasistatic QS_OUT --final OUT1,OUT2]
    porescale report resolution COARSE FINE [COARSE FINE ...] --out PREFIX [--tol 0.03]
    porescale report poiseuille OUT [OUT.png]
    porescale report capillary-rise OUT [PREFIX] [--window S --skip S]
    porescale report motion OUT [--bands ... --speeds]
    porescale report contact-line-bias [--across N --offsets N --caps --rows THETA]
    porescale snapshots OUT [OUT.png] [--snapshots 0,3,-1 --scale 1e3]

Each subcommand calls the ``main(argv)`` of its module in ``porescale.analysis`` (also runnable as
``python -m porescale.analysis.<module>``), with that module's own options: the subcommand's parser
is built from the module's parser (its ``build_parser()``, else the parser its ``main`` makes), when
the subcommand is used, so ``porescale report drainage --help`` shows the options of
``porescale.analysis.drainage_report``.  OUT is a run folder made by ``porescale run`` (or its
``run.h5``; ``sweep`` takes several, each checked); the files a report writes go into OUT unless
named.  A missing run is one line and exit status 2: ``error: OUT: no run.h5 (a run folder made by
porescale run)``.
"""

from __future__ import annotations

import argparse
import copy
import importlib
import sys
from dataclasses import dataclass, field
from pathlib import Path

from porescale.errors import ConfigError


@dataclass(frozen=True)
class Report:
    """One subcommand: ``module`` in porescale.analysis, what its first positional takes
    (``"dir"``: the run folder, ``"h5"``: the run.h5, None: no run), and the default file names, in
    OUT, of its other positionals (in their order)."""

    name: str
    module: str
    help: str
    run_arg: str | None = "dir"
    outputs: tuple[str, ...] = field(default_factory=tuple)


REPORTS = (
    Report("drainage", "drainage_report", "pc-Sw-awn data, free energy, saturation history of a drainage run "
           "(CSV, JSON, figure)", "dir", ("drainage_report",)),
    Report("throats", "throat_occupancy", "which throats of a micro-model the non-wetting phase holds, against "
           "their entry pressures", "dir"),
    Report("sweep", "sweep_report", "a pressure sweep of dynamic drainage runs side by side: S_w, p_c, areas, "
           "F against t, p_c - S_w, final states, table and checks (Kunz Fig. 9, 12, 13)", "dir"),
    Report("resolution", "resolution_report", "one drainage at two resolutions: the largest S_w(t) difference and "
           "the throats invaded in one run only", "dir"),
    Report("poiseuille", "poiseuille_report", "velocity profiles and pressure along the channel of a poiseuille "
           "run (Kunz Fig. 5)", "dir", ("poiseuille_report.png",)),
    Report("capillary-rise", "capillary_rise_report", "dynamic contact angle and h_w(t) of a capillary_rise run "
           "against the reduced model (Kunz Fig. 7)", "dir", ("capillary_rise_report",)),
    Report("motion", "motion_consistency", "displacement rate against velocity between the last two snapshots",
           "h5"),
    Report("contact-line-bias", "contact_line_bias", "near-wall bias of the CLF contact angle on a straight "
           "interface (no run needed)", None),
)
SNAPSHOTS = Report("snapshots", "phase_snapshots", "figure of the phase distribution in snapshots of a run",
                   "h5", ("phase_snapshots.png",))


def _module(report: Report):
    return importlib.import_module(f"porescale.analysis.{report.module}")


class _Captured(Exception):
    def __init__(self, parser):
        self.parser = parser


def module_parser(report: Report) -> argparse.ArgumentParser:
    """The argument parser of the report's module: its ``build_parser()``, else the parser that its
    ``main`` builds (caught when ``main`` parses, before it does any work)."""
    mod = _module(report)
    if callable(getattr(mod, "build_parser", None)):
        return mod.build_parser()
    original = argparse.ArgumentParser.parse_args

    def capture(self, args=None, namespace=None):
        raise _Captured(self)

    argparse.ArgumentParser.parse_args = capture
    try:
        mod.main([])
    except _Captured as got:
        return got.parser
    finally:
        argparse.ArgumentParser.parse_args = original
    raise RuntimeError(f"porescale.analysis.{report.module}.main does not parse its arguments with argparse")


class _ReportParser(argparse.ArgumentParser):
    """A subcommand parser that takes its arguments from the module's parser when first used (so that
    building the ``porescale`` parser imports no analysis module)."""

    _report: Report
    _ready: bool

    def _fill(self) -> None:
        if getattr(self, "_ready", True):
            return
        self._ready = True
        report = self._report
        src = module_parser(report)
        self.description = src.description
        self.formatter_class = src.formatter_class
        self.epilog = (f"Runs porescale.analysis.{report.module}.main (also: python -m "
                       f"porescale.analysis.{report.module}).")
        positionals = [a for a in src._actions if not a.option_strings]
        outputs = list(report.outputs)
        copied = []
        for i, action in enumerate(positionals):
            a = copy.copy(action)
            if i == 0 and report.run_arg is not None:
                a.metavar = "OUT"
                a.help = ("a run folder made by porescale run (or its run.h5)"
                          + (f"; {action.help}" if action.help else ""))
            elif outputs and a.nargs is None:
                default = outputs.pop(0)
                a.nargs, a.default = "?", None
                a.help = (action.help + "; " if action.help else "") + f"default: OUT/{default}"
            elif outputs and a.nargs == "?":
                outputs.pop(0)
            copied.append((action, a))
        self._copies = copied
        for _, a in copied:
            self._add_action(a)
        self._module_options = []  # only these go to the module (not the global flags of porescale)
        for action in src._actions:
            if action.option_strings and not isinstance(action, argparse._HelpAction):
                a = copy.copy(action)
                self._add_action(a)
                self._module_options.append(a)

    def parse_known_args(self, args=None, namespace=None):
        self._fill()
        return super().parse_known_args(args, namespace)

    def format_help(self):
        self._fill()
        return super().format_help()

    def format_usage(self):
        self._fill()
        return super().format_usage()


def _add(sub, report: Report) -> argparse.ArgumentParser:
    p = sub.add_parser(report.name, help=report.help, description=report.help)
    p.__class__ = _ReportParser  # a plain ArgumentParser until here; the arguments come when it is used
    p._report = report
    p._ready = False
    p.set_defaults(func=run_report, _report=report, _parser=p)
    return p


def add_parsers(sub) -> None:
    """``porescale report <name>`` for every report, and ``porescale snapshots``."""
    r = sub.add_parser("report", help="reports of finished runs: " + ", ".join(x.name for x in REPORTS),
                       description="reports of finished runs (each is python -m porescale.analysis.<module>)")
    rs = r.add_subparsers(dest="report", required=True, metavar="REPORT")
    for report in REPORTS:
        _add(rs, report)
    _add(sub, SNAPSHOTS)


# ---------------------------------------------------------------------------------------------
def _run_paths(value: str) -> tuple[Path, Path]:
    """(run folder, run.h5) of OUT; a ConfigError when there is no run.h5."""
    p = Path(value)
    h5 = p if p.suffix == ".h5" and p.is_file() else p / "run.h5"
    if not h5.is_file():
        raise ConfigError([f"{value}: no run.h5 (a run folder made by porescale run)"])
    return h5.parent, h5


def _argv_of(parser: argparse.ArgumentParser, args) -> list[str]:
    """The module's argv from the parsed subcommand: positionals in order, then the options given."""
    argv: list[str] = []
    for action in parser._module_options:
        value = getattr(args, action.dest, None)
        if value == action.default:
            continue
        opt = action.option_strings[-1] if action.option_strings[-1].startswith("--") else action.option_strings[0]
        if isinstance(action, argparse._StoreConstAction):  # store_true / store_false / store_const
            argv.append(opt)
        elif isinstance(action, argparse._CountAction):
            argv += [opt] * int(value or 0)
        elif isinstance(action, (argparse._AppendAction, argparse._ExtendAction)):
            for v in value or []:
                argv += [opt] + ([str(x) for x in v] if isinstance(v, (list, tuple)) else [str(v)])
        elif isinstance(value, (list, tuple)):
            argv += [opt] + [str(v) for v in value]
        else:
            argv += [opt, str(value)]
    return argv


def run_report(args) -> int:
    """Call the module's ``main`` with the subcommand's arguments (OUT checked, default outputs in OUT)."""
    report: Report = args._report
    parser: _ReportParser = args._parser
    parser._fill()
    copies = getattr(parser, "_copies", [])
    positionals: list[str] = []
    run_dir = None
    out_value = ""
    defaults = iter(report.outputs)
    for i, (orig, action) in enumerate(copies):
        value = getattr(args, action.dest, None)
        if i == 0 and report.run_arg is not None and value is not None:  # OUT (optional: --config X)
            values = list(value) if isinstance(value, (list, tuple)) else [value]  # nargs="+": OUT [OUT ...]
            out_value = " ".join(values)
            paths = [_run_paths(v) for v in values]
            run_dir = paths[0][0]
            value = [str(d if report.run_arg == "dir" else h5) for d, h5 in paths]
        elif orig.nargs in (None, "?") and i > 0:
            default = next(defaults, None)
            if value is None and orig.nargs is None and default is not None and run_dir is not None:
                value = str(run_dir / default)
        if value is None:
            continue
        positionals += [str(v) for v in value] if isinstance(value, (list, tuple)) else [str(value)]
    argv = positionals + _argv_of(parser, args)
    try:
        code = _module(report).main(argv)
    except SystemExit as exc:  # the module's own argparse errors and ``raise SystemExit("error: ...")``
        if isinstance(exc.code, str):
            print(exc.code if exc.code.startswith("error:") else f"error: {exc.code}", file=sys.stderr)
            return 2
        return int(exc.code or 0)
    except KeyError as exc:  # a diagnostic or parameter the report needs is not in this run
        raise ConfigError([f"{out_value}: not a run that porescale {_command(report)} reads "
                           f"(it has no {exc})"]) from None
    except BrokenPipeError:  # output piped into `head`: porescale's main handles it
        raise
    except (OSError, ValueError) as exc:
        raise ConfigError([f"porescale {_command(report)}: {' '.join(str(exc).split())}"]) from None
    return int(code or 0)


def _command(report: Report) -> str:
    return ("report " if report in REPORTS else "") + report.name


# ---------------------------------------------------------------------------------------------
# `porescale plugins`: one line per parameter
# ---------------------------------------------------------------------------------------------
_UNIT_AT_END = __import__("re").compile(r"\s*\[([^\[\]]+)\]\s*\.?\s*$")


_UNIT_INSIDE = __import__("re").compile(r"\[([A-Za-z][A-Za-z0-9^/ .*-]*)\]")


def split_unit(description: str | None) -> tuple[str, str]:
    """(description, unit): a trailing "[unit]" is taken off the description; else the first
    bracketed unit inside it (``gravity [m/s^2], acting in -y``) is the unit and the text stays."""
    text = " ".join((description or "").split())
    m = _UNIT_AT_END.search(text)
    if m:
        unit = m.group(1).strip()
        return text[:m.start()], ("" if unit == "-" else unit)
    m = _UNIT_INSIDE.search(text)
    return text, (m.group(1).strip() if m else "")


def _yaml_value(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_yaml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_yaml_value(x)}" for k, x in v.items()) + "}"
    return str(v)


def type_text(annotation) -> str:
    """A parameter's type as a user reads it: ``one of a | b`` for a Literal, ``float or null``."""
    import types
    import typing

    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return "one of " + " | ".join(_yaml_value(v) for v in typing.get_args(annotation))
    if origin is typing.Union or (hasattr(types, "UnionType") and isinstance(annotation, types.UnionType)):
        parts = []
        for a in typing.get_args(annotation):
            if a is type(None):
                parts.append("null")
            elif typing.get_origin(a) is typing.Literal:
                parts += [_yaml_value(v) for v in typing.get_args(a)]
            else:
                parts.append(type_text(a))
        return " or ".join(parts)
    if isinstance(annotation, type) and origin is None:
        return annotation.__name__
    return str(annotation).replace("typing.", "").replace("NoneType", "null")


def _bounds_text(field) -> str:
    marks = []
    for m in getattr(field, "metadata", []) or []:
        for attr, op in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(m, attr, None)
            if v is not None:
                marks.append(f"{op} {_yaml_value(v)}")
    return ", ".join(marks)


def parameter_lines(params_cls) -> list[str]:
    """``name: TYPE [BOUNDS] = DEFAULT [UNIT]  - description`` for every field of a plugin's Params."""
    lines = []
    for name, info in params_cls.model_fields.items():
        desc, unit = split_unit(info.description)
        if info.is_required():
            default = "<required>"
        else:
            default = info.get_default(call_default_factory=True)
            default = _yaml_value(default)
            if len(default) > 40:
                default = default[:37] + "..."
        bounds = _bounds_text(info)
        text = f"{name}: {type_text(info.annotation)}{(' ' + bounds) if bounds else ''} = {default}"
        if unit:
            text += f" [{unit}]"
        if desc:
            text += f"  - {desc}"
        lines.append(text)
    return lines
