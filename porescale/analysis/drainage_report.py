"""Report of a drainage run (Kunz Sect. 4.2.2-4.2.3): the pc-Sw-awn data, the free energy and the
saturation history with the resistances of Sect. 5, as a CSV, a JSON summary and one figure.

    python -m porescale.analysis.drainage_report OUT_DIR PREFIX [--a 1.75 --b 7.8e-3 --c 2.5]

reads OUT_DIR/run.h5 (+ summary.json) and writes PREFIX.csv, PREFIX.json and PREFIX.png.  The run
must have the ``interfacial_areas`` diagnostic (configs/kunz2015/*_drainage.yaml select it).

Columns: time, S_w (scene: porous part), dp = p_in - p_out, p_c at the continuous interfaces,
L_wn_h, A_wn, a_wn, A_ws, F.  A quasistatic run adds its relaxed states (p_c from p_in - p_out at
rest, Sect. 4.2.3) to the JSON and the figure.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from porescale.analysis.drainage import relaxed_states_from_diagnostics, resistance_time

COLUMNS = ("time", "S_w", "dp", "p_c_interfaces", "L_wn_h", "A_wn", "a_wn", "A_ws", "F")


def load(out_dir: str | Path) -> tuple[dict[str, np.ndarray], dict]:
    """The report columns from OUT_DIR/run.h5 and the run's summary (empty if none)."""
    from porescale.io import open_run

    out_dir = Path(out_dir)
    run = open_run(out_dir / "run.h5")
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
    header = ",".join(COLUMNS + ("time_RSP", "time_RSP_RCL"))
    # PREFIX + suffix (not with_suffix: a prefix like "run_dx12.5" keeps its dot); every
    # ``every``-th step in the CSV (the JSON and the figure use all of them)
    np.savetxt(_with(prefix, ".csv"), data[::max(1, int(every))], delimiter=",", header=header, comments="")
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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(10, 7.5))
    t, s = cols["time"], cols["S_w"]
    ax[0, 0].plot(t * 1e3, s, label="SPH")
    ax[0, 0].plot(t_rsp * 1e3, s, "--", label="RSP (Eq. 37)")
    ax[0, 0].plot(t_rcl * 1e3, s, ":", label="RSP+RCL (Eq. 38, flux in ml/min)")
    ax[0, 0].set(xlabel="t [ms]", ylabel="S_w", title="saturation (cf. Kunz Fig. 15)")
    ax[0, 0].legend(fontsize=8)
    pc = cols["p_c_interfaces"]
    ok = pc != 0
    ax[0, 1].plot(s[ok], pc[ok], ".", ms=2, label="p_c at the continuous interfaces")
    ax[0, 1].plot(s, cols["dp"], "-", lw=0.8, label="p_in - p_out")
    if relaxed:
        ax[0, 1].plot([r["S_w"] for r in relaxed], [r["p_c"] for r in relaxed], "ko", label="relaxed states")
    ax[0, 1].invert_xaxis()
    ax[0, 1].set(xlabel="S_w", ylabel="p [Pa]", title="p_c - S_w (cf. Fig. 13a, 14a)")
    ax[0, 1].legend(fontsize=8)
    ax[1, 0].plot(s, cols["a_wn"])
    ax[1, 0].invert_xaxis()
    ax[1, 0].set(xlabel="S_w", ylabel="a_wn [1/m]", title="specific wn area (cf. Fig. 13b, 14b)")
    ax[1, 1].plot(t * 1e3, cols["A_wn"] * 1e6, label="A_wn [mm^2]")
    ax[1, 1].plot(t * 1e3, cols["A_ws"] * 1e6, label="A_ws [mm^2]")
    ax2 = ax[1, 1].twinx()
    ax2.plot(t * 1e3, (cols["F"] - cols["F"][0]) * 1e9, "k--", label="F - F(0) [nJ]")
    ax[1, 1].set(xlabel="t [ms]", title="areas and free energy (Eq. 31-35; cf. Fig. 9)")
    ax[1, 1].legend(fontsize=8, loc="upper left")
    ax2.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("prefix")
    ap.add_argument("--a", type=float, default=1.75)
    ap.add_argument("--b", type=float, default=7.8e-3)
    ap.add_argument("--c", type=float, default=2.5)
    ap.add_argument("--every", type=int, default=1, help="write every N-th step to the CSV")
    args = ap.parse_args(argv)
    info = report(args.out_dir, args.prefix, args.a, args.b, args.c, args.every)
    print(json.dumps({k: v for k, v in info.items() if k != "relaxed_states"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
