"""The results of a matrix: ``results.csv``, ``results.md`` (Markdown table) and ``work_precision.png``.

The plot is error against wall time on log-log axes, one panel per error metric, one line per
variant through its resolutions (each point labelled with its resolution value).  Failed runs
have no error to plot: they are named under the plot and in the legend, never silently dropped.
Point labels are placed apart (``porescale.plotting.annotate_points``); the axes carry units
(``porescale.plotting.unit_of``).  ``results.csv`` has the run's wall time (its own time loop) and,
apart from it, ``compile_time_s``: the compile warm-up on its worker (``porescale.compare.execute``).

Redraw the plot of an earlier comparison from its CSV, without running anything::

    python -m porescale.compare.report out/compare/NAME/results.csv    # -> work_precision.png next to it
    python -m porescale.compare.report docs/compare/NAME.csv           # -> docs/compare/NAME.png

(the matrix ``configs/compare/NAME.yaml`` gives the title, metrics and resolution axis when it
exists, or ``--matrix``).
"""

from __future__ import annotations

import csv
import math
import platform
from pathlib import Path

from porescale.compare.matrix import Matrix, RunSpec

Rows = list[tuple[RunSpec, dict]]


def metric_names(matrix: Matrix, rows: Rows) -> list[str]:
    """The matrix's ``metrics``, else every reference error with "error" in its name."""
    if matrix.metrics:
        return list(matrix.metrics)
    names: list[str] = []
    for _, row in rows:
        for k in row["errors"]:
            if "error" in k and k not in names:
                names.append(k)
    return names


def _fmt(v, spec: str = ".3g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def write_csv(matrix: Matrix, rows: Rows, path: Path) -> Path:
    metrics = metric_names(matrix, rows)
    extra = sorted({k for _, r in rows for k in r["errors"]} - set(metrics))
    axes = list(dict.fromkeys([p for s, _ in rows for p in s.variant]))
    cols = (["run_id", "variant"] + axes + ["resolution", "status", "stable", "failure", "wall_time_s", "steps",
            "particles", "ppe_iterations_mean", "attempts", "resumed", "compile_time_s"] + metrics + extra)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for spec, r in rows:
            line = [spec.run_id, spec.variant_label] + [spec.variant.get(a, "") for a in axes]
            line += [spec.resolution_label, r["status"], r["stable"], r["failure"], r["wall_time_s"], r["steps"],
                     r["particles"], r["ppe_iterations_mean"], r["attempts"], bool(r.get("resumed", False)),
                     r.get("compile_time_s", math.nan)]
            line += [r["errors"].get(m, "") for m in metrics + extra]
            w.writerow(line)
    return path


def markdown_table(matrix: Matrix, rows: Rows) -> str:
    metrics = metric_names(matrix, rows)
    res_name = matrix.resolution.split(".")[-1] if matrix.resolution else "resolution"
    head = ["variant", res_name, "particles", "steps", "wall time (s)", "compile warm-up (s)", "mean PPE iterations",
            *metrics, "status"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for spec, r in rows:
        status = "ok" if r["status"] == "ok" and r["stable"] else ("unstable" if r["status"] == "ok" else
                                                                   f"**failed**: {r['failure']}")
        status = status.replace("|", "/").replace("\n", " ")
        cells = [spec.variant_label, spec.resolution_label, str(r["particles"] or "-"), str(r["steps"] or "-"),
                 _fmt(r["wall_time_s"], ".2f"), _fmt(r.get("compile_time_s"), ".2f"),
                 _fmt(r["ppe_iterations_mean"], ".1f"),
                 *[_fmt(r["errors"].get(m)) for m in metrics], status]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def write_markdown(matrix: Matrix, rows: Rows, path: Path, command: str, figure: str | None) -> Path:
    n_fail = sum(r["status"] != "ok" for _, r in rows)
    lines = [f"# {matrix.title}", "", f"Command: `{command}`", "",
             f"{len(rows)} runs ({n_fail} failed) on {platform.node() or 'this machine'} "
             f"({platform.processor() or platform.machine()}); wall time is each run's own time loop, one "
             f"Dask worker per core with NUMBA_NUM_THREADS=1, after a compile warm-up on its worker (its wall "
             f"time, numba compilation + set-up + 2 steps, is the warm-up column; 0 where the worker had compiled "
             f"for the same models already). Errors are the scene's reference errors "
             f"(dimensionless unless the name ends in a unit, e.g. `_deg`).", "", markdown_table(matrix, rows), ""]
    if figure:
        lines += [f"![error against wall time]({figure})", ""]
    path.write_text("\n".join(lines))
    return path


def plot(matrix: Matrix, rows: Rows, path: Path) -> Path | None:
    """Work-precision plot; None when no metric exists (every run failed)."""
    from porescale.plotting import annotate_points, axis_label, label_axis, new_figure, plot_series, save, unit_of

    metrics = metric_names(matrix, rows)
    if not metrics:
        return None
    variants = list(dict.fromkeys(spec.variant_label for spec, _ in rows))
    fig, axs = new_figure(1, len(metrics), width=5.8 * len(metrics), height=4.8)
    markers = "osD^v<>pPX*h"
    failed_notes = []
    for spec, r in rows:
        if r["status"] != "ok":
            failed_notes.append(f"{spec.variant_label} @ {spec.resolution_label}: {r['failure'][:90]}")
    point_labels = []
    for ax, m in zip(axs[0], metrics):
        labels = []  # (x, y, text, colour), placed once every line is drawn
        for i, v in enumerate(variants):
            pts = [(spec, r) for spec, r in rows if spec.variant_label == v]
            ok = [(s, r) for s, r in pts if r["status"] == "ok" and math.isfinite(r["errors"].get(m, math.nan))
                  and r["errors"][m] > 0 and r["wall_time_s"] > 0]
            ok.sort(key=lambda sr: (sr[0].resolution is None, sr[0].resolution
                                    if isinstance(sr[0].resolution, (int, float)) else 0))
            n_failed = len(pts) - len(ok)
            label = v + (f" ({n_failed} failed)" if n_failed else "")
            xs = [r["wall_time_s"] for _, r in ok]
            ys = [r["errors"][m] for _, r in ok]
            line = plot_series(ax, xs, ys, log_y=True, marker=markers[i % len(markers)], label=label)
            if not ok:
                line.set_label(label + " - no point")
            labels += [(x, y, s.resolution_label, line.get_color()) for (s, _), x, y in zip(ok, xs, ys)]
        ax.set_xscale("log")
        ax.set_yscale("log")
        label_axis(ax, x=("wall time per run", "s"), y=axis_label(m, unit_of(m)))
        ax.set_title(m, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=7)
        point_labels.append((ax, labels))
    res = matrix.resolution.split(".")[-1] if matrix.resolution else ""
    fig.suptitle(f"{matrix.title}" + (f"  (point labels: {res})" if res else ""), fontsize=11)
    if failed_notes:
        fig.text(0.01, 0.01, "failed: " + "; ".join(failed_notes[:4]) + (" ..." if len(failed_notes) > 4 else ""),
                 fontsize=6, wrap=True)
        fig.get_layout_engine().set(rect=(0, 0.05, 1, 1))
    for ax, labels in point_labels:  # once the layout is final: labels placed apart from each other
        for colour in dict.fromkeys(c for *_, c in labels):
            mine = [lab for lab in labels if lab[3] == colour]
            annotate_points(ax, [lab[0] for lab in mine], [lab[1] for lab in mine], [lab[2] for lab in mine],
                            color=colour)
    return save(fig, path)


# ---------------------------------------------------------------------------------------------
# redraw from an existing results.csv (python -m porescale.compare.report RESULTS.csv)
# ---------------------------------------------------------------------------------------------
_FIXED = ("run_id", "variant", "resolution", "status", "stable", "failure", "wall_time_s", "steps", "particles",
          "ppe_iterations_mean", "attempts", "resumed", "compile_time_s")


def _num(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _int(text: str | None) -> int:
    v = _num(text)
    return int(v) if math.isfinite(v) else 0


def read_csv(path: Path, matrix: Matrix | None = None) -> tuple[Matrix, Rows]:
    """(matrix, rows) of a ``results.csv``; without ``matrix`` a stand-in with the CSV's runs (its
    title from the ``.md`` next to the CSV, its metrics every column with "error" in its name)."""
    from porescale.compare.matrix import Matrix, RunSpec
    from porescale.errors import ConfigError

    path = Path(path)
    try:
        with open(path, newline="") as fh:
            records = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ConfigError([f"{path}: cannot be read as a results CSV ({exc})"]) from None
    if not records or not {"run_id", "variant", "status", "wall_time_s"} <= set(records[0]):
        raise ConfigError([f"{path}: not a results.csv of porescale compare (needs run_id, variant, status, "
                           f"wall_time_s columns and at least one row)"])
    columns = list(records[0])
    axis_cols = columns[columns.index("variant") + 1:columns.index("resolution")] if "resolution" in columns else []
    error_cols = [c for c in columns if c not in _FIXED and c not in axis_cols]
    specs = {s.run_id: s for s in matrix.runs} if matrix is not None else {}
    rows: Rows = []
    for rec in records:
        spec = specs.get(rec["run_id"])
        if spec is None:
            res_label = rec.get("resolution", "")
            res = _num(res_label)
            spec = RunSpec(rec["run_id"], {a: rec[a] for a in axis_cols if rec.get(a, "") != ""},
                           res if math.isfinite(res) else (res_label or None), res_label, [])
        errors = {c: _num(rec[c]) for c in error_cols if rec.get(c, "") != ""}
        rows.append((spec, {"status": rec["status"], "stable": rec.get("stable") == "True",
                            "failure": rec.get("failure", ""), "wall_time_s": _num(rec["wall_time_s"]),
                            "steps": _int(rec.get("steps")), "particles": _int(rec.get("particles")),
                            "ppe_iterations_mean": _num(rec.get("ppe_iterations_mean")),
                            "compile_time_s": _num(rec.get("compile_time_s")), "errors": errors,
                            "attempts": _int(rec.get("attempts")), "resumed": rec.get("resumed") == "True"}))
    if matrix is None:
        title = path.stem
        md = path.with_suffix(".md")
        if md.is_file():
            first = md.read_text().splitlines()[:1]
            if first and first[0].startswith("# "):
                title = first[0][2:].strip()
        resolution = "resolution"
        if md.is_file():  # the table's second column names the resolution axis
            for line in md.read_text().splitlines():
                if line.startswith("| variant |"):
                    resolution = line.split("|")[2].strip()
                    break
        metrics = [c for c in error_cols if "error" in c]
        matrix = Matrix(path, title, {}, [], {}, resolution, metrics or None, [s for s, _ in rows])
    return matrix, rows


def main(argv: list[str] | None = None) -> int:
    """``python -m porescale.compare.report RESULTS.csv [--matrix M.yaml] [--out PNG]``: redraw the
    work-precision plot of an earlier ``porescale compare`` from its ``results.csv``."""
    import argparse
    import sys

    from porescale.errors import PorescaleError

    ap = argparse.ArgumentParser(prog="python -m porescale.compare.report",
                                 description="redraw the work-precision plot of a porescale compare from its "
                                             "results.csv (no run is repeated)")
    ap.add_argument("results", help="results.csv of porescale compare (or a copy, e.g. docs/compare/NAME.csv)")
    ap.add_argument("--matrix", default=None,
                    help="the matrix YAML (title, metrics, resolution axis); default: configs/compare/<csv name>.yaml "
                         "when it exists, else inferred from the CSV and the .md next to it")
    ap.add_argument("--out", default=None,
                    help="PNG to write (default: work_precision.png next to results.csv, or <csv name>.png)")
    args = ap.parse_args(argv)
    try:
        from porescale.compare.matrix import load_matrix

        results = Path(args.results)
        if not results.is_file():
            print(f"error: {results}: no such file (a results.csv of porescale compare)", file=sys.stderr)
            return 2
        mpath = Path(args.matrix) if args.matrix else \
            Path(__file__).resolve().parents[2] / "configs" / "compare" / f"{results.stem}.yaml"
        matrix = load_matrix(mpath) if (args.matrix or mpath.is_file()) else None
        matrix, rows = read_csv(results, matrix)
        out = Path(args.out) if args.out else results.with_name(
            "work_precision.png" if results.name == "results.csv" else f"{results.stem}.png")
        fig = plot(matrix, rows, out)
    except PorescaleError as exc:
        for line in getattr(exc, "lines", None) or [str(exc)]:
            print(f"error: {line}", file=sys.stderr)
        return 2
    if fig is None:
        print(f"error: {results}: no run has an error to plot", file=sys.stderr)
        return 2
    print(f"wrote {fig}")
    return 0


def write_reports(matrix: Matrix, rows: Rows, out_dir: Path, command: str) -> dict[str, Path]:
    out_dir = Path(out_dir)
    out = {"csv": write_csv(matrix, rows, out_dir / "results.csv")}
    fig = plot(matrix, rows, out_dir / "work_precision.png")
    if fig is not None:
        out["png"] = fig
    out["md"] = write_markdown(matrix, rows, out_dir / "results.md", command, fig.name if fig else None)
    return out


if __name__ == "__main__":
    raise SystemExit(main())
