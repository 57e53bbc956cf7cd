"""The results of a matrix: ``results.csv``, ``results.md`` (Markdown table) and ``work_precision.png``.

The plot is error against wall time on log-log axes, one panel per error metric, one line per
variant through its resolutions (each point labelled with its resolution value).  Failed runs
have no error to plot: they are named under the plot and in the legend, never silently dropped.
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
            "particles", "ppe_iterations_mean", "attempts", "resumed"] + metrics + extra)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for spec, r in rows:
            line = [spec.run_id, spec.variant_label] + [spec.variant.get(a, "") for a in axes]
            line += [spec.resolution_label, r["status"], r["stable"], r["failure"], r["wall_time_s"], r["steps"],
                     r["particles"], r["ppe_iterations_mean"], r["attempts"], bool(r.get("resumed", False))]
            line += [r["errors"].get(m, "") for m in metrics + extra]
            w.writerow(line)
    return path


def markdown_table(matrix: Matrix, rows: Rows) -> str:
    metrics = metric_names(matrix, rows)
    res_name = matrix.resolution.split(".")[-1] if matrix.resolution else "resolution"
    head = ["variant", res_name, "particles", "steps", "wall time (s)", "mean PPE iterations", *metrics, "status"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for spec, r in rows:
        status = "ok" if r["status"] == "ok" and r["stable"] else ("unstable" if r["status"] == "ok" else
                                                                   f"**failed**: {r['failure']}")
        status = status.replace("|", "/").replace("\n", " ")
        cells = [spec.variant_label, spec.resolution_label, str(r["particles"] or "-"), str(r["steps"] or "-"),
                 _fmt(r["wall_time_s"], ".2f"), _fmt(r["ppe_iterations_mean"], ".1f"),
                 *[_fmt(r["errors"].get(m)) for m in metrics], status]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def write_markdown(matrix: Matrix, rows: Rows, path: Path, command: str, figure: str | None) -> Path:
    n_fail = sum(r["status"] != "ok" for _, r in rows)
    lines = [f"# {matrix.title}", "", f"Command: `{command}`", "",
             f"{len(rows)} runs ({n_fail} failed) on {platform.node() or 'this machine'} "
             f"({platform.processor() or platform.machine()}); wall time is each run's own time loop, one "
             f"Dask worker per core with NUMBA_NUM_THREADS=1. Errors are the scene's reference errors "
             f"(relative, dimensionless).", "", markdown_table(matrix, rows), ""]
    if figure:
        lines += [f"![error against wall time]({figure})", ""]
    path.write_text("\n".join(lines))
    return path


def plot(matrix: Matrix, rows: Rows, path: Path) -> Path | None:
    """Work-precision plot; None when no metric exists (every run failed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = metric_names(matrix, rows)
    if not metrics:
        return None
    variants = list(dict.fromkeys(spec.variant_label for spec, _ in rows))
    fig, axs = plt.subplots(1, len(metrics), figsize=(5.6 * len(metrics), 4.6), squeeze=False)
    markers = "osD^v<>pPX*h"
    failed_notes = []
    for spec, r in rows:
        if r["status"] != "ok":
            failed_notes.append(f"{spec.variant_label} @ {spec.resolution_label}: {r['failure'][:90]}")
    for ax, m in zip(axs[0], metrics):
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
            line, = ax.plot(xs, ys, marker=markers[i % len(markers)], label=label)
            if not ok:
                line.set_label(label + " - no point")
            for (s, _), x, y in zip(ok, xs, ys):
                ax.annotate(s.resolution_label, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7,
                            color=line.get_color())
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per run [s]")
        ax.set_ylabel(f"{m} [-]")
        ax.set_title(m, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    res = matrix.resolution.split(".")[-1] if matrix.resolution else ""
    fig.suptitle(f"{matrix.title}" + (f"  (point labels: {res})" if res else ""), fontsize=11)
    if failed_notes:
        fig.text(0.01, 0.01, "failed: " + "; ".join(failed_notes[:4]) + (" ..." if len(failed_notes) > 4 else ""),
                 fontsize=6, wrap=True)
    fig.tight_layout(rect=(0, 0.05 if failed_notes else 0, 1, 0.95))
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def write_reports(matrix: Matrix, rows: Rows, out_dir: Path, command: str) -> dict[str, Path]:
    out_dir = Path(out_dir)
    out = {"csv": write_csv(matrix, rows, out_dir / "results.csv")}
    fig = plot(matrix, rows, out_dir / "work_precision.png")
    if fig is not None:
        out["png"] = fig
    out["md"] = write_markdown(matrix, rows, out_dir / "results.md", command, fig.name if fig else None)
    return out
