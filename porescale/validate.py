"""``porescale validate [--quick]``: every validation case against its analytic reference.

The cases are listed in ``configs/validation/cases.yaml`` (name, config, ``quick`` overrides,
``bounds`` / ``quick_bounds`` on the scene's reference errors).  Third-party scenes can add
cases with the class attribute ``validation_cases`` (declared on ``SceneBase``, empty there): a
sequence of mappings of the same form, with
``config`` an absolute path or relative to the current folder.  Registered scenes that have a
reference (they override ``reference_errors``) but no case are listed as not covered.

The runs go through the same Dask execution as ``porescale compare`` (one task per case, resumable
in ``--out``).  The report, ``docs/validation.md`` by default, starts with the command and the
generated tables and figures, followed verbatim by the hand-written fragments
``docs/validation/*.md`` in sorted filename order.  ``--quick`` also runs the quick subset of the
stability suite (``porescale.stability``), each case as ``stability_<name>``: it passes when the
reference set survives it and meets the case's reference bound, if it has one.  A run of only some cases (``--case``, or
another ``--cases`` index) writes its report next to the run folders (``OUT/validation.md``)
unless ``--doc`` names one, so the full report is never replaced by a partial one.  Exit status 1
when a case misses a bound or fails (with one ``error:`` line saying how many).
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import re
import shlex
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from porescale.config import display_path, examples_dir, repository_root
from porescale.yamlfile import read_yaml
from porescale.errors import ConfigError

#: the repository porescale runs from (a checkout or an editable install); None when installed
REPO = repository_root()
#: the folder above the package (the repository root, or site-packages)
ROOT = Path(__file__).resolve().parents[1]
#: the case index: configs/validation/cases.yaml of the repository, else the copy in the package
CASES = examples_dir() / "validation" / "cases.yaml"
#: the full report: docs/validation.md inside the repository, else validation.md in the current
#: folder (never a file of the installed package)
DOC = REPO / "docs" / "validation.md" if REPO is not None else Path("validation.md")
#: the hand-written fragments of the report (only in the repository)
FRAGMENTS = REPO / "docs" / "validation" if REPO is not None else None


@dataclass
class Case:
    name: str
    title: str
    config: Path
    quick: list[str] = field(default_factory=list)
    bounds: dict[str, float] = field(default_factory=dict)
    quick_bounds: dict[str, float] = field(default_factory=dict)

    def bounds_for(self, quick: bool) -> dict[str, float]:
        return {**self.bounds, **self.quick_bounds} if quick else dict(self.bounds)


def _case(entry: dict, where: str, base_dir: Path) -> Case:
    known = {"name", "title", "config", "quick", "bounds", "quick_bounds"}
    if not isinstance(entry, dict):
        raise ConfigError([f"{where}: a case must be a mapping with name and config; got {entry!r}"])
    bad = [str(k) for k in entry if k not in known]
    if bad or "name" not in entry or "config" not in entry:
        raise ConfigError([f"{where}: a case needs name and config (known keys: {', '.join(sorted(known))}); "
                           f"got {', '.join(map(str, entry))}"])
    quick = entry.get("quick") or []
    if not isinstance(quick, list) or not all(isinstance(q, str) for q in quick):
        raise ConfigError([f"{where}.quick: must be a list of PATH=VALUE overrides"])
    bounds = {}
    for key in ("bounds", "quick_bounds"):
        value = entry.get(key) or {}
        if not isinstance(value, dict):
            raise ConfigError([f"{where}.{key}: must be a mapping of error name to its largest value"])
        bounds[key] = {}
        for k, v in value.items():
            try:
                b = float(v)
            except (TypeError, ValueError):
                b = math.nan
            if isinstance(v, bool) or not (math.isfinite(b) and b >= 0.0):
                raise ConfigError([f"{where}.{key}.{k}: {v!r} is not a finite number >= 0"])
            bounds[key][str(k)] = b
    cfg = Path(str(entry["config"]))
    return Case(str(entry["name"]), str(entry.get("title", entry["name"])),
                cfg if cfg.is_absolute() else (base_dir / cfg).resolve(), list(quick),
                bounds["bounds"], bounds["quick_bounds"])


def load_cases(path: Path = CASES, registry=None) -> list[Case]:
    """The cases of the index file plus those declared by registered scenes."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError([f"{path}: no such case index"])
    data = read_yaml(path) or {}
    if not isinstance(data, dict) or not isinstance(data.get("cases"), list):
        raise ConfigError([f"{path}: expected a mapping with a list 'cases'"])
    cases = [_case(e, f"{path}: cases[{i}]", path.parent) for i, e in enumerate(data["cases"])]
    missing = [f"{path}: case {c.name}: config {c.config}: no such file" for c in cases if not c.config.is_file()]
    if missing:
        raise ConfigError(missing)
    if registry is None:
        from porescale.registry import get_registry

        registry = get_registry()
    for e in registry.entries("scene"):
        for i, entry in enumerate(e.cls.validation_cases):
            cases.append(_case(dict(entry), f"scene {e.name}: validation_cases[{i}]", Path.cwd()))
    names = [c.name for c in cases]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError([f"validation case names must be unique: {', '.join(dup)}"])
    return cases


def uncovered_scenes(cases: list[Case], registry) -> list[str]:
    """Registered scenes with a reference (``reference_errors`` overridden) and no case."""
    from porescale.config import load_raw
    from porescale.interfaces import SceneBase

    covered = set()
    for c in cases:
        try:
            covered.add(load_raw(c.config)["scene"]["name"])
        except (ConfigError, KeyError, TypeError):
            pass
    return [e.name for e in registry.entries("scene")
            if e.cls.reference_errors is not SceneBase.reference_errors and e.name not in covered]


# ---------------------------------------------------------------------------------------------
def _series_name(metric: str, diagnostics: dict) -> str | None:
    """The diagnostic time series of a bounded error: the error itself, or for a late-time mean
    (``laplace_error_mean_late``, ``contact_angle_error_mean_late_deg``) the error it averages."""
    for name in (metric, metric.replace("_mean_late", "")):
        if name in diagnostics:
            return name
    return None


def _figure(case: Case, run_dir: Path, metrics: list[str], path: Path, errors: dict | None = None,
            bounds: dict | None = None) -> Path | None:
    """The case's bounded errors over simulated time, log scale, one panel per unit.

    Each bounded error is drawn from its diagnostic time series (a late-time mean from the error it
    averages), or, when the scene reports it only at the end, as one marker at the final time; its
    bound is a dashed line of the same colour.  Values <= 0 are masked on the log axis (an error that
    is exactly 0 at every step is named in the legend).  The units are the run file's own
    (``diagnostics_units``), else ``porescale.plotting.unit_of``.  None (and no file) when no bounded
    error has a positive time series (the case's table then holds all there is)."""
    import textwrap

    import numpy as np

    from porescale.io import open_run
    from porescale.plotting import axis_label, label_axis, new_figure, plot_series, save, unit_of

    path = Path(path)
    errors = errors or {}
    bounds = bounds or {}
    file_units: dict[str, str] = {}
    try:
        with open_run(run_dir / "run.h5") as run:
            d = {k: np.asarray(v, dtype=float) for k, v in run.diagnostics.items()}
            file_units = dict(run.diagnostics_units or {})
    except Exception:
        d = {}
    t = d.get("time")
    if t is None or t.size == 0:
        path.unlink(missing_ok=True)
        return None
    items = []  # (metric, series name or None, unit)
    for m in metrics:
        s = _series_name(m, d)
        items.append((m, s, (file_units.get(s) if s else "") or unit_of(s or m)))  # the run's own units first

    def series_shown(s):
        return s is not None and bool(np.any(np.isfinite(d[s]) & (d[s] > 0)))

    if not any(series_shown(s) for _, s, _ in items):  # nothing over time: the table says it all
        path.unlink(missing_ok=True)
        return None
    units = list(dict.fromkeys(u for _, _, u in items))
    fig, axes = new_figure(1, len(units), width=6.0 if len(units) == 1 else 5.0 * len(units), height=3.6)
    for ax, unit in zip(axes[0], units):
        group = [(m, s) for m, s, u in items if u == unit]
        for i, (m, s) in enumerate(group):
            color = f"C{i}"
            bound = bounds.get(m)
            if s is not None and np.any(np.isfinite(d[s]) & (d[s] > 0)):
                label = m if s == m else f"{s} (bound on {m})"
                plot_series(ax, t, d[s], log_y=True, color=color, label=label)
                if s != m and errors.get(m) is not None and math.isfinite(errors[m]) and errors[m] > 0:
                    ax.plot([t[-1]], [errors[m]], marker="o", color=color, ls="none", label=f"{m} (final)")
            elif errors.get(m) is not None and math.isfinite(errors[m]) and errors[m] > 0:
                ax.set_yscale("log")
                ax.plot([t[-1]], [errors[m]], marker="o", color=color, ls="none",
                        label=f"{m} (final value; no time series)")
            else:
                ax.plot([], [], color=color, label=f"{m} = 0 (not shown on the log axis)")
            if bound is not None and bound > 0:
                ax.axhline(bound, color=color, ls="--", lw=0.9, label=f"bound {bound:g}")
        ax.set_yscale("log")
        span = float(t[-1] - t[0]) if t[-1] > t[0] else 1.0
        ax.set_xlim(float(t[0]), float(t[0]) + 1.03 * span)  # room for the final-value markers
        name = group[0][0] if len(group) == 1 and group[0][1] in (None, group[0][0]) else "error against the reference"
        label_axis(ax, x=("simulated time t", "s"), y=axis_label(name, unit))
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    title = case.title if len(case.title) <= 80 else "\n".join(textwrap.wrap(case.title, len(case.title) // 2 + 8))
    fig.suptitle(title, fontsize=9)
    return save(fig, path)


def _fmt(v) -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.3g}"


_MD_LINK = re.compile(r"(!?\[[^\]]*\])\(([^)\s]+)\)")


def relink(text: str, source_dir: Path, doc_dir: Path) -> str:
    """``text`` (Markdown written in ``source_dir``) with its relative link and image targets
    rewritten to point at the same files from ``doc_dir`` (a fragment's ``micromodel/a.png`` is
    ``validation/micromodel/a.png`` in docs/validation.md); anchors, absolute paths and URLs stay."""
    def sub(m: re.Match) -> str:
        target = m.group(2)
        if target.startswith(("#", "/")) or "://" in target or target.startswith("mailto:"):
            return m.group(0)
        new = os.path.relpath(Path(source_dir) / target, doc_dir)
        return f"{m.group(1)}({Path(new).as_posix()})"

    return _MD_LINK.sub(sub, text)


def write_report(doc: Path, command: str, quick: bool, results: list[tuple[Case, dict, Path]],
                 uncovered: list[str], fragments_dir: Path | None = FRAGMENTS,
                 elapsed_s: float | None = None) -> tuple[Path, int]:
    """Write the validation page; returns (path, number of cases out of bounds or failed)."""
    from porescale import __version__
    from porescale.io import git_revision

    doc = Path(doc)
    fig_dir = doc.parent / "validation" / "generated"
    lines = ["# Validation", "",
             f"Generated by `{command}` on {datetime.date.today().isoformat()} "
             f"({('git ' + (git_revision(REPO) or 'unknown')) if REPO is not None else 'porescale ' + __version__}, "
             f"{platform.node()}, one Dask worker per core, NUMBA_NUM_THREADS=1)"
             + (" with the coarse `quick` overrides of configs/validation/cases.yaml" if quick else "")
             + (f"; {elapsed_s:.0f} s for all cases (runs resumed from an earlier call count as 0)"
                if elapsed_s is not None else "") + ".",
             "Regenerate: `porescale validate` (full resolution, long) or `porescale validate --quick` "
             "(coarse, < 10 min on 2 cores). Cases, overrides and bounds: `configs/validation/cases.yaml`; "
             "hand-written notes: `docs/validation/*.md` (included below, do not edit this page).", "",
             "| case | scene | particles | steps | wall time (s) | result |", "|---|---|---|---|---|---|"]
    n_bad = 0
    details = []
    for case, row, run_dir in results:
        bounds = case.bounds_for(quick)
        rows = []
        ok = row["status"] == "ok"
        for m, b in bounds.items():
            v = row["errors"].get(m)
            good = v is not None and math.isfinite(v) and v <= b
            ok = ok and good
            rows.append(f"| {m} | {_fmt(v)} | {b:g} | {'yes' if good else '**no**'} |")
        for m, v in row["errors"].items():
            if m not in bounds:
                rows.append(f"| {m} | {_fmt(v)} | | |")
        n_bad += not ok
        result = "pass" if ok else ("**failed**: " + row["failure"] if row["status"] != "ok" else "**out of bounds**")
        scene = "-"
        try:
            scene = yaml.safe_load(case.config.read_text())["scene"]["name"]
        except Exception:
            pass
        lines.append(f"| [{case.name}](#{case.name}) | {scene} | {row['particles'] or '-'} | "
                     f"{row['steps'] or '-'} | {_fmt(row['wall_time_s'])} | {result.replace('|', '/')} |")
        cfg = display_path(case.config)
        sets = " ".join(f"--set {shlex.quote(s)}" for s in case.quick) if quick else ""
        part = [f"### {case.name}", "", f"{case.title}. Run: `porescale run {cfg}{(' ' + sets) if sets else ''}`", ""]
        part += ["| error | value | bound | within |", "|---|---|---|---|", *rows, ""]
        fig = _figure(case, run_dir, list(bounds), fig_dir / f"{case.name}.png", row["errors"], bounds)
        if fig is not None:
            part += [f"![{case.name}]({fig.relative_to(doc.parent).as_posix()})", ""]
        details += part
    lines.append("")
    if uncovered:
        lines += [f"Scenes with a reference but no validation case: {', '.join(uncovered)}.", ""]
    lines += ["## Generated results", ""] + details
    for frag in sorted(Path(fragments_dir).glob("*.md")) if fragments_dir is not None else []:
        text = relink(frag.read_text().rstrip(), frag.parent, doc.parent)
        lines += [f"<!-- included verbatim from docs/validation/{frag.name} -->", "", text, ""]
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text("\n".join(lines) + "\n")
    return doc, n_bad


# ---------------------------------------------------------------------------------------------
def add_parser(sub) -> None:
    v = sub.add_parser("validate", help="run every validation case against its reference -> docs/validation.md")
    v.add_argument("--quick", action="store_true", help="coarse resolutions (< 10 min on 2 cores)")
    v.add_argument("--case", action="append", default=[], metavar="NAME", help="only these cases (repeatable)")
    v.add_argument("--cases", default=str(CASES), help="case index (default: configs/validation/cases.yaml)")
    v.add_argument("--doc", default=None,
                   help="report to write (default, for every case of the standard index: docs/validation.md inside "
                        "the repository, else ./validation.md; "
                        "OUT/validation.md for a part of them, --case or --cases, so that the full report is never "
                        "replaced by a partial one)")
    v.add_argument("--out", default=None, help="run folders (default: out/validate or out/validate-quick)")
    v.add_argument("--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler")
    v.add_argument("--workers", type=int, default=None,
                   help="workers of the local cluster (default: cores, or cores / --threads)")
    from porescale.cli import add_threads_flag

    add_threads_flag(v)
    v.add_argument("--resume", action="store_true",
                   help="keep the finished runs of an earlier call (default: run every case anew, so that the "
                        "report describes the current code)")
    v.set_defaults(func=cmd_validate)


def cmd_validate(args) -> int:
    from porescale.compare.execute import run_matrix
    from porescale.compare.matrix import Matrix, RunSpec
    from porescale.config import load_raw
    from porescale.registry import get_registry

    from porescale.preflight import check_output_dir, check_output_file

    if args.workers is not None and args.workers < 1:
        raise ConfigError([f"--workers {args.workers}: must be at least 1"])
    from porescale.cli import check_threads

    check_threads(args.threads)  # numba threads of each case (in each Dask worker)
    registry = get_registry()
    cases = load_cases(Path(args.cases), registry)
    if args.quick and Path(args.cases).resolve() == CASES.resolve():
        from porescale.stability import quick_validation_cases

        cases += quick_validation_cases()  # the quick subset of the stability suite (survive, and any bound)
    n_all = len(cases)
    if args.case:
        unknown = [n for n in args.case if n not in {c.name for c in cases}]
        if unknown:
            raise ConfigError([f"--case {n}: no such case; cases: {', '.join(c.name for c in cases)}" for n in unknown])
        cases = [c for c in cases if c.name in args.case]
    out = Path(args.out or Path("out") / ("validate-quick" if args.quick else "validate"))
    check_output_dir(out, "--out" if args.out else "the run folder (default out/validate[-quick]; set --out)")
    partial = len(cases) < n_all or Path(args.cases).resolve() != CASES.resolve()
    doc_path = Path(args.doc) if args.doc else (out / "validation.md" if partial else DOC)
    check_output_file(doc_path, "--doc")
    specs = []
    for c in cases:
        base = load_raw(c.config)
        specs.append(RunSpec(c.name, {}, None, "", list(c.quick) if args.quick else [], base=base))
    matrix = Matrix(Path(args.cases), "validation", {}, [], {}, None, None, specs)
    print(f"porescale validate{' --quick' if args.quick else ''}: {len(cases)} cases -> {out}")
    if not args.resume:  # a finished run from older code would otherwise be reported as current
        import shutil

        for c in cases:
            shutil.rmtree(out / "runs" / c.name, ignore_errors=True)
    t0 = time.perf_counter()
    from porescale.compare.command import workers_for

    rows = run_matrix(matrix, out, scheduler=args.scheduler, n_workers=workers_for(args), stream=sys.stdout,
                      **({"threads": args.threads} if args.threads is not None else {}))
    elapsed = time.perf_counter() - t0
    results = [(c, row, out.resolve() / "runs" / c.name) for c, (_, row) in zip(cases, rows)]
    command = "porescale validate" + (" --quick" if args.quick else "") + "".join(f" --case {n}" for n in args.case)
    doc, n_bad = write_report(doc_path, command, args.quick, results, uncovered_scenes(cases, registry),
                              elapsed_s=elapsed)
    note = ""
    if partial and not args.doc:
        note = f" (a partial report; {DOC.relative_to(REPO) if REPO is not None else DOC} is written only by a " \
               f"run of every case)"
    print(f"wrote {doc}: {len(cases) - n_bad} of {len(cases)} cases within their bounds{note}")
    if n_bad:
        print(f"error: {n_bad} of {len(cases)} validation cases failed or are out of their bounds (see {doc})",
              file=sys.stderr)
    return 1 if n_bad else 0
