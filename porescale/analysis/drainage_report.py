"""Report of a drainage run (Kunz Sect. 4.2.2-4.2.3): the pc-Sw-awn data, the free energy and the
saturation history with the resistances of Sect. 5, as a CSV, a JSON summary and one figure.

    python -m porescale.analysis.drainage_report OUT_DIR PREFIX [--a 1.75 --b 7.8e-3 --c 2.5]

reads OUT_DIR/run.h5 (+ summary.json) and writes PREFIX.csv, PREFIX.json and PREFIX.png.  The run
must have the ``interfacial_areas`` diagnostic (configs/kunz2015/*_drainage.yaml select it).

Columns (the CSV header names each with its unit, ``time [s]``): time [s], S_w [-] (scene: porous
part), dp = p_in - p_out [Pa], p_c at the continuous interfaces [Pa], L_wn_h [m], A_wn [m^2],
a_wn [1/m], A_ws [m^2], F [J], and the Eq. 37 / Eq. 38 time axes time_RSP, time_RSP_RCL [s].
:func:`read_csv` reads the CSV back by the bare names (also a CSV of before the units, whose header
has the bare names).  A quasistatic run adds its relaxed states (p_c from p_in - p_out at rest,
Sect. 4.2.3) to the JSON and the figure.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from porescale.analysis.drainage import relaxed_states_from_diagnostics, resistance_time

COLUMNS = ("time", "S_w", "dp", "p_c_interfaces", "L_wn_h", "A_wn", "a_wn", "A_ws", "F")
#: the CSV's columns (COLUMNS, then the resistance time axes) and their units ("-": dimensionless)
CSV_COLUMNS = COLUMNS + ("time_RSP", "time_RSP_RCL")
UNITS = {"time": "s", "S_w": "-", "dp": "Pa", "p_c_interfaces": "Pa", "L_wn_h": "m", "A_wn": "m^2",
         "a_wn": "1/m", "A_ws": "m^2", "F": "J", "time_RSP": "s", "time_RSP_RCL": "s"}


def csv_header() -> str:
    """The CSV header: every column as ``name [unit]``."""
    return ",".join(f"{k} [{UNITS[k]}]" for k in CSV_COLUMNS)


def read_csv(path) -> dict[str, np.ndarray]:
    """A report CSV as {bare column name: values}, in file order; reads the header with units
    (``time [s],S_w [-],...``) and the one of before (``time,S_w,...``)."""
    path = Path(path)
    with path.open() as fh:
        header = fh.readline().strip()
    names = [h.split("[", 1)[0].strip() for h in header.split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {data.shape[1]} columns but {len(names)} names in the header")
    return {n: data[:, j] for j, n in enumerate(names)}


def load(out_dir: str | Path, run=None) -> tuple[dict[str, np.ndarray], dict]:
    """The report columns from OUT_DIR/run.h5 (or ``run``, an open ``porescale.io.Run`` of it) and
    the run's summary (empty if none)."""
    out_dir = Path(out_dir)
    if run is None:
        from porescale.io import open_run

        with open_run(out_dir / "run.h5") as opened:
            return load(out_dir, run=opened)
    d = run.diagnostics
    missing = [k for k in ("S_w", "A_wn", "p_c_interfaces") if k not in d]
    if missing:
        raise SystemExit(f"error: {out_dir / 'run.h5'} has no {', '.join(missing)}: select the scene "
                         f"micromodel_drainage and the diagnostic interfacial_areas")
    p_in = d["p_in"]
    cols = {"time": d["time"], "S_w": d["S_w"], "dp": p_in - d["p_out"],
            **{k: d[k] for k in COLUMNS[3:]}}
    cols["pore_volume"] = d["pore_volume"] if "pore_volume" in d else np.full(len(d["time"]), np.nan)
    if "qs_stage" in d:
        for k in ("qs_stage", "qs_relaxing", "qs_S_w"):
            cols[k] = d[k]
        from porescale.builtin.controllers.drainage import QuasistaticDrainageParams

        q = (run.config.get("models", {}).get("params", {}) or {}).get("quasistatic_drainage", {}) or {}
        qp = QuasistaticDrainageParams(**q)
        cols["qs_params"] = (float(qp.t_relax), float(qp.average_fraction))
    summ = out_dir / "summary.json"
    summary = json.loads(summ.read_text()) if summ.exists() else {}
    return cols, summary


def _with(prefix: Path, suffix: str) -> Path:
    return prefix.parent / (prefix.name + suffix)


def report(out_dir, prefix, a: float = 1.75, b: float = 7.8e-3, c: float = 2.5, every: int = 1) -> dict:
    cols, summary = load(out_dir)
    prefix = Path(prefix)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    t, s = cols["time"], cols["S_w"]
    vp = float(np.nanmedian(cols["pore_volume"]))
    t_rsp = resistance_time(t, s, vp, a=a) if len(t) > 2 else t
    t_rcl = resistance_time(t, s, vp, a=a, b=b, c=c, smooth=max(1, len(t) // 200)) if len(t) > 2 else t
    data = np.column_stack([cols[k] for k in COLUMNS] + [t_rsp, t_rcl])
    # PREFIX + suffix (not with_suffix: a prefix like "run_dx12.5" keeps its dot); every
    # ``every``-th step in the CSV (the JSON and the figure use all of them)
    np.savetxt(_with(prefix, ".csv"), data[::max(1, int(every))], delimiter=",", header=csv_header(), comments="")
    relaxed = summary.get("controllers", {}).get("quasistatic_drainage", {}).get("relaxed_states", [])
    if not relaxed and "qs_stage" in cols:  # the run ended without its summary: rebuild the states
        relaxed = relaxed_states_from_diagnostics(t, cols["qs_stage"], cols["qs_relaxing"], cols["qs_S_w"],
                                                  cols["dp"], *cols["qs_params"])
    info = {"run": str(out_dir), "status": summary.get("status"), "stop_reason": summary.get("stop_reason"),
            "steps": summary.get("steps"), "time_s": float(t[-1]), "S_w_start": float(s[0]), "S_w_end": float(s[-1]),
            "pore_volume_m3": vp, "dp_mean_Pa": float(np.mean(cols["dp"])),
            "p_c_interfaces_median_Pa": float(np.median(cols["p_c_interfaces"][cols["p_c_interfaces"] != 0]))
            if np.any(cols["p_c_interfaces"] != 0) else None,
            "a_wn_end_per_m": float(cols["a_wn"][-1]), "F_end_J": float(cols["F"][-1]),
            "resistances": {"a": a, "b": b, "c": c, "flux_unit": "ml/min",
                            "time_RSP_end_s": float(t_rsp[-1]),
                            # Eq. 38 diverges at a vanishing flux: meaningless before any displacement
                            "time_RSP_RCL_end_s": float(t_rcl[-1]) if s[0] - s.min() > 0.01 else None},
            "relaxed_states": relaxed}
    _with(prefix, ".json").write_text(json.dumps(info, indent=2) + "\n")
    _figure(_with(prefix, ".png"), cols, t_rsp, t_rcl, relaxed)
    return info


def _figure(path, cols, t_rsp, t_rcl, relaxed) -> None:
    from porescale.plotting import label_axis, new_figure, plot_series, save

    fig, ax = new_figure(2, 2, width=10.0, height=7.5)
    t, s = cols["time"], cols["S_w"]
    a = ax[0, 0]
    plot_series(a, t * 1e3, s, label="SPH")
    plot_series(a, t_rsp * 1e3, s, ls="--", label="RSP (Eq. 37)")
    plot_series(a, t_rcl * 1e3, s, ls=":", label="RSP+RCL (Eq. 38, flux in ml/min)")
    label_axis(a, x=("t", "ms"), y=("S_w", "-"))
    a.set_title("saturation (cf. Kunz Fig. 15)")
    a.legend()
    pc = cols["p_c_interfaces"]
    ok = pc != 0
    a = ax[0, 1]
    a.plot(s[ok], pc[ok], ".", ms=2, label="p_c at the continuous interfaces")
    plot_series(a, s, cols["dp"], lw=0.8, label="p_in - p_out")
    if relaxed:
        a.plot([r["S_w"] for r in relaxed], [r["p_c"] for r in relaxed], "ko", label="relaxed states")
    a.invert_xaxis()
    label_axis(a, x=("S_w", "-"), y=("p", "Pa"))
    a.set_title("p_c - S_w (cf. Fig. 13a, 14a)")
    a.legend()
    a = ax[1, 0]
    plot_series(a, s, cols["a_wn"])
    a.invert_xaxis()
    label_axis(a, x=("S_w", "-"), y=("a_wn", "1/m"))
    a.set_title("specific wn area (cf. Fig. 13b, 14b)")
    a = ax[1, 1]
    plot_series(a, t * 1e3, cols["A_wn"] * 1e6, label="A_wn")
    plot_series(a, t * 1e3, cols["A_ws"] * 1e6, label="A_ws")
    label_axis(a, x=("t", "ms"), y=("area", "mm^2"))
    a2 = a.twinx()
    plot_series(a2, t * 1e3, (cols["F"] - cols["F"][0]) * 1e9, color="k", ls="--", label="F - F(0)")
    label_axis(a2, y=("F - F(0)", "nJ"))
    a2.grid(False)
    a2.spines["right"].set_visible(True)
    a.set_title("areas and free energy (Eq. 31-35; cf. Fig. 9)")
    a.legend(loc="upper left")
    a2.legend(loc="lower right")
    save(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir", help="run folder (with run.h5 and summary.json)")
    ap.add_argument("prefix", help="write PREFIX.csv, PREFIX.json and PREFIX.png")
    ap.add_argument("--a", type=float, default=1.75, help="RSP coefficient of Eq. 37 [-]")
    ap.add_argument("--b", type=float, default=7.8e-3, help="RCL coefficient b of Eq. 38 (fluxes in ml/min)")
    ap.add_argument("--c", type=float, default=2.5, help="RCL exponent c of Eq. 38 [-]")
    ap.add_argument("--every", type=int, default=1, help="write every N-th step to the CSV")
    args = ap.parse_args(argv)
    info = report(args.out_dir, args.prefix, args.a, args.b, args.c, args.every)
    print(json.dumps({k: v for k, v in info.items() if k != "relaxed_states"}, indent=1))
    prefix = Path(args.prefix)
    for suffix in (".csv", ".json", ".png"):
        print(f"wrote: {_with(prefix, suffix)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
