"""Which throats of a pillar micro-model the non-wetting phase holds, against their entry
pressures (Kunz Eq. 29-30).

    python -m porescale.analysis.throat_occupancy OUT_DIR [--snapshot K] [--dp PA] [--json FILE]
    python -m porescale.analysis.throat_occupancy --config CONFIG [--set KEY=VALUE ...]   (no run)

For every throat (``MicroModel.throat_segments``: the segment between two pillar surfaces, or a
pillar and a wall) it reports the width b, the entry pressure

    p_e = sigma cos(theta0) (2 / b + 2 / a)        (Eq. 29-30, a the depth of the vertical term)

and the non-wetting fraction of the fluid particles within one spacing of the segment in the
snapshot (the last one unless ``--snapshot``).  A throat counts as invaded when that fraction
exceeds one half.  Against a pressure difference dp (the largest p_in - p_out of the run, unless
``--dp``), a throat with
p_e < dp is one the invasion may pass; whether it did also depends on whether the front reached
it (invasion percolation), so the table is a check to read, not a pass/fail.  The last line
counts the invaded throats.

With ``--config`` (no run needed) it prints the throats and entry pressures of a config's
geometry against the config's dp: the check to make before a run, that the throats meant to open
have p_e < dp (``entry_pressures``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def _distance_to_segment(points: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """(n,) distance of each point to one segment (x_a, y_a, x_b, y_b, ...)."""
    a, b = seg[0:2], seg[2:4]
    ab = b - a
    t = np.clip((points - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def throat_state(positions: np.ndarray, phase: np.ndarray, seg: np.ndarray, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """(non-wetting fraction, particle count) of the fluid particles within ``dx`` of each throat
    segment (nan fraction where none is).  Each segment looks only at the particles of a disk
    around its midpoint (a k-d tree), so memory stays O(particles), not O(particles x throats)."""
    from scipy.spatial import cKDTree

    from porescale.particles import Phase

    pos = np.asarray(positions)
    ph = np.asarray(phase)
    fluid = ph != int(Phase.SOLID)
    pts = pos[fluid]
    nonwet = ph[fluid] == int(Phase.NONWETTING)
    seg = np.asarray(seg, dtype=float)
    mid = 0.5 * (seg[:, 0:2] + seg[:, 2:4])
    reach = 0.5 * np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) + dx
    tree = cKDTree(pts)
    count = np.zeros(len(seg), dtype=np.int64)
    n_nonwet = np.zeros(len(seg), dtype=np.int64)
    for k, cand in enumerate(tree.query_ball_point(mid, reach * (1.0 + 1e-12))):
        cand = np.asarray(cand, dtype=np.int64)
        near = cand[_distance_to_segment(pts[cand], seg[k]) <= dx]
        count[k] = near.size
        n_nonwet[k] = np.count_nonzero(nonwet[near])
    frac = np.where(count > 0, n_nonwet / np.maximum(count, 1), np.nan)
    return frac, count


def drainage_scene(resolved, where: str = "config"):
    """(scene, depth) of a resolved micro-model drainage config: the scene object (its geometry
    only, nothing is built) and the depth a of Eq. 29-30 from the selected dimension-reduction
    terms (their declared ``cell_depth`` / ``pressure_jump``; None without a vertical term)."""
    from porescale.builtin.scenes.micromodel import MicromodelDrainage
    from porescale.registry import get_registry

    registry = get_registry()
    scene = registry.get("scene", resolved.config.scene.name)(resolved.scene_params)
    if not isinstance(scene, MicromodelDrainage):
        raise SystemExit(f"error: {where}: scene {resolved.config.scene.name!r} is not a micro-model drainage "
                         f"(no pillar throats)")
    terms = [registry.get(kind, name)(resolved.model_params[name])
             for _, kind, name in resolved.config.selected_models() if kind == "dimension_reduction"]
    return scene, scene.vertical_depth(terms)


def entry_pressures(config, overrides: list[str] | None = None) -> dict:
    """The throats of a config's pillar geometry with their Eq. 29-30 entry pressures against the
    config's dp, without a run: {"dp_Pa", "depth_m", "throats": [{x_mid_mm, y_mid_mm, width_um,
    entry_pressure_Pa, passable_at_dp}, ...] (narrowest first)}.  ``config`` is a path or a
    resolved config (``porescale.config.load_config``)."""
    from porescale.config import load_config

    is_path = isinstance(config, (str, Path))
    resolved = load_config(config, overrides) if is_path else config
    scene, depth = drainage_scene(resolved, str(config) if is_path else "config")
    seg = scene.throat_segments()
    pe = scene.entry_pressures(seg[:, 4], depth)
    dp = float(resolved.scene_params.dp)
    rows = [{"x_mid_mm": float(0.5 * (seg[i, 0] + seg[i, 2]) * 1e3),
             "y_mid_mm": float(0.5 * (seg[i, 1] + seg[i, 3]) * 1e3),
             "width_um": float(seg[i, 4] * 1e6), "entry_pressure_Pa": float(pe[i]),
             "passable_at_dp": bool(pe[i] < dp)} for i in np.argsort(seg[:, 4])]
    return {"dp_Pa": dp, "depth_m": depth, "throats": rows}


def occupancy(out_dir: str | Path, snapshot: int | None = None, dp: float | None = None, run=None) -> dict:
    """The throat table of snapshot ``snapshot`` (default the last; negative from the end) of the
    run in ``out_dir`` (or of ``run``, an open ``porescale.io.Run`` of it)."""
    from porescale.config import load_config

    out_dir = Path(out_dir)
    if run is None:
        from porescale.io import open_run

        with open_run(out_dir / "run.h5") as opened:
            return occupancy(out_dir, snapshot, dp, run=opened)
    resolved = load_config(raw=run.config)
    scene_params = resolved.scene_params
    scene, depth = drainage_scene(resolved, str(out_dir))
    seg = scene.throat_segments()
    k = len(run.snapshots) - 1 if snapshot is None else snapshot % len(run.snapshots)
    s = run.snapshots[k]
    dx = float(resolved.config.resolution.dx) if resolved.config.resolution.dx else scene.default_dx()
    frac, count = throat_state(s["position"], s["phase"], seg, dx)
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


def _print_config_table(r: dict, config) -> None:
    print(f"{config}: dp = {r['dp_Pa']:.0f} Pa, depth a = "
          + (f"{r['depth_m'] * 1e6:.0f} um" if r["depth_m"] else "none (in-plane term only)"))
    print("| throat mid (mm) | width (um) | p_e, Eq. 29-30 (Pa) | p_e < dp |")
    print("|---|---|---|---|")
    for t in r["throats"]:
        print(f"| ({t['x_mid_mm']:.3f}, {t['y_mid_mm']:.3f}) | {t['width_um']:.0f} | {t['entry_pressure_Pa']:.0f} | "
              f"{'yes' if t['passable_at_dp'] else 'no'} |")
    n = sum(t["passable_at_dp"] for t in r["throats"])
    print(f"passable at dp: {n} of {len(r['throats'])} throats")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir", nargs="?", default=None, help="run folder (with run.h5)")
    ap.add_argument("--snapshot", type=int, default=None, help="snapshot index (negative from the end; default "
                                                               "the last)")
    ap.add_argument("--dp", type=float, default=None, help="pressure difference to compare with [Pa]")
    ap.add_argument("--json", type=Path, default=None, help="also write the table as JSON")
    ap.add_argument("--config", default=None, help="no run: the throats and entry pressures of this config")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config value (with --config)")
    args = ap.parse_args(argv)
    if (args.out_dir is None) == (args.config is None):
        ap.error("give a run folder OUT_DIR or --config CONFIG (one of them)")
    if args.config is not None:
        from porescale.errors import ConfigError

        try:
            r = entry_pressures(args.config, args.overrides)
        except ConfigError as exc:
            for line in exc.lines:
                print(f"error: {line}", file=sys.stderr)
            return 2
        _print_config_table(r, args.config)
    else:
        r = occupancy(args.out_dir, args.snapshot, args.dp)
        print(f"{r['run']}: snapshot {r['snapshot']} (step {r['step']}, t = {r['time_s'] * 1e3:.3f} ms), "
              f"dp = {r['dp_Pa']:.0f} Pa")
        print("| throat mid (mm) | width (um) | p_e, Eq. 29-30 (Pa) | p_e < dp | particles | non-wetting | invaded |")
        print("|---|---|---|---|---|---|---|")
        for t in r["throats"]:
            print(f"| ({t['x_mid_mm']:.3f}, {t['y_mid_mm']:.3f}) | {t['width_um']:.0f} | "
                  f"{t['entry_pressure_Pa']:.0f} | {'yes' if t['passable_at_dp'] else 'no'} | {t['particles']} | "
                  f"{t['nonwetting_fraction']:.2f} | {'yes' if t['invaded'] else 'no'} |")
        n = sum(t["invaded"] for t in r["throats"])
        n_above = sum(t["invaded"] and not t["passable_at_dp"] for t in r["throats"])
        print(f"invaded: {n} of {len(r['throats'])} throats ({n_above} with p_e >= dp)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(r, indent=1) + "\n")
        print(f"wrote: {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
