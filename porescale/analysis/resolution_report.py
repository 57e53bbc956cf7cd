"""One drainage at two resolutions side by side: S_w(t) and the invaded throats.

    porescale report resolution COARSE FINE [COARSE FINE ...] --out PREFIX [--tol 0.03]

Each pair is the same drainage (same config, same dp) run at two spacings.  Two measures make the
resolution uncertainty of a drainage curve (Kunz Fig. 9) explicit:

* **S_w(t)**: both histories on the coarse run's diagnostics times up to the earlier of the two
  ends (the finer run interpolated linearly); the largest |S_w,fine - S_w,coarse| and its time.
  The pair agrees when that is at most ``--tol`` (0.03 by default: the agreement the micro-model
  sweep asks of two resolutions).
* **Invaded throats** (pillar micro-models): the throats with a non-wetting fraction above 1/2
  (``porescale.analysis.throat_occupancy``) in one snapshot of each run: the last of each when both
  ended at breakthrough (the same event), else two snapshots close in time at or before the
  earlier end (the latest of one run and the other's nearest to it); the throats invaded in one
  run only are listed (by position and width).

Writes PREFIX.png (S_w(t) of every pair and their difference), PREFIX.json and PREFIX.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from porescale.analysis.sweep_report import end_state, fmt, run_folder, summary_is_current, throat_rows

__all__ = ["compare_pair", "report", "main"]


def _history(out_dir: Path, run, geo) -> dict:
    from porescale.io import read_summary

    d = run.diagnostics
    if "S_w" not in d or len(d["time"]) == 0:
        raise SystemExit(f"error: resolution report: {out_dir / 'run.h5'} has no S_w diagnostics")
    summary_path = out_dir / "summary.json"
    summary = read_summary(summary_path) if summary_path.is_file() else {}
    t = np.asarray(d["time"], dtype=float)
    current = summary_is_current(summary, float(t[-1]))
    end, words = end_state(summary, current, float(t[-1]))
    return {"time": t, "S_w": np.asarray(d["S_w"], dtype=float), "end": end, "end_words": words,
            # resolution.dx, else the scene's own (e.g. from particles_across)
            "dx": float(geo.dx) if geo.dx else None, "snapshot_times": run.snapshots.times}


def _snapshot_at_or_before(times: np.ndarray, t: float) -> int:
    k = int(np.searchsorted(times, t * (1.0 + 1e-9), side="right")) - 1
    return max(k, 0)


def _snapshot_pair(coarse_times: np.ndarray, fine_times: np.ndarray, t_common: float) -> tuple[int, int]:
    """Snapshots of the two runs close in time, at or before ``t_common``: the latest of the run
    whose latest such snapshot is earlier, and the other run's nearest to it."""
    kc, kf = _snapshot_at_or_before(coarse_times, t_common), _snapshot_at_or_before(fine_times, t_common)
    if coarse_times[kc] <= fine_times[kf]:
        kf = int(np.argmin(np.abs(fine_times[: kf + 1] - coarse_times[kc])))
    else:
        kc = int(np.argmin(np.abs(coarse_times[: kc + 1] - fine_times[kf])))
    return kc, kf


def _key(throat: dict) -> tuple[float, float]:
    """A throat's identity across resolutions: its midpoint [mm], to 1 um (the geometry is the same)."""
    return (round(throat["x_mid_mm"], 3), round(throat["y_mid_mm"], 3))


def compare_pair(coarse_dir, fine_dir, tol: float = 0.03) -> dict:
    """The comparison of one pair (JSON-ready), and the two histories under ``"_series"``."""
    from porescale.analysis.phase_snapshots import _Geometry
    from porescale.io import open_run

    dirs = (run_folder(coarse_dir), run_folder(fine_dir))
    hist, invaded, snap_t = [], [], []
    runs = [open_run(p / "run.h5") for p in dirs]
    try:
        geos = [_Geometry(run) for run in runs]
        for p, run, geo in zip(dirs, runs, geos):
            hist.append(_history(p, run, geo))
        both_bt = all(h["end"] == "breakthrough" for h in hist)
        t_common = min(float(h["time"][-1]) for h in hist)
        times = [h["snapshot_times"] for h in hist]
        if all(len(ts) for ts in times):
            ks = [len(ts) - 1 for ts in times] if both_bt else _snapshot_pair(times[0], times[1], t_common)
            for p, run, geo, ts, k in zip(dirs, runs, geos, times, ks):
                snap_t.append(float(ts[k]))
                rows = throat_rows(p, run, geo, k)
                invaded.append(None if rows is None else [t for t in rows if t["invaded"]])
        else:
            snap_t, invaded = [float("nan")] * 2, [None, None]
    finally:
        for run in runs:
            run.close()
    c, f = hist
    m = c["time"] <= t_common
    tc = c["time"][m]
    diff = np.interp(tc, f["time"], f["S_w"]) - c["S_w"][m]
    k = int(np.argmax(np.abs(diff))) if len(diff) else 0
    out = {"coarse": str(dirs[0]), "fine": str(dirs[1]),
           "dx_um": [h["dx"] * 1e6 if h["dx"] else None for h in hist],
           "end": [h["end_words"] for h in hist], "t_common_ms": t_common * 1e3,
           "S_w_end": [float(h["S_w"][-1]) for h in hist],
           "max_abs_dS_w": float(abs(diff[k])) if len(diff) else None,
           "t_max_abs_dS_w_ms": float(tc[k]) * 1e3 if len(diff) else None,
           "tol": tol, "S_w_agrees": bool(len(diff) and abs(diff[k]) <= tol),
           "throat_snapshot_ms": [t * 1e3 for t in snap_t]}
    if all(v is not None for v in invaded):
        keys = [{_key(t): t for t in v} for v in invaded]
        only = [[{"x_mid_mm": t["x_mid_mm"], "y_mid_mm": t["y_mid_mm"], "width_um": t["width_um"],
                  "entry_pressure_Pa": t["entry_pressure_Pa"]} for kk, t in sorted(a.items()) if kk not in b]
                for a, b in ((keys[0], keys[1]), (keys[1], keys[0]))]
        out.update({"invaded_throats": [len(v) for v in invaded], "invaded_coarse_only": only[0],
                    "invaded_fine_only": only[1], "same_invaded_throats": not only[0] and not only[1]})
    out["_series"] = {"coarse": (c["time"], c["S_w"]), "fine": (f["time"], f["S_w"]), "diff": (tc, diff)}
    return out


def markdown(pairs: list[dict]) -> str:
    lines = ["| coarse / fine dx [um] | ends | compared to t [ms] | S_w end | max abs dS_w (at t [ms]) | "
             "within tol | invaded throats | invaded in one only |", "|---|---|---|---|---|---|---|---|"]
    for p in pairs:
        dxs = " / ".join(fmt(v, 3) for v in p["dx_um"])
        inv = " / ".join(str(v) for v in p["invaded_throats"]) if "invaded_throats" in p else "n/a"
        if "invaded_throats" in p:
            one = [f"{'coarse' if i == 0 else 'fine'}: " + ", ".join(f"{fmt(t['width_um'], 3)} um at "
                   f"({fmt(t['x_mid_mm'], 3)}, {fmt(t['y_mid_mm'], 3)}) mm" for t in lst)
                   for i, lst in enumerate((p["invaded_coarse_only"], p["invaded_fine_only"])) if lst]
            one_s = "; ".join(one) if one else "none"
        else:
            one_s = "n/a"
        lines.append(f"| {dxs} | {p['end'][0]} / {p['end'][1]} | {fmt(p['t_common_ms'])} | "
                     f"{fmt(p['S_w_end'][0])} / {fmt(p['S_w_end'][1])} | {fmt(p['max_abs_dS_w'], 3)} "
                     f"({fmt(p['t_max_abs_dS_w_ms'], 3)}) | {'yes' if p['S_w_agrees'] else 'no'} "
                     f"(tol {fmt(p['tol'])}) | {inv} | {one_s} |")
    lines.append("")
    lines.append("Invaded throats are counted in the snapshot of each run at t = "
                 + "; ".join(" / ".join(fmt(t, 4) for t in p["throat_snapshot_ms"]) + " ms" for p in pairs)
                 + " (coarse / fine).")
    return "\n".join(lines) + "\n"


def _figure(path: Path, pairs: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for i, p in enumerate(pairs):
        colour = f"C{i}"
        s = p["_series"]
        for which, style in (("coarse", "--"), ("fine", "-")):
            t, y = s[which]
            j = 0 if which == "coarse" else 1
            ax.plot(t * 1e3, y, style, color=colour, lw=1.3,
                    label=f"dx = {fmt(p['dx_um'][j], 3)} um ({p['end'][j]})")
        t, d = s["diff"]
        bx.plot(t * 1e3, d, color=colour, lw=1.3, label=f"{fmt(p['dx_um'][1], 3)} - {fmt(p['dx_um'][0], 3)} um")
    tol = pairs[0]["tol"]
    for y in (tol, -tol):
        bx.axhline(y, color="0.5", lw=0.8, ls=":")
    ax.set(xlabel="t [ms]", ylabel="S_w [-]", title="S_w(t) at two resolutions")
    bx.set(xlabel="t [ms]", ylabel="S_w,fine - S_w,coarse [-]", title=f"difference (dotted: +/- {fmt(tol)})")
    ax.legend(fontsize=7)
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def report(run_dirs, prefix, tol: float = 0.03) -> list[dict]:
    """Write PREFIX.png, PREFIX.json and PREFIX.md for the pairs (COARSE, FINE, ...) of ``run_dirs``."""
    run_dirs = list(run_dirs)
    if len(run_dirs) < 2 or len(run_dirs) % 2:
        raise SystemExit("error: resolution report: give the runs in pairs: COARSE FINE [COARSE FINE ...]")
    pairs = [compare_pair(run_dirs[i], run_dirs[i + 1], tol) for i in range(0, len(run_dirs), 2)]
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    _figure(prefix.with_name(prefix.name + ".png"), pairs)
    public = [{k: v for k, v in p.items() if not k.startswith("_")} for p in pairs]
    prefix.with_name(prefix.name + ".json").write_text(json.dumps(public, indent=1) + "\n")
    prefix.with_name(prefix.name + ".md").write_text(markdown(public))
    return public


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="porescale report resolution", description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="run folders in pairs: COARSE FINE [COARSE FINE ...]")
    ap.add_argument("--out", metavar="PREFIX", default=None, help="required: write PREFIX.png, PREFIX.json and PREFIX.md")
    ap.add_argument("--tol", type=float, default=0.03, help="largest |dS_w| for the pair to agree [-]")
    return ap


def main(argv=None) -> int:
    a = build_parser().parse_args(argv)
    if a.out is None:
        raise SystemExit("error: resolution report: --out PREFIX is required")
    pairs = report(a.runs, a.out, a.tol)
    print(markdown(pairs), end="")
    for suffix in (".png", ".json", ".md"):
        print(f"wrote: {a.out}{suffix}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
