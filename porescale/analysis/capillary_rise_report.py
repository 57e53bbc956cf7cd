"""Fig. 7 of Kunz et al. (2015) from a ``capillary_rise`` run: (a) dynamic contact angle vs
contact-line velocity with the fitted Blake-Haynes friction xi, (b) the mean wetting level h_w(t)
of the simulation against the reduced model (porescale.references.capillary_rise).

    python -m porescale.analysis.capillary_rise_report RUN_DIR [OUT_PREFIX] [--window S --skip S]
    porescale report capillary-rise RUN_DIR

writes OUT_PREFIX.png and OUT_PREFIX.json (default RUN_DIR/capillary_rise_report.*).  The
contact-line velocity is U = dh_w/dt (Kunz: for a quasi-static meniscus the interface and
contact-line velocities agree), from a least-squares line over a sliding window of ``window``
seconds; the angle is the apparent angle of the meniscus fit
(``contact_angle_fit_deg``) and, for comparison, the CLF's contact-line estimate
(``clf_angle_deg``), both averaged over the same window.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from porescale.references.capillary_rise import RiseParams, fit_friction, solve


def windowed(t: np.ndarray, y: np.ndarray, window: float):
    """Centres, slopes and means of y over windows of length ``window`` (half-overlapping)."""
    out_t, out_s, out_m = [], [], []
    t0 = t[0]
    while t0 + window <= t[-1]:
        m = (t >= t0) & (t < t0 + window)
        if m.sum() >= 3:
            s, _ = np.polyfit(t[m], y[m], 1)
            out_t.append(float(np.mean(t[m])))
            out_s.append(float(s))
            out_m.append(float(np.mean(y[m])))
        t0 += 0.5 * window
    return np.array(out_t), np.array(out_s), np.array(out_m)


def report(run_dir: str | Path, out_prefix: str | Path, window: float = 0.005, skip: float = 0.005) -> dict:
    from porescale.io import open_run, read_summary
    from porescale.plotting import label_axis, new_figure, save

    run = open_run(Path(run_dir) / "run.h5")
    g = run.diagnostics
    cfg = run.config["scene"]["params"] if run.config else {}
    t = np.asarray(g["time"])
    h = np.asarray(g["h_w"])
    th_fit = np.asarray(g["contact_angle_fit_deg"])
    th_clf = np.asarray(g["clf_angle_deg"])
    P0 = RiseParams(**{k: cfg[k] for k in ("height", "gap", "sigma", "rho_w", "rho_n", "mu_w", "mu_n", "g") if k in cfg})
    theta0 = float(cfg.get("theta0", 45.0))
    P0 = RiseParams(**{**P0.__dict__, "theta0_deg": theta0})
    h0 = float(h[0])
    tc, U, _ = windowed(t, h, window)
    ok_fit = th_fit > 0
    _, _, th_w = windowed(t[ok_fit], th_fit[ok_fit], window)
    _, _, th_c = windowed(t, th_clf, window)
    n = min(len(tc), len(th_w), len(th_c))
    tc, U, th_w, th_c = tc[:n], U[:n], th_w[:n], th_c[:n]
    use = tc > skip  # leave out the start-up transient
    xi_fit = fit_friction(U[use], th_w[use], theta0, P0.sigma) if use.sum() >= 2 else float("nan")
    xi_clf = fit_friction(U[use], th_c[use], theta0, P0.sigma) if use.sum() >= 2 else float("nan")
    t_end = float(t[-1])
    models = {}
    for label, xi in (("xi_kunz", 0.041), ("xi_fit", xi_fit)):
        if np.isfinite(xi) and xi > 0:
            P = RiseParams(**{**P0.__dict__, "xi": float(xi)})
            mt, mh, mU, mth = solve(P, h0, max(t_end, 1e-6))
            models[label] = (float(xi), mt, mh)
    fig, axes = new_figure(1, 2, width=10, height=4)
    ax = axes[0]
    ax[0].plot(U[use], th_w[use], "o", ms=3, label="SPH, apparent angle (meniscus fit)")
    ax[0].plot(U[use], th_c[use], "s", ms=3, mfc="none", label="SPH, CLF contact-line estimate")
    uu = np.linspace(min(0.0, U.min()) if U.size else 0.0, max(U.max(), 1e-3) if U.size else 0.05, 50)
    c0 = np.cos(np.radians(theta0))
    for xi, style, lab in ((0.041, "k--", "Blake-Haynes, xi = 0.041 Pa s (Kunz)"),
                           (xi_fit, "r-", f"Blake-Haynes, xi = {xi_fit:.3g} Pa s (fit, apparent)")):
        if np.isfinite(xi) and xi > 0:
            ax[0].plot(uu, np.degrees(np.arccos(np.clip(c0 - xi * uu / P0.sigma, -1, 1))), style, label=lab)
    label_axis(ax[0], x=("contact-line velocity U = dh_w/dt", "m/s"), y=("dynamic contact angle", "deg"))
    ax[0].legend(fontsize=7)
    ax[1].plot(t, h * 1e3, "b-", label="SPH")
    for label, (xi, mt, mh) in models.items():
        ax[1].plot(mt, mh * 1e3, "k--" if label == "xi_kunz" else "r-", label=f"reduced model, xi = {xi:.3g} Pa s")
    ax[1].axhline(P0.h_eq * 1e3, color="0.6", lw=0.8, label="h_eq")
    label_axis(ax[1], x=("simulated time t", "s"), y=("mean wetting level h_w", "mm"))
    ax[1].legend(fontsize=7)
    out_prefix = Path(out_prefix)
    save(fig, out_prefix.with_suffix(".png"))
    summary = read_summary(Path(run_dir) / "summary.json") if (Path(run_dir) / "summary.json").exists() else {}
    res = {"run_dir": str(run_dir), "t_end": t_end, "h_w_start": h0, "h_w_end": float(h[-1]), "h_eq": P0.h_eq,
           "xi_fit_apparent_Pa_s": xi_fit, "xi_fit_clf_estimate_Pa_s": xi_clf,
           "U_max": float(U.max()) if U.size else 0.0,
           "reduced_model_h_at_t_end": {k: float(v[2][-1]) for k, v in models.items()},
           "wall_time_s": summary.get("wall_time_s"), "steps": summary.get("steps"),
           "particles": summary.get("particles"), "status": summary.get("status")}
    out_prefix.with_suffix(".json").write_text(json.dumps(res, indent=2))
    return res


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m porescale.analysis.capillary_rise_report",
                                 description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", help="folder of a capillary_rise run (with run.h5)")
    ap.add_argument("out_prefix", nargs="?", default=None,
                    help="writes OUT_PREFIX.png and OUT_PREFIX.json (default: RUN_DIR/capillary_rise_report)")
    ap.add_argument("--window", type=float, default=0.005,
                    help="length of the sliding window of the velocity fit [s] (default 0.005)")
    ap.add_argument("--skip", type=float, default=0.005,
                    help="start-up transient left out of the friction fit [s] (default 0.005)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    run_dir = Path(args.run_dir)
    if run_dir.is_file() and run_dir.suffix == ".h5":
        run_dir = run_dir.parent
    if not (run_dir / "run.h5").is_file():
        print(f"error: {args.run_dir}: no run.h5 (a run folder made by porescale run)", file=sys.stderr)
        return 2
    for name, v in (("--window", args.window), ("--skip", args.skip)):
        if not (v >= 0.0) or (name == "--window" and v == 0.0):
            print(f"error: {name} {v}: must be {'> 0' if name == '--window' else '>= 0'} (seconds)", file=sys.stderr)
            return 2
    prefix = Path(args.out_prefix) if args.out_prefix else run_dir / "capillary_rise_report"
    try:
        res = report(run_dir, prefix, args.window, args.skip)
    except KeyError as exc:
        print(f"error: {args.run_dir}: not a capillary_rise run (no diagnostic or parameter {exc})", file=sys.stderr)
        return 2
    print(json.dumps(res, indent=2))
    print(f"wrote {prefix.with_suffix('.png')}, {prefix.with_suffix('.json')}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
