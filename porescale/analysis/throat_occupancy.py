"""Which throats of a pillar micro-model the non-wetting phase holds, against their entry
pressures (Kunz Eq. 29-30).

    python -m porescale.analysis.throat_occupancy OUT_DIR [--snapshot K] [--dp PA] [--json FILE]

For every throat (``MicroModel.throat_segments``: the segment between two pillar surfaces, or a
pillar and a wall) it reports the width b, the entry pressure

    p_e = sigma cos(theta0) (2 / b + 2 / a)        (Eq. 29-30, a the depth of the vertical term)

and the non-wetting fraction of the fluid particles within one spacing of the segment in the
snapshot (the last one unless ``--snapshot``).  A throat counts as invaded when that fraction
exceeds one half.  Against a pressure difference dp (the largest p_in - p_out of the run, unless
``--dp``), a throat with
p_e < dp is one the invasion may pass; whether it did also depends on whether the front reached
it (invasion percolation), so the table is a check to read, not a pass/fail.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def _distance_to_segments(points: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """(n, m) distance of each point to each segment (x_a, y_a, x_b, y_b, ...)."""
    a = seg[None, :, 0:2]
    b = seg[None, :, 2:4]
    p = points[:, None, :]
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-300), 0.0, 1.0)
    q = a + t[..., None] * ab
    return np.linalg.norm(p - q, axis=2)


def throat_state(positions: np.ndarray, phase: np.ndarray, seg: np.ndarray, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """(non-wetting fraction, particle count) of the fluid particles within ``dx`` of each throat
    segment (nan fraction where none is)."""
    from porescale.particles import Phase

    pos = np.asarray(positions)
    ph = np.asarray(phase)
    fluid = ph != int(Phase.SOLID)
    near = _distance_to_segments(pos[fluid], seg) <= dx
    nonwet = (ph[fluid] == int(Phase.NONWETTING))[:, None]
    count = near.sum(axis=0)
    frac = np.where(count > 0, (near & nonwet).sum(axis=0) / np.maximum(count, 1), np.nan)
    return frac, count


def occupancy(out_dir: str | Path, snapshot: int | None = None, dp: float | None = None) -> dict:
    from porescale.builtin.scenes.micromodel import MicromodelDrainage
    from porescale.config import load_config
    from porescale.io import open_run
    from porescale.registry import get_registry

    out_dir = Path(out_dir)
    run = open_run(out_dir / "run.h5")
    registry = get_registry()
    resolved = load_config(raw=run.config)
    scene_params = resolved.scene_params
    scene = registry.get("scene", resolved.config.scene.name)(scene_params)  # its geometry only
    if not isinstance(scene, MicromodelDrainage):
        raise SystemExit(f"error: {out_dir}: scene {resolved.config.scene.name!r} is not a micro-model drainage "
                         f"(no pillar throats)")
    # the run's dimension-reduction terms (their declared cell_depth / pressure_jump give the depth a)
    terms = [registry.get(kind, name)(resolved.model_params[name])
             for _, kind, name in resolved.config.selected_models() if kind == "dimension_reduction"]
    seg = scene.throat_segments()
    k = len(run.snapshots) - 1 if snapshot is None else snapshot
    s = run.snapshots[k]
    dx = float(resolved.config.resolution.dx) if resolved.config.resolution.dx else scene.default_dx()
    frac, count = throat_state(s["position"], s["phase"], seg, dx)
    depth = scene.vertical_depth(terms)
    b = seg[:, 4]
    pe = scene.entry_pressures(b, depth)
    if dp is None:  # the largest drive of the run (a controller may have changed p_in), else the scene's
        d = run.diagnostics
        dp = float(np.nanmax(d["p_in"] - d["p_out"])) if "p_in" in d and len(d["p_in"]) else float(scene_params.dp)
    rows = []
    for i in np.argsort(b):
        rows.append({"x_mid_mm": float(0.5 * (seg[i, 0] + seg[i, 2]) * 1e3),
                     "y_mid_mm": float(0.5 * (seg[i, 1] + seg[i, 3]) * 1e3),
                     "width_um": float(b[i] * 1e6), "entry_pressure_Pa": float(pe[i]),
                     "particles": int(count[i]), "nonwetting_fraction": float(frac[i]),
                     "invaded": bool(frac[i] > 0.5), "passable_at_dp": bool(pe[i] < dp)})
    return {"run": str(out_dir), "snapshot": int(k), "step": int(s.step), "time_s": float(s.time), "dp_Pa": dp,
            "depth_m": depth, "throats": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--snapshot", type=int, default=None)
    ap.add_argument("--dp", type=float, default=None, help="pressure difference to compare with [Pa]")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    r = occupancy(args.out_dir, args.snapshot, args.dp)
    print(f"{r['run']}: snapshot {r['snapshot']} (step {r['step']}, t = {r['time_s'] * 1e3:.3f} ms), "
          f"dp = {r['dp_Pa']:.0f} Pa")
    print("| throat mid (mm) | width (um) | p_e, Eq. 29-30 (Pa) | p_e < dp | particles | non-wetting | invaded |")
    print("|---|---|---|---|---|---|---|")
    for t in r["throats"]:
        print(f"| ({t['x_mid_mm']:.3f}, {t['y_mid_mm']:.3f}) | {t['width_um']:.0f} | {t['entry_pressure_Pa']:.0f} | "
              f"{'yes' if t['passable_at_dp'] else 'no'} | {t['particles']} | {t['nonwetting_fraction']:.2f} | "
              f"{'yes' if t['invaded'] else 'no'} |")
    if args.json:
        args.json.write_text(json.dumps(r, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
