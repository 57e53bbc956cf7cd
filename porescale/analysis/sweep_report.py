"""Report of a pressure sweep of dynamic drainage runs (Kunz et al. 2015, Figs. 8, 9, 12, 13): the
runs of configs/kunz2015/dynamic_drainage.yaml at several scene.params.dp, side by side.

    python -m porescale.analysis.sweep_report RUN_DIR [RUN_DIR ...] --out PREFIX
                                             [--quasistatic QS_RUN_DIR] [--final DIR1,DIR2] [--window 21]

reads RUN_DIR/run.h5 (+ summary.json) of every run (a run that is still going or was interrupted
is read as far as it got) and writes

* PREFIX.png (Fig. 9, 13): against t [ms] S_w, p_c at the interfaces of the continuous phases,
  A_wn, A_ws, F and the inflow velocity, one line per run labelled by its dp, a marker at each
  run's end (the legend says how it ended); p_c - S_w (Fig. 13a) and a_wn - S_w (Fig. 13b), with
  the relaxed states of the quasistatic run QS_RUN_DIR (--quasistatic) as black markers.  The
  p_c diagnostic is noisy: its curves are the running median over --window diagnostics rows.
* PREFIX_final.png (Fig. 8, 12): the last snapshot of every run (--final: of these runs, comma
  separated), one row each: the phases in the micro-model (as porescale.analysis.phase_snapshots
  draws them) and the physical pressure of the fluid particles [kPa].
* PREFIX.json and PREFIX.md: one row per run, by dp: how it ended, t_end, steps, wall time, S_w,
  A_wn and a_wn at the end, the median p_c at the interfaces over the second half of the run, the
  invaded throats (porescale.analysis.throat_occupancy; pillar micro-models only) and the volume
  balance error at the end; then the checks of the sweep: over the breakthrough runs, that S_w at
  breakthrough decreases and A_wn at breakthrough increases as dp increases; the highest dp with
  a stopped front against the lowest dp with breakthrough.  The .md is a table to paste into the
  docs followed by the checks as bullets; the table and the checks are also printed.  With
  --quasistatic, the stage check of Sect. 4.2.3 follows: each relaxed state's p_c against the
  Eq. 29-30 entry pressures of the throats being invaded at that stage (invaded since the last
  state, or holding a meniscus), from the throat fractions the controller recorded
  (:func:`quasistatic_stage_check`).

How a run ended is read from its summary.json (controllers.breakthrough_stop: breakthrough or
stopped_front) when that summary is of the run's last diagnostics row; a run without a summary,
or with an older one (a run resumed since), is "not finished" (running/interrupted at its last
t).  dp is the config's scene.params.dp (else p_in - p_out of the first row).  The volume balance
error is the diagnostic volume_balance_error where the run has it, else |net volume in at the
inlet - net volume out at the outlet| / pore area from the open-plane volume diagnostics (the
scene's reference error, at every row); the table gives it at the end, its largest value, and the
mean of the signed balance over the second half of the run (the open planes insert and remove
whole particles at different moments, so the running balance jitters by a fraction of a particle
layer, width x dx, while a volume gain or loss shows as a drift of its mean).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from porescale.analysis.drainage import relaxed_states_from_diagnostics
from porescale.analysis.drainage_report import load

END_MARKERS = {"breakthrough": "*", "stopped front": "s", "not finished": "o"}
#: the table: (JSON key, Markdown header with the unit)
TABLE = (("dp_kPa", "dp [kPa]"), ("end", "end"), ("t_end_ms", "t_end [ms]"), ("steps", "steps"),
         ("wall_time_s", "wall time [s]"), ("S_w_end", "S_w end [-]"), ("A_wn_end_mm2", "A_wn end [mm^2]"),
         ("a_wn_end_per_m", "a_wn end [1/m]"), ("p_c_median_second_half_Pa", "median p_c, 2nd half [Pa]"),
         ("invaded_throats", "invaded throats"), ("volume_balance_error_end", "volume balance error end [-]"),
         ("volume_balance_max_abs", "largest volume balance error [-]"),
         ("volume_balance_mean_second_half", "mean signed volume balance, 2nd half [-]"))


@dataclass
class SweepRun:
    """One run of the sweep: its table row (JSON-ready), the report columns of
    ``drainage_report.load`` and the inflow velocity [m/s] for the figures."""

    path: Path
    row: dict
    cols: dict = field(repr=False)
    inflow: np.ndarray | None = field(repr=False, default=None)

    @property
    def dp(self) -> float:
        return self.row["dp_kPa"]

    @property
    def label(self) -> str:
        return f"dp = {fmt(self.dp)} kPa: {self.row['end_words']}"


# ---------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------
def fmt(v, digits: int = 4) -> str:
    """A number with ``digits`` significant digits (integers as they are); "n/a" for None / nan."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return f"{float(v):.{digits}g}"


def run_folder(value) -> Path:
    """The run folder of ``value`` (a folder or its run.h5); exit with one line when it has no run.h5."""
    p = Path(value)
    if p.suffix == ".h5" and p.is_file():
        return p.parent
    if not (p / "run.h5").is_file():
        raise SystemExit(f"error: sweep report: {value} has no run.h5")
    return p


def running_median(y, window: int) -> np.ndarray:
    """The centred running median of ``y`` over ``window`` samples (fewer at the ends); zeros (no
    interface to average over) and non-finite values are left out, nan where a window has none."""
    y = np.asarray(y, dtype=float)
    y = np.where(np.isfinite(y) & (y != 0.0), y, np.nan)
    w = max(1, int(window))
    if len(y) == 0 or w == 1:
        return y
    lo = w // 2
    padded = np.concatenate([np.full(lo, np.nan), y, np.full(w - 1 - lo, np.nan)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-nan window: nan
        return np.nanmedian(np.lib.stride_tricks.sliding_window_view(padded, w), axis=1)


def summary_is_current(summary: dict, t_last: float) -> bool:
    """True when ``summary`` was written at (or after) the last diagnostics row at ``t_last`` [s]
    (a resumed run keeps the summary of its earlier session until it ends)."""
    t = summary.get("time") if summary else None
    return isinstance(t, (int, float)) and t >= t_last - 1e-9 * max(abs(t_last), 1e-300)


def end_state(summary: dict, current: bool, t_end: float) -> tuple[str, str]:
    """(how it ended: "breakthrough", "stopped front" or "not finished"; the words for the legend)
    of a run whose last diagnostics row is at ``t_end`` [s]."""
    at = f"at t = {fmt(t_end * 1e3)} ms"
    stop = (summary.get("controllers", {}) or {}).get("breakthrough_stop", {}) if current else {}
    if stop.get("breakthrough"):
        return "breakthrough", f"breakthrough {at}"
    if stop.get("stopped_front"):
        return "stopped front", f"stopped front {at}"
    if current and summary.get("status") not in (None, "interrupted"):
        return "not finished", f"ended ({summary['status']}) {at}"
    return "not finished", f"running/interrupted {at}"


def config_dp(config: dict, cols: dict) -> float:
    """dp [Pa]: the config's scene.params.dp, else p_in - p_out of the first diagnostics row."""
    dp = ((config.get("scene") or {}).get("params") or {}).get("dp")
    return float(dp) if dp is not None else float(cols["dp"][0])


def second_half_median(t, y) -> float | None:
    """Median of the non-zero finite ``y`` over t >= t_end / 2 (None when there is none)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    m = (t >= 0.5 * (t[0] + t[-1])) & np.isfinite(y) & (y != 0.0)
    return float(np.median(y[m])) if m.any() else None


def volume_balance(diag: dict, geo) -> np.ndarray | None:
    """The volume balance error [-] at every diagnostics row: the diagnostic where the run has it,
    else |(in inserted - in removed) - (out removed - out inserted)| / pore area (the scene's
    reference error) from the open-plane volumes of a micro-model; None without either."""
    if "volume_balance_error" in diag:
        return np.asarray(diag["volume_balance_error"], dtype=float)
    signed = volume_balance_signed(diag, geo)
    return None if signed is None else np.abs(signed)


def volume_balance_signed(diag: dict, geo) -> np.ndarray | None:
    """(net volume in at the inlet - net volume out at the outlet) / pore area [-] at every row from
    the open-plane volume diagnostics (positive: the domain holds more particles than at the start);
    None without them.  Its running value jitters by a fraction of a particle layer at the open
    planes (they insert and remove whole particles, at different moments); a drift of its mean is
    a volume gain or loss."""
    keys = ("inlet_inserted_volume", "inlet_removed_volume", "outlet_inserted_volume", "outlet_removed_volume")
    if not geo.micromodel or not all(k in diag for k in keys):
        return None
    mm = geo.mm
    pore = mm.porosity() * mm.length * mm.width
    net_in = diag["inlet_inserted_volume"] - diag["inlet_removed_volume"]
    net_out = diag["outlet_removed_volume"] - diag["outlet_inserted_volume"]
    return (net_in - net_out) / pore


def throat_rows(out_dir: Path, run, geo, snapshot: int | None = None) -> list[dict] | None:
    """The throat table of ``snapshot`` (default the last; porescale.analysis.throat_occupancy),
    None for a run that is not a pillar micro-model or has no snapshot."""
    if not geo.micromodel or geo.mm.is_image or len(run.snapshots) == 0:
        return None
    from porescale.analysis.throat_occupancy import occupancy

    return occupancy(out_dir, snapshot=snapshot, run=run)["throats"]


def invaded_throats(out_dir: Path, run, geo) -> tuple[int | None, int | None, str | None]:
    """(invaded, throats, note) at the last snapshot; None and a note for a run that is not a
    pillar micro-model or has no snapshot."""
    rows = throat_rows(out_dir, run, geo)
    if rows is None:
        note = "throats: not a pillar micro-model" if not geo.micromodel or geo.mm.is_image else "throats: no snapshot"
        return None, None, note
    return sum(t["invaded"] for t in rows), len(rows), None


def load_run(out_dir) -> SweepRun:
    """A run of the sweep from its folder: the report columns and the table row."""
    from porescale.analysis.phase_snapshots import _Geometry
    from porescale.io import open_run

    out_dir = run_folder(out_dir)
    with open_run(out_dir / "run.h5") as run:
        cols, summary = load(out_dir, run=run)
        d = run.diagnostics
        if len(cols["time"]) == 0:
            raise SystemExit(f"error: sweep report: {out_dir / 'run.h5'} has no diagnostics row yet")
        geo = _Geometry(run)
        n_inv, n_throats, note = invaded_throats(out_dir, run, geo)
        vbe = volume_balance(d, geo)
        vbs = volume_balance_signed(d, geo)
        inflow = np.asarray(d["inflow_velocity"], dtype=float) if "inflow_velocity" in d else None
        last_step = int(d["step"][-1])
    t = cols["time"]
    current = summary_is_current(summary, float(t[-1]))
    end, words = end_state(summary, current, float(t[-1]))
    notes = [note] if note else []
    wall = summary.get("wall_time_s") if current else None
    if wall is not None and summary.get("resumed_from_step") is not None:
        notes.append(f"wall time: the session resumed at step {summary['resumed_from_step']} only")
    if summary and not current:
        notes.append(f"summary.json is of an earlier t = {fmt(float(summary.get('time') or 0.0) * 1e3)} ms: "
                     f"not read")
    row = {"run": str(out_dir), "dp_kPa": config_dp(run.config, cols) / 1e3, "end": end, "end_words": words,
           "t_end_ms": float(t[-1]) * 1e3, "steps": int(summary["steps"]) if current and "steps" in summary
           else last_step, "wall_time_s": wall, "status": summary.get("status") if current else None,
           "S_w_end": float(cols["S_w"][-1]), "A_wn_end_mm2": float(cols["A_wn"][-1]) * 1e6,
           "a_wn_end_per_m": float(cols["a_wn"][-1]),
           "p_c_median_second_half_Pa": second_half_median(t, cols["p_c_interfaces"]),
           "invaded_throats": n_inv, "throats": n_throats,
           "volume_balance_error_end": float(vbe[-1]) if vbe is not None else None,
           "volume_balance_max_abs": float(np.max(np.abs(vbe))) if vbe is not None else None,
           "volume_balance_mean_second_half": (float(np.mean(vbs[t >= 0.5 * (t[0] + t[-1])]))
                                               if vbs is not None else None), "notes": notes}
    return SweepRun(out_dir, row, cols, inflow)


def quasistatic_states(qs_dir) -> list[dict]:
    """The relaxed states {stage, time, S_w, p_c, a_wn} of a quasistatic run: those of its summary
    (controllers.quasistatic_drainage.relaxed_states) when it is of the last row, else rebuilt
    from the diagnostics (a run still going); a_wn interpolated at each state's time."""
    qs_dir = run_folder(qs_dir)
    cols, summary = load(qs_dir)
    t = cols["time"]
    if "qs_stage" not in cols:
        raise SystemExit(f"error: sweep report: {qs_dir} is not a quasistatic_drainage run (no qs_stage)")
    if not len(t):
        return []
    relaxed = []
    if summary_is_current(summary, float(t[-1])):
        relaxed = summary.get("controllers", {}).get("quasistatic_drainage", {}).get("relaxed_states", [])
    if not relaxed:
        relaxed = relaxed_states_from_diagnostics(t, cols["qs_stage"], cols["qs_relaxing"], cols["qs_S_w"],
                                                  cols["dp"], *cols["qs_params"])
    return [{**r, "a_wn": float(np.interp(r["time"], t, cols["a_wn"]))} for r in relaxed]


def quasistatic_throats(qs_dir) -> dict | None:
    """The throat table (``width_m``, ``entry_pressure_Pa``) the quasistatic controller wrote into
    the run's summary (a pillar micro-model; None otherwise or before a summary)."""
    _, summary = load(run_folder(qs_dir))
    return (summary.get("controllers", {}) or {}).get("quasistatic_drainage", {}).get("throats")


#: a throat holds a meniscus at a relaxed state when its non-wetting fraction lies in this range
MENISCUS_FRACTION = (0.1, 0.9)


def quasistatic_stage_check(states: list[dict], throats: dict | None, tol: float = 0.05) -> list[dict]:
    """Each relaxed state's p_c against the Eq. 29-30 entry pressures of the throats being invaded
    at that stage: those invaded (non-wetting fraction > 1/2) since the previous state (the first:
    since the start, when the porous part is all wetting) and those holding a meniscus (fraction in
    MENISCUS_FRACTION).  ``error`` is |p_c - p_e| / p_e for the nearest of them; ``passed`` is
    error <= tol (None where the state carries no throat fractions or no throat is being invaded)."""
    if not throats:
        return []
    pe = np.asarray(throats["entry_pressure_Pa"], dtype=float)
    width = np.asarray(throats["width_m"], dtype=float)
    prev = np.zeros(pe.shape)
    out = []
    for s in states:
        frac = s.get("throat_nonwetting_fraction")
        if frac is None:
            continue
        f = np.array([0.0 if v is None else float(v) for v in frac])
        new = (f > 0.5) & (prev <= 0.5)
        meniscus = (f > MENISCUS_FRACTION[0]) & (f < MENISCUS_FRACTION[1])
        cand = new | meniscus
        row = {"stage": s["stage"], "S_w": s["S_w"], "p_c_Pa": s["p_c"], "newly_invaded": int(new.sum()),
               "menisci": int(meniscus.sum())}
        if cand.any():
            k = np.flatnonzero(cand)[np.argmin(np.abs(s["p_c"] - pe[cand]) / pe[cand])]
            err = abs(s["p_c"] - pe[k]) / pe[k]
            row.update({"entry_pressure_range_Pa": [float(pe[cand].min()), float(pe[cand].max())],
                        "nearest_entry_pressure_Pa": float(pe[k]), "nearest_width_um": float(width[k] * 1e6),
                        "error": float(err), "passed": bool(err <= tol)})
        else:
            row.update({"entry_pressure_range_Pa": None, "nearest_entry_pressure_Pa": None,
                        "nearest_width_um": None, "error": None, "passed": None})
        out.append(row)
        prev = f
    return out


def stage_markdown(stages: list[dict]) -> str:
    """The quasistatic stage check as a markdown table."""
    if not stages:
        return ""
    lines = ["| stage | S_w [-] | p_c [Pa] | throats invaded since the last state | menisci in throats | "
             "their entry pressures [Pa] | nearest [Pa] (width [um]) | error | within 5 % |", "|" + "---|" * 9]
    for r in stages:
        rng = r["entry_pressure_range_Pa"]
        lines.append(f"| {r['stage']} | {fmt(r['S_w'])} | {fmt(r['p_c_Pa'])} | {r['newly_invaded']} | {r['menisci']} | "
                     + (f"{fmt(rng[0])}-{fmt(rng[1])} | {fmt(r['nearest_entry_pressure_Pa'])} "
                        f"({fmt(r['nearest_width_um'], 3)}) | {fmt(r['error'], 2)} | {fmt(r['passed'])} |"
                        if rng else "none | n/a | n/a | n/a |"))
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# checks and tables
# ---------------------------------------------------------------------------------------------
def _trend(rows: list[dict], key: str, sign: int, name: str) -> dict:
    """Whether ``key`` strictly decreases (sign -1) or increases (+1) with dp over the breakthrough rows."""
    bt = sorted((r for r in rows if r["end"] == "breakthrough"), key=lambda r: r["dp_kPa"])
    out = {"check": name, "dp_kPa": [r["dp_kPa"] for r in bt], key: [r[key] for r in bt]}
    if len(bt) < 2:
        return {**out, "passed": None, "note": f"{len(bt)} breakthrough run(s): needs two"}
    return {**out, "passed": bool(np.all(sign * np.diff(out[key]) > 0.0))}


def checks(rows: list[dict]) -> list[dict]:
    """The checks of the sweep (``passed``: True / False, None where there are too few runs)."""
    stopped = [r["dp_kPa"] for r in rows if r["end"] == "stopped front"]
    bt = [r["dp_kPa"] for r in rows if r["end"] == "breakthrough"]
    hi, lo = (max(stopped) if stopped else None), (min(bt) if bt else None)
    return [
        _trend(rows, "S_w_end", -1, "S_w at breakthrough decreases as dp increases"),
        _trend(rows, "A_wn_end_mm2", +1, "A_wn at breakthrough increases with dp"),
        {"check": "highest dp with a stopped front is below the lowest dp with breakthrough",
         "highest_stopped_dp_kPa": hi, "lowest_breakthrough_dp_kPa": lo,
         "passed": (hi < lo) if hi is not None and lo is not None else None},
    ]


def _kpa(v) -> str:
    return "none" if v is None else f"{fmt(v)} kPa"


def _check_line(c: dict) -> str:
    verdict = fmt(c["passed"]) if c["passed"] is not None else "n/a"
    if "highest_stopped_dp_kPa" in c:
        return (f"highest dp with a stopped front: {_kpa(c['highest_stopped_dp_kPa'])}; lowest dp with "
                f"breakthrough: {_kpa(c['lowest_breakthrough_dp_kPa'])} (stopped below breakthrough: {verdict})")
    key = "S_w_end" if "S_w_end" in c else "A_wn_end_mm2"
    what = "S_w [-]" if key == "S_w_end" else "A_wn [mm^2]"
    nums = (f" (dp = {', '.join(fmt(v) for v in c['dp_kPa'])} kPa: {what} = "
            f"{', '.join(fmt(v) for v in c[key])})") if c["dp_kPa"] else ""
    return f"{c['check']}: {verdict}{nums}" + (f"; {c['note']}" if c.get("note") else "")


def _cell(row: dict, key: str) -> str:
    if key == "end":
        return row["end"]
    if key == "invaded_throats":
        return "n/a" if row["throats"] is None else f"{row['invaded_throats']} of {row['throats']}"
    return fmt(row[key])


def markdown(rows: list[dict], checks_: list[dict]) -> str:
    """The table (units in the header; a column no run has is left out, with a note) and the checks."""
    cols = [(k, h) for k, h in TABLE if any(r[k] is not None for r in rows) or k in ("dp_kPa", "end")]
    lines = ["| " + " | ".join(h for _, h in cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_cell(r, k) for k, _ in cols) + " |" for r in rows]
    notes = [f"{h}: none of the runs has it" for k, h in TABLE if (k, h) not in cols]
    notes += [f"dp = {fmt(r['dp_kPa'])} kPa: {n}" for r in rows for n in r["notes"]]
    lines += [""] + [f"Note: {n}." for n in notes] + ([""] if notes else [])
    lines += [f"- {_check_line(c)}" for c in checks_]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------------------------
def _end_marker(ax, x, y, run: SweepRun, colour) -> None:
    m = END_MARKERS[run.row["end"]]
    ax.plot([x], [y], m, ms=11 if m == "*" else 7, color=colour, mfc=colour if m != "o" else "white",
            mew=1.5, zorder=5)


def _series_figure(path: Path, runs: list[SweepRun], states: list[dict] | None, window: int) -> None:
    from matplotlib.lines import Line2D

    from porescale.plotting import label_axis, new_figure, plot_series, save

    fig, ax = new_figure(4, 2, width=11.0, height=14.0)
    median_label = f"running median, {window} rows"
    panels = [  # (axes, y of a run (x = t), scale, name, unit, title)
        (ax[0, 0], lambda r: r.cols["S_w"], 1.0, "S_w", "-", "wetting saturation of the porous part"),
        (ax[0, 1], lambda r: running_median(r.cols["p_c_interfaces"], window), 1e-3, f"p_c ({median_label})",
         "kPa", "capillary pressure at the interfaces of the continuous phases"),
        (ax[1, 0], lambda r: r.cols["A_wn"], 1e6, "A_wn", "mm^2", "wetting / non-wetting interfacial area (Eq. 34)"),
        (ax[1, 1], lambda r: r.cols["A_ws"], 1e6, "A_ws", "mm^2", "wetting / solid interfacial area (Eq. 35)"),
        (ax[2, 0], lambda r: r.cols["F"], 1e9, "F", "nJ", "free energy (Eq. 31, without its constant)"),
        (ax[2, 1], lambda r: r.inflow, 1e2, "inflow velocity", "cm/s", "mean velocity in the inflow channel"),
    ]
    colours = [f"C{k % 10}" for k in range(len(runs))]
    for a, get, scale, name, unit, title in panels:
        for run, c in zip(runs, colours):
            y = get(run)
            if y is None:
                continue
            t = run.cols["time"] * 1e3
            plot_series(a, t, y * scale, color=c, lw=1.0)
            ok = np.flatnonzero(np.isfinite(y))
            if ok.size:
                _end_marker(a, t[ok[-1]], y[ok[-1]] * scale, run, c)
        label_axis(a, x=("t", "ms"), y=(name, unit))
        a.set_title(title)
    ax[0, 0].set_ylim(top=1.02)
    for a, key, scale, name, unit, title in (
            (ax[3, 0], "p_c", 1e-3, f"p_c ({median_label})", "kPa", "p_c - S_w (cf. Kunz Fig. 13a)"),
            (ax[3, 1], "a_wn", 1.0, "a_wn", "1/m", "specific interfacial area - S_w (cf. Fig. 13b)")):
        for run, c in zip(runs, colours):
            s = run.cols["S_w"]
            y = running_median(run.cols["p_c_interfaces"], window) if key == "p_c" else run.cols["a_wn"]
            plot_series(a, s, y * scale, color=c, lw=1.0)
            ok = np.flatnonzero(np.isfinite(y))
            if ok.size:
                _end_marker(a, s[ok[-1]], y[ok[-1]] * scale, run, c)
        if states:
            a.plot([r["S_w"] for r in states], [r[key] * scale for r in states], "kD", ms=5, zorder=6)
        a.invert_xaxis()
        label_axis(a, x=("S_w", "-"), y=(name, unit))
        a.set_title(title)
    lines = [Line2D([], [], color=c, lw=1.5, label=r.label) for r, c in zip(runs, colours)]
    marks = [Line2D([], [], ls="none", marker=m, ms=9 if m == "*" else 6, color="0.3",
                    mfc="0.3" if m != "o" else "white",
                    label=f"end: {e}" + (" (running/interrupted)" if e == "not finished" else ""))
             for e, m in END_MARKERS.items() if any(r.row["end"] == e for r in runs)]
    if states is not None:
        marks.append(Line2D([], [], ls="none", marker="D", ms=5, color="k",
                            label=f"quasistatic relaxed states ({len(states)})" if states
                            else "quasistatic: no relaxed state yet"))
    # the runs on the left, the markers on the right, above the panels
    fig.legend(handles=lines, loc="upper left", bbox_to_anchor=(0.06, 1.0), fontsize=8, frameon=False)
    fig.legend(handles=marks, loc="upper left", bbox_to_anchor=(0.56, 1.0), fontsize=8, frameon=False)
    rows_ = max(len(lines), len(marks))
    fig.get_layout_engine().set(rect=(0.0, 0.0, 1.0, 1.0 - (0.2 + 0.17 * rows_) / fig.get_figheight()))
    save(fig, path)


def _pressure(ax, snap, geo, scale: float, dx: float):
    """The physical pressure [kPa] of the real fluid particles as disks; returns the collection."""
    from matplotlib.collections import EllipseCollection

    from porescale.particles import Phase

    x = np.asarray(snap["position"]) * scale
    p = np.asarray(snap["pressure"], dtype=float) * 1e-3
    m = np.asarray(snap["phase"]) != int(Phase.SOLID)
    if "ghost_of" in snap.fields:
        m &= np.asarray(snap["ghost_of"]) < 0
    d = np.full(m.sum(), 1.25 * dx * scale)
    lo, hi = np.percentile(p[m], [0.5, 99.5]) if m.any() else (0.0, 1.0)
    coll = EllipseCollection(d, d, np.zeros(m.sum()), units="xy", offsets=x[m], offset_transform=ax.transData,
                             cmap="viridis", edgecolors="none", zorder=2, antialiaseds=False)
    coll.set_array(p[m])
    coll.set_clim(lo, max(hi, lo + 1e-9))
    ax.add_collection(coll)
    return coll


def _final_row(axes, run: SweepRun, scale: float) -> None:
    from porescale.analysis.phase_snapshots import _Geometry, _particles, scale_unit
    from porescale.io import open_run
    from porescale.plotting import label_axis

    unit = scale_unit(scale)
    with open_run(run.path / "run.h5") as h5:
        if len(h5.snapshots) == 0:
            for a in axes:
                a.set_visible(False)
            return
        snap = h5.snapshots[-1]
        geo = _Geometry(h5)
    dx = geo.dx
    if dx is None:  # no resolution known: the median nearest-neighbour distance
        from scipy.spatial import cKDTree

        pos = np.asarray(snap["position"])
        dx = float(np.median(cKDTree(pos).query(pos, k=2)[0][:, 1]))
    if geo.micromodel:
        xlim, ylim = geo.limits(scale)
    else:
        pos = np.asarray(snap["position"]) * scale
        xlim, ylim = zip(pos.min(axis=0) - dx * scale, pos.max(axis=0) + dx * scale)
    s_w = float(np.interp(snap.time, run.cols["time"], run.cols["S_w"]))
    for a in axes:
        if geo.micromodel:
            geo.draw(a, scale, labels=a is axes[0])
        a.set_xlim(*xlim)
        a.set_ylim(*ylim)
        a.set_aspect("equal")
        a.grid(False)
        label_axis(a, x=("x", unit), y=("y", unit))
    _particles(axes[0], snap, geo, scale, dx)
    coll = _pressure(axes[1], snap, geo, scale, dx)
    cax = axes[1].inset_axes((1.02, 0.12, 0.025, 0.76))  # inside the panel's box: both panels the same size
    cb = axes[1].figure.colorbar(coll, cax=cax, extend="both")
    cb.set_label("p (physical) [kPa]")
    end = run.row["end"] if run.row["end"] != "not finished" else "running/interrupted"
    axes[0].set_title(f"dp = {fmt(run.dp)} kPa, t = {fmt(snap.time * 1e3)} ms, S_w = {fmt(s_w, 3)}, {end}: phases")
    axes[1].set_title(f"dp = {fmt(run.dp)} kPa, t = {fmt(snap.time * 1e3)} ms: pressure")


def _final_figure(path: Path, runs: list[SweepRun], scale: float = 1e3) -> None:
    from matplotlib.patches import Patch

    from porescale.analysis.phase_snapshots import COLOURS, SOLID_FACE
    from porescale.plotting import new_figure, save

    fig, axes = new_figure(len(runs), 2, width=13.0, height=3.3 * len(runs) + 0.4)
    for k, run in enumerate(runs):
        _final_row(axes[k], run, scale)
    handles = [Patch(fc=COLOURS[0], label="wetting (FC-43)"), Patch(fc=COLOURS[1], label="non-wetting (water)"),
               Patch(fc=SOLID_FACE, ec="k", label="solid (walls, pillars)")]
    fig.legend(handles=handles, loc="upper center", ncols=3, fontsize=8, frameon=False)
    fig.get_layout_engine().set(rect=(0.0, 0.0, 1.0, 1.0 - 0.3 / fig.get_figheight()))
    save(fig, path)


# ---------------------------------------------------------------------------------------------
def _with(prefix: Path, suffix: str) -> Path:
    return prefix.parent / (prefix.name + suffix)


def _final_runs(runs: list[SweepRun], final: list[str] | None) -> list[SweepRun]:
    """The runs of the final-state figure: ``final`` (folders; those of the sweep reused), else all."""
    if not final:
        return runs
    known = {r.path.resolve(): r for r in runs}
    picked = [run_folder(f) for f in final]
    return sorted((known.get(p.resolve()) or load_run(p) for p in picked), key=lambda r: r.dp)


def report(run_dirs, prefix, quasistatic=None, final: list[str] | None = None, window: int = 21) -> dict:
    """Write PREFIX.png, PREFIX_final.png, PREFIX.json and PREFIX.md; returns the JSON content."""
    folders = [run_folder(d) for d in run_dirs]
    qs_dir = run_folder(quasistatic) if quasistatic else None
    runs = sorted((load_run(d) for d in folders), key=lambda r: r.dp)
    states = quasistatic_states(qs_dir) if qs_dir else None
    stages = quasistatic_stage_check(states, quasistatic_throats(qs_dir)) if qs_dir else []
    rows = [r.row for r in runs]
    checks_ = checks(rows)
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    info = {"runs": rows, "checks": checks_, "window_rows": int(window),
            "quasistatic": None if qs_dir is None else {"run": str(qs_dir), "relaxed_states": states,
                                                        "stage_check": stages}}
    _with(prefix, ".json").write_text(json.dumps(info, indent=1) + "\n")
    _with(prefix, ".md").write_text(markdown(rows, checks_) + ("\n" + stage_markdown(stages) if stages else ""))
    _series_figure(_with(prefix, ".png"), runs, states, window)
    _final_figure(_with(prefix, "_final.png"), _final_runs(runs, final))
    return info


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="one per dp of the sweep")
    ap.add_argument("--out", metavar="PREFIX", default=None,
                    help="required: write PREFIX.png, PREFIX_final.png, PREFIX.json and PREFIX.md")
    ap.add_argument("--quasistatic", metavar="QS_RUN_DIR", default=None,
                    help="a quasistatic_drainage run: its relaxed states on the p_c - S_w and a_wn - S_w panels")
    ap.add_argument("--final", metavar="DIR1,DIR2", default=None,
                    help="comma-separated run folders of the final-state figure (default: every run)")
    ap.add_argument("--window", type=int, default=21, metavar="N",
                    help="running median of p_c over this many diagnostics rows (default 21)")
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    for d in args.run_dirs + ([args.quasistatic] if args.quasistatic else []):
        run_folder(d)  # a missing run is one line before anything else
    if args.out is None:  # checked here, not by argparse: a missing run is reported first
        ap.error("the following arguments are required: --out")
    final = [f for f in args.final.split(",") if f] if args.final else None
    info = report(args.run_dirs, args.out, args.quasistatic, final, args.window)
    sys.stdout.write(markdown(info["runs"], info["checks"]))
    if info["quasistatic"] and info["quasistatic"]["stage_check"]:
        sys.stdout.write("\n" + stage_markdown(info["quasistatic"]["stage_check"]))
    prefix = Path(args.out)
    for suffix in (".png", "_final.png", ".json", ".md"):
        print(f"wrote: {_with(prefix, suffix)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
