"""``porescale stability [--quick]``: stiff and extreme cases over a matrix of model combinations.

The suite is ``configs/stability/suite.yaml``: a ``reference_set`` (overrides that make every case
run the two-phase reference models), ``rows`` (model combinations: overrides on top of a case, and
the model kinds they need), ``groups`` (named lists of rows) and ``cases`` (a shipped config, the
overrides that make it the case, the rows it runs, an optional reference error with a bound, an
optional fixed time step as a multiple of a stability limit).  The runs go through the Dask
execution of ``porescale compare`` (resumable in ``--out``).

For each run the report gives: survived or failed (step, time, cause), the largest spurious speed
over the second half of the run (as a capillary number where the scene reports one), the largest
number-density error, the largest phase-mixing index, the change of the real fluid particle count
(the mass in a closed box: any change is an escape or an open-boundary imbalance), the kinetic
energy at the end against its largest value, the PPE iterations, the reference error against its
bound and the cost. The page, ``docs/stability.md`` by default, starts with the command and the
wall time of the whole suite, then the map (``docs/stability/generated/stability_map.png``) and a
table per case, followed verbatim by the hand-written fragments ``docs/stability/*.md`` (the
mechanism and the bound of each known instability).  Exit status 1 when a run of the reference row
fails or misses its bound, unless the case names it as a known failure (``expect_failure``: the
bound it lies outside).
"""

from __future__ import annotations

import datetime
import math
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from porescale.config import examples_dir, repository_root
from porescale.errors import ConfigError
from porescale.yamlfile import read_yaml

REPO = repository_root()
SUITE = examples_dir() / "stability" / "suite.yaml"
DOC = REPO / "docs" / "stability.md" if REPO is not None else Path("stability.md")
FRAGMENTS = REPO / "docs" / "stability" if REPO is not None else None
#: the row whose failures and misses set the exit status
REFERENCE_ROW = "reference"


@dataclass
class Row:
    name: str
    overrides: list[str]
    needs: list[str]
    title: str


@dataclass
class Case:
    name: str
    title: str
    config: Path
    overrides: list[str]
    rows: list[str]
    reference: dict | None = None
    dt: dict | None = None
    quick: bool = False
    expect_failure: str | None = None   # a known failure of the reference set: the bound it lies outside


@dataclass
class Suite:
    path: Path
    reference_set: list[str]
    rows: dict[str, Row]
    cases: list[Case] = field(default_factory=list)


def _strings(value, where: str) -> list[str]:
    if value is None:
        return []
    if not isinstance(value, list) or not all(isinstance(s, str) for s in value):
        raise ConfigError([f"{where}: must be a list of PATH=VALUE overrides"])
    return list(value)


def load_suite(path: Path = SUITE) -> Suite:
    """The suite file, checked; every problem is a one-line ``ConfigError``."""
    path = Path(path)
    raw = read_yaml(path)
    if not isinstance(raw, dict):
        raise ConfigError([f"{path}: must be a mapping with rows and cases"])
    unknown = set(raw) - {"reference_set", "rows", "groups", "cases"}
    if unknown:
        raise ConfigError([f"{path}: unknown key {k!r}" for k in sorted(unknown)])
    rows = {}
    for name, r in (raw.get("rows") or {}).items():
        if not isinstance(r, dict) or set(r) - {"set", "needs", "title"}:
            raise ConfigError([f"{path}: rows.{name}: a mapping of set, needs, title"])
        rows[name] = Row(name, _strings(r.get("set"), f"rows.{name}.set"), list(r.get("needs") or []),
                         str(r.get("title", name)))
    if REFERENCE_ROW not in rows:
        raise ConfigError([f"{path}: rows: the row {REFERENCE_ROW!r} is required"])
    groups = raw.get("groups") or {}

    def expand(names, where) -> list[str]:
        out: list[str] = []
        for n in ([names] if isinstance(names, str) else list(names or [])):
            if n in groups:
                out += expand(groups[n], where)
            elif n in rows:
                out.append(n)
            else:
                raise ConfigError([f"{where}: no row or group {n!r}; rows: {', '.join(rows)}; "
                                   f"groups: {', '.join(groups) or 'none'}"])
        return list(dict.fromkeys(out))

    suite = Suite(path, _strings(raw.get("reference_set"), "reference_set"), rows)
    seen = set()
    for i, c in enumerate(raw.get("cases") or []):
        where = f"{path}: cases[{i}]"
        known = {"name", "title", "config", "set", "rows", "reference", "dt", "quick", "expect_failure"}
        if not isinstance(c, dict) or "name" not in c or "config" not in c or set(c) - known:
            raise ConfigError([f"{where}: a mapping with name, config and optionally {', '.join(sorted(known - {'name', 'config'}))}"])
        if c["name"] in seen:
            raise ConfigError([f"{where}: duplicate case name {c['name']!r}"])
        seen.add(c["name"])
        cfg = Path(c["config"])
        cfg = cfg if cfg.is_absolute() else (path.parent / cfg).resolve()
        if not cfg.is_file():
            raise ConfigError([f"{where}.config: no such file {cfg}"])
        ref = c.get("reference")
        if ref is not None and (not isinstance(ref, dict) or set(ref) != {"metric", "bound"}):
            raise ConfigError([f"{where}.reference: must be {{metric: NAME, bound: NUMBER}}"])
        dt = c.get("dt")
        if dt is not None and (not isinstance(dt, dict) or set(dt) != {"limit", "factor"} or
                               not isinstance(dt["factor"], (int, float)) or dt["factor"] <= 0):
            raise ConfigError([f"{where}.dt: must be {{limit: NAME, factor: NUMBER > 0}}"])
        suite.cases.append(Case(c["name"], str(c.get("title", c["name"])), cfg, _strings(c.get("set"), f"{where}.set"),
                                expand(c.get("rows", REFERENCE_ROW), f"{where}.rows"), ref, dt,
                                bool(c.get("quick", False)), c.get("expect_failure")))
    return suite


# ---------------------------------------------------------------------------------------------
# the runs
# ---------------------------------------------------------------------------------------------
def _applies(row: Row, base: dict) -> bool:
    models = base.get("models") or {}
    return all(models.get(kind) for kind in row.needs)


def limit_at_start(base: dict, overrides: list[str], limit: str) -> float:
    """The stability limit ``limit`` [s] of the engine at t = 0 (its safety factor applied), from a
    Simulation built for the case (no step taken)."""
    import tempfile

    from porescale.config import load_config
    from porescale.engine import Simulation

    resolved = load_config(raw=base, overrides=overrides)
    with tempfile.TemporaryDirectory() as tmp:
        sim = Simulation(resolved, out_dir=tmp)
        try:
            sim.update_pairs()
            sim.choose_dt()
            limits = dict(sim.dt_limits)
        finally:
            sim.close()
    if limit not in limits:
        raise ConfigError([f"dt.limit: {limit!r} is not a limit of this case at t = 0; its limits: "
                           f"{', '.join(sorted(limits)) or 'none'}"])
    return float(limits[limit])


def build_specs(suite: Suite, quick: bool = False, only: list[str] | None = None):
    """(case, row name, RunSpec or None when the row does not apply) for every run of the suite."""
    from porescale.compare.matrix import RunSpec
    from porescale.config import load_raw

    out = []
    for case in suite.cases:
        if only and case.name not in only:
            continue
        if quick and not only and not case.quick:
            continue
        base = load_raw(case.config)
        rows = [REFERENCE_ROW] if quick else case.rows
        for rname in rows:
            row = suite.rows[rname]
            if not _applies(row, base):
                out.append((case, rname, None))
                continue
            overrides = suite.reference_set + case.overrides + row.overrides
            if case.dt is not None:
                dt = case.dt["factor"] * limit_at_start(base, overrides + ["time.dt=null"], case.dt["limit"])
                overrides = overrides + [f"time.dt={dt!r}", "time.allow_unstable_dt=true"]
            out.append((case, rname, RunSpec(f"{case.name}__{rname}", {"case": case.name, "row": rname}, None, "",
                                             overrides, base=base)))
    return out


def run_measures(run_dir: Path, row: dict) -> dict:
    """The stability measures of one run from its run.h5 (NaN where the run has no such quantity)."""
    import numpy as np

    from porescale.io import open_run

    m = {"spurious": math.nan, "spurious_name": "", "density_error": math.nan, "mixing": math.nan,
         "fluid_change": math.nan, "energy_end_over_max": math.nan, "ppe_max": math.nan}
    try:
        with open_run(Path(run_dir) / "run.h5") as run:
            d = {k: np.asarray(v, dtype=float) for k, v in run.diagnostics.items()}
            counts, energy = [], []
            for s in run.snapshots:
                fluid = (s.phase != 2) & (s.fields["ghost_of"] < 0) if "ghost_of" in s.fields else s.phase != 2
                counts.append(int(np.count_nonzero(fluid)))
                v = s.velocity[fluid]
                energy.append(0.5 * float(np.mean(np.sum(v * v, axis=1))) if v.size else 0.0)
            if len(counts) >= 2:
                m["fluid_change"] = (counts[-1] - counts[0]) / max(counts[0], 1)
            if energy and max(energy) > 0 and all(math.isfinite(e) for e in energy):
                m["energy_end_over_max"] = energy[-1] / max(energy)
    except Exception:
        return m

    def finite_max(name, late: bool = False):
        v = d.get(name)
        if v is None or v.size == 0:
            return math.nan
        if late:  # the second half of the run: past the start-up transient
            v = v[v.size // 2:]
        v = v[np.isfinite(v)]
        return float(v.max()) if v.size else math.nan

    for name in ("capillary_number", "max_speed_ratio", "max_speed"):
        if name in d:
            m["spurious"], m["spurious_name"] = finite_max(name, late=True), name
            break
    m["density_error"] = finite_max("density_error_max")
    m["mixing"] = finite_max("mixing_index")
    m["ppe_max"] = finite_max("ppe_iterations")
    return m


def verdict(case: Case, rname: str, row: dict | None) -> tuple[str, str]:
    """("n/a" | "failed" | "unbounded" | "ok", a short text) for one cell of the map."""
    if row is None:
        return "n/a", "n/a"
    if row["status"] != "ok":
        return "failed", row["failure"]
    if case.reference is not None:
        v = row["errors"].get(case.reference["metric"])
        if v is None or not math.isfinite(v):
            return "unbounded", f"{case.reference['metric']} not reported"
        if v > case.reference["bound"]:
            return "unbounded", f"{case.reference['metric']} = {v:.3g} > {case.reference['bound']:g}"
        return "ok", f"{case.reference['metric']} = {v:.3g}"
    return "ok", "survived"


def quick_validation_cases(path: Path = SUITE) -> list:
    """The quick cases of the suite as ``porescale validate`` cases (``stability_<name>``), run with the
    reference row: a case passes when the run survives and, with a ``reference``, meets its bound."""
    from porescale.validate import Case as ValidationCase

    suite = load_suite(path)
    out = []
    for c in suite.cases:
        if not c.quick or c.dt is not None or c.expect_failure:
            continue
        bounds = {c.reference["metric"]: float(c.reference["bound"])} if c.reference else {}
        out.append(ValidationCase(f"stability_{c.name}", f"Stability: {c.title}", c.config,
                                  suite.reference_set + c.overrides, bounds))
    return out


# ---------------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------------
def _fmt(v, spec: str = ".3g") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


_SPURIOUS_UNIT = {"capillary_number": " (Ca)", "max_speed_ratio": " (/sqrt(gH))", "max_speed": " m/s"}
_COLOURS = {"ok": "#4caf50", "unbounded": "#ffc107", "failed": "#e53935", "n/a": "#e0e0e0"}


def stability_map(results, path: Path) -> Path:
    """Cases as columns, rows as lines; green survived (within the bound), amber survived out of the
    bound, red failed, grey not applicable; a failed cell carries its step."""
    import numpy as np

    from porescale.plotting import new_figure, save

    cases = list(dict.fromkeys(c.name for c, _, _, _ in results))
    rows = list(dict.fromkeys(r for _, r, _, _ in results))
    fig, axes = new_figure(width=max(6.0, 0.32 * len(cases) + 2.0), height=max(2.5, 0.35 * len(rows) + 1.6))
    ax = axes[0, 0]
    from matplotlib.colors import to_rgb

    img = np.ones((len(rows), len(cases), 3))
    for case, rname, row, _ in results:
        i, j = rows.index(rname), cases.index(case.name)
        state, _ = verdict(case, rname, row)
        img[i, j] = to_rgb(_COLOURS[state])
        if state == "failed" and row is not None and row.get("steps"):
            ax.text(j, i, str(row["steps"]), ha="center", va="center", fontsize=5, rotation=90)
    ax.imshow(img, aspect="auto", interpolation="nearest")
    ax.set_xticks(range(len(cases)), cases, rotation=90, fontsize=6)
    ax.set_yticks(range(len(rows)), rows, fontsize=7)
    ax.set_xticks(np.arange(-0.5, len(cases)), minor=True)
    ax.set_yticks(np.arange(-0.5, len(rows)), minor=True)
    ax.grid(which="minor", color="white", linewidth=1.0)
    ax.grid(which="major", visible=False)
    ax.tick_params(which="minor", length=0)
    ax.set_title("stability map: green survived within bound, amber out of bound, red failed (at step), grey n/a, white not run",
                 fontsize=7)
    return save(fig, path)


def write_report(doc: Path, command: str, suite: Suite, results, elapsed_s: float,
                 fragments_dir: Path | None = FRAGMENTS) -> tuple[Path, int]:
    """Write the stability page; returns (path, number of reference-row runs that failed or missed
    their bound)."""
    from porescale import __version__
    from porescale.io import git_revision

    doc = Path(doc)
    fig = stability_map(results, doc.parent / "stability" / "generated" / "stability_map.png")
    n_runs = sum(1 for r in results if r[2] is not None)
    run_wall = sum(r[2]["wall_time_s"] for r in results if r[2] is not None and math.isfinite(r[2]["wall_time_s"]))
    lines = ["# Stability", "",
             f"Generated by `{command}` on {datetime.date.today().isoformat()} "
             f"({('git ' + (git_revision(REPO) or 'unknown')) if REPO is not None else 'porescale ' + __version__}, "
             f"{platform.node()}, one Dask worker per core, NUMBA_NUM_THREADS=1): {n_runs} runs in "
             f"{elapsed_s:.0f} s wall time for this call (runs resumed from an earlier call count as 0); the runs' own "
             f"wall times, each on one core, sum to {run_wall:.0f} s.",
             f"Cases and rows: `{_display(suite.path)}`; the mechanisms and bounds of the known instabilities are "
             "the hand-written notes below the tables (`docs/stability/*.md`).", "",
             "Columns: the largest spurious speed over the second half of the run, past the start-up (capillary number mu |v|max / sigma where the "
             "scene reports it, else |v|max / sqrt(g H) or |v|max in m/s), the largest number-density error "
             "(density-invariant schemes), the largest phase-mixing index, the change of the real fluid count "
             "from the first to the last snapshot, the kinetic energy per unit mass (1/2 mean |v|^2 of the real fluid) "
             "at the last snapshot over its largest value over the snapshots (1: largest at the end), the "
             "mean / largest PPE iterations a solve, the case's reference error, and the wall time of the run.",
             "", f"![stability map]({fig.relative_to(doc.parent).as_posix()})", ""]
    rows_doc = ", ".join(f"`{r.name}`: {r.title}" for r in suite.rows.values())
    lines += [f"Rows: {rows_doc}.", ""]
    n_bad = 0
    by_case: dict[str, list] = {}
    for item in results:
        by_case.setdefault(item[0].name, []).append(item)
    for name, items in by_case.items():
        case = items[0][0]
        ref = (f"; reference: {case.reference['metric']} <= {case.reference['bound']:g}"
               if case.reference else "")
        known = f" Known failure of the reference set: {case.expect_failure}" if case.expect_failure else ""
        dt = (f"; fixed dt = {case.dt['factor']:g} x the {case.dt['limit']} limit at t = 0" if case.dt else "")
        sets = " ".join(f"--set {s!r}" for s in case.overrides)
        lines += [f"### {name}", "", f"{case.title} (`{_display(case.config)}` {sets}{dt}{ref}).{known}", "",
                  "| row | result | spurious | density err | mixing | fluid count | KE end/max | PPE its | "
                  "reference error | wall (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
        for _, rname, row, meas in items:
            state, text = verdict(case, rname, row)
            if row is None:
                lines.append(f"| {rname} | n/a (needs {', '.join(suite.rows[rname].needs)}) |" + " |" * 8)
                continue
            if rname == REFERENCE_ROW and state in ("failed", "unbounded") and not case.expect_failure:
                n_bad += 1
            res = {"ok": "survived", "unbounded": "**out of bound**", "failed": "**failed**"}[state]
            if state == "failed":
                res += ": " + text.replace("|", "/")[:240]
            refv = row["errors"].get(case.reference["metric"]) if case.reference else None
            lines.append(
                f"| {rname} | {res} | {_fmt(meas['spurious'])}{_SPURIOUS_UNIT.get(meas['spurious_name'], '')} | "
                f"{_fmt(meas['density_error'])} | "
                f"{_fmt(meas['mixing'])} | {_fmt(meas['fluid_change'], '+.2%')} | "
                f"{_fmt(meas['energy_end_over_max'])} | {_fmt(row['ppe_iterations_mean'], '.1f')} / "
                f"{_fmt(meas['ppe_max'], '.0f')} | {_fmt(refv)} | {_fmt(row['wall_time_s'], '.0f')} |")
        lines.append("")
    for frag in sorted(Path(fragments_dir).glob("*.md")) if fragments_dir is not None and \
            Path(fragments_dir).is_dir() else []:
        lines += [f"<!-- included verbatim from docs/stability/{frag.name} -->", "", frag.read_text().rstrip(), ""]
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text("\n".join(lines) + "\n")
    return doc, n_bad


def _display(p: Path) -> str:
    from porescale.config import display_path

    return display_path(p)


# ---------------------------------------------------------------------------------------------
# the command
# ---------------------------------------------------------------------------------------------
def add_parser(sub) -> None:
    s = sub.add_parser("stability", help="run the stability suite over its model matrix -> docs/stability.md")
    s.add_argument("--quick", action="store_true", help="the quick cases, reference row only (< 5 min on 2 cores)")
    s.add_argument("--case", action="append", default=[], metavar="NAME", help="only these cases (repeatable)")
    s.add_argument("--suite", default=str(SUITE), help="suite file (default: configs/stability/suite.yaml)")
    s.add_argument("--doc", default=None, help="page to write (default: docs/stability.md for the whole suite, "
                                               "OUT/stability.md for a part of it)")
    s.add_argument("--out", default=None, help="run folders (default: out/stability or out/stability-quick)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler")
    s.add_argument("--workers", type=int, default=None, help="workers of the local cluster (default: cores)")
    s.add_argument("--resume", action="store_true", help="keep the finished runs of an earlier call")
    s.set_defaults(func=cmd_stability, threads=None)


def cmd_stability(args) -> int:
    import shutil

    from porescale.compare.command import workers_for
    from porescale.compare.execute import collect_row, run_matrix
    from porescale.compare.matrix import Matrix
    from porescale.preflight import check_output_dir, check_output_file

    if args.workers is not None and args.workers < 1:
        raise ConfigError([f"--workers {args.workers}: must be at least 1"])
    suite = load_suite(Path(args.suite))
    names = {c.name for c in suite.cases}
    unknown = [n for n in args.case if n not in names]
    if unknown:
        raise ConfigError([f"--case {n}: no such case; cases: {', '.join(sorted(names))}" for n in unknown])
    out = Path(args.out or Path("out") / ("stability-quick" if args.quick else "stability"))
    check_output_dir(out, "--out" if args.out else "the run folder (default out/stability[-quick]; set --out)")
    partial = bool(args.case) or args.quick or Path(args.suite).resolve() != SUITE.resolve()
    doc_path = Path(args.doc) if args.doc else (out / "stability.md" if partial else DOC)
    check_output_file(doc_path, "--doc")
    items = build_specs(suite, quick=args.quick, only=args.case or None)
    specs = [s for _, _, s in items if s is not None]
    print(f"porescale stability{' --quick' if args.quick else ''}: {len(specs)} runs -> {out}")
    if not args.resume:
        for s in specs:
            shutil.rmtree(out / "runs" / s.run_id, ignore_errors=True)
    matrix = Matrix(Path(args.suite), "stability", {}, [], {}, None, None, specs)
    t0 = time.perf_counter()
    run_matrix(matrix, out, scheduler=args.scheduler, n_workers=workers_for(args), stream=sys.stdout)
    elapsed = time.perf_counter() - t0
    results = []
    for case, rname, spec in items:
        if spec is None:
            results.append((case, rname, None, None))
            continue
        d = out.resolve() / "runs" / spec.run_id
        row = collect_row(d)
        results.append((case, rname, row, run_measures(d, row)))
    command = "porescale stability" + (" --quick" if args.quick else "") + "".join(f" --case {n}" for n in args.case)
    doc, n_bad = write_report(doc_path, command, suite, results, elapsed)
    ref = [(c, row) for c, r, row, _ in results if r == REFERENCE_ROW and row is not None]
    known = sum(1 for c, row in ref if c.expect_failure and verdict(c, REFERENCE_ROW, row)[0] != "ok")
    print(f"wrote {doc}: {len(ref) - n_bad - known} of {len(ref)} reference-row runs survived within their bounds, "
          f"{known} known failures (expect_failure)")
    if n_bad:
        print(f"error: {n_bad} reference-row runs failed or missed their bound (see {doc})", file=sys.stderr)
    return 1 if n_bad else 0
