"""The reference micro-model geometry (docs/validation/31-micromodel-geometry.md): its statistics,
the search that chose it, and the files it ships as.

    NUMBA_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python studies/micromodel_reference.py            # the table
    NUMBA_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python studies/micromodel_reference.py --search   # the search
    NUMBA_NUM_THREADS=1 PYTHONPATH=. .venv/bin/python studies/micromodel_reference.py --write    # search + files

* the table: the statistics of the seed-3 stand-in (``random_micromodel`` defaults, the geometry
  of ``configs/kunz2015/dynamic_drainage.yaml``) and of the shipped ``kunz2015_reference`` layout,
  side by side (about 10 s);
* ``--search``: every candidate of the grid (``GRID``: porosity x pillar radius range x seed at
  min_throat = 80 um) with its statistics, whether it meets the targets (``TARGETS``) and which
  one is chosen: of those that meet them, the one with the mean pore diameter nearest 160 um,
  the first in grid order on a tie (about 2 min on one core);
* ``--write``: the search, then the chosen layout written to
  ``porescale/micromodel/data/kunz2015_reference.json`` (with every argument of its
  ``random_micromodel`` call), its mask
  (``MicroModel.write_png`` at ``PIXEL``) and previews of both geometries (``porescale geometry
  micromodel --png``) under ``docs/validation/micromodel/``.

Statistics (``stats``): pore bodies from ``MicroModel.pore_diameters`` at ``PIXEL`` = 2.5 um (maximal
inscribed disks of the distance transform, ``porescale.micromodel.pores``), throats from
``MicroModel.throat_widths`` (exact gaps of the pillar-pillar Delaunay edges and the pillar-wall
throats, ``porescale.micromodel.throats``).
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: pixel of the pore-diameter images [m]; 32 pixels across the narrowest (80 um) throat
PIXEL = 2.5e-6
#: Kunz et al. (2015): mean pore diameter 160 um (Sect. 2.1), channel widths 80 ... 500 um (Sect. 4.2.1)
TARGETS = {"pore_mean": 160e-6, "pore_rel_tol": 0.05, "throat_min": 80e-6, "throat_max": 500e-6}
#: the candidates: porosity x (radius_min, radius_max) x seed, all at min_throat = 80 um in the
#: paper's 2.5 mm x 1 mm void (the stand-in's porosity 0.6 is too dense for 80 um throats,
#: docs/validation/30-drainage.md; at 0.65 none of these can be separated either)
GRID = {"porosity": (0.65, 0.675, 0.7, 0.725, 0.75),
        "radii": ((40e-6, 120e-6), (50e-6, 100e-6), (50e-6, 120e-6), (60e-6, 120e-6)),
        "seed": tuple(range(5)), "min_throat": 80e-6}
#: Kunz's fluids, depth and the dynamic drainage's pressure difference (Sect. 4.2): the throats
#: closed at DP are those narrower than 71.9 um
SIGMA, THETA0, DEPTH, DP = 0.055, 45.0, 100e-6, 1.86e3
NAME = "kunz2015_reference"
JSON_OUT = ROOT / "porescale" / "micromodel" / "data" / f"{NAME}.json"
FIG_DIR = ROOT / "docs" / "validation" / "micromodel"
DESCRIPTION = ("Reference micro-model for Kunz et al. (2015) Sect. 2.1/4.2: a random-pillar layout in the "
               "2.5 mm x 1 mm void whose mean pore diameter is 160 um (+-5 %) and whose throats are 80 ... 500 um "
               "(the paper's Fig. 1 layout is not published); made by studies/micromodel_reference.py --write; "
               "statistics in docs/validation/31-micromodel-geometry.md. Lengths in metres.")


def stats(mm) -> dict[str, float]:
    """The numbers of the table: pillars (radius range), porosity, pore diameters (mean, median,
    count) at PIXEL, throat widths (min, median, mean, max, count, how many below
    TARGETS['throat_min'], how many closed at DP: Eq. 29-30 entry pressure
    sigma cos(theta0) (2/b + 2/a) above DP)."""
    s = mm.stats(PIXEL)
    t = mm.throat_widths()
    s["radius_min"], s["radius_max"] = float(mm.radii.min()), float(mm.radii.max())
    s["throats_below_min"] = float(np.sum(t < TARGETS["throat_min"]))
    entry = SIGMA * math.cos(math.radians(THETA0)) * (2.0 / t + 2.0 / DEPTH)
    s["throats_closed"] = float(np.sum(entry > DP))
    return s


def meets_targets(s: dict[str, float]) -> bool:
    pore_ok = abs(s["pore_diameter_mean"] / TARGETS["pore_mean"] - 1.0) <= TARGETS["pore_rel_tol"]
    return pore_ok and s["throat_min"] >= TARGETS["throat_min"] and s["throat_max"] <= TARGETS["throat_max"]


def candidates():
    """(generator keyword arguments) of every grid point, in grid order."""
    for phi, (r0, r1), seed in itertools.product(GRID["porosity"], GRID["radii"], GRID["seed"]):
        yield {"seed": seed, "porosity": phi, "radius_min": r0, "radius_max": r1, "min_throat": GRID["min_throat"]}


def search(verbose: bool = True):
    """Run the grid; returns (chosen kwargs, its model, its stats) or None."""
    from porescale.errors import ConfigError
    from porescale.micromodel import random_micromodel

    best = None
    if verbose:
        print("| porosity | radii [um] | seed | pillars | pore mean / median [um] | throat min / median / mean / "
              "max [um] | meets |")
        print("|---|---|---|---|---|---|---|")
    for kw in candidates():
        tag = f"| {kw['porosity']:.3f} | {kw['radius_min'] * 1e6:.0f}-{kw['radius_max'] * 1e6:.0f} | {kw['seed']} |"
        try:
            mm = random_micromodel(**kw)
        except ConfigError:
            if verbose:
                print(f"{tag} - | not separable | | no |", flush=True)
            continue
        s = stats(mm)
        ok = meets_targets(s)
        if verbose:
            print(f"{tag} {mm.n_pillars} | {s['pore_diameter_mean'] * 1e6:.1f} / {s['pore_diameter_median'] * 1e6:.1f} "
                  f"| {s['throat_min'] * 1e6:.0f} / {s['throat_median'] * 1e6:.0f} / {s['throat_mean'] * 1e6:.0f} / "
                  f"{s['throat_max'] * 1e6:.0f} | {'yes' if ok else 'no'} |", flush=True)
        if ok:
            miss = abs(s["pore_diameter_mean"] - TARGETS["pore_mean"])
            if best is None or miss < best[0]:
                best = (miss, kw, mm, s)
    if best is None:
        return None
    if verbose:
        print(f"chosen: {best[1]}")
    return best[1:]


def table(rows: dict[str, dict[str, float]]) -> str:
    um = 1e6
    spec = [("pillars", "pillars", lambda v: f"{v:.0f}"),
            ("pillar radius min [um]", "radius_min", lambda v: f"{v * um:.1f}"),
            ("pillar radius max [um]", "radius_max", lambda v: f"{v * um:.1f}"),
            ("porosity", "porosity", lambda v: f"{v:.4f}"),
            ("pore bodies", "pores", lambda v: f"{v:.0f}"),
            ("pore diameter mean [um]", "pore_diameter_mean", lambda v: f"{v * um:.1f}"),
            ("pore diameter median [um]", "pore_diameter_median", lambda v: f"{v * um:.1f}"),
            ("throats", "throats", lambda v: f"{v:.0f}"),
            ("throat width min [um]", "throat_min", lambda v: f"{v * um:.1f}"),
            ("throat width median [um]", "throat_median", lambda v: f"{v * um:.1f}"),
            ("throat width mean [um]", "throat_mean", lambda v: f"{v * um:.1f}"),
            ("throat width max [um]", "throat_max", lambda v: f"{v * um:.1f}"),
            ("throats below 80 um", "throats_below_min", lambda v: f"{v:.0f}"),
            ("throats closed at 1.86 kPa", "throats_closed", lambda v: f"{v:.0f}")]
    names = list(rows)
    out = ["| | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for label, key, fmt in spec:
        out.append(f"| {label} | " + " | ".join(fmt(rows[n][key]) for n in names) + " |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--search", action="store_true", help="run the candidate grid")
    ap.add_argument("--write", action="store_true", help="run the grid and write the chosen layout and figures")
    args = ap.parse_args(argv)
    from porescale.micromodel import load_layout, random_micromodel, resolve_layout, write_layout

    if args.search or args.write:
        found = search()
        if found is None:
            print("no candidate meets the targets")
            return 1
        if args.write:
            from porescale.geometry_cli import write_preview

            kw, mm, s = found
            write_layout(mm, JSON_OUT, name=NAME, description=DESCRIPTION)
            mm = load_layout(JSON_OUT)
            mm.write_png(FIG_DIR / f"{NAME}_mask.png", PIXEL)
            write_preview(mm, FIG_DIR / f"{NAME}.png", PIXEL, title=NAME, stats=s)
            old = random_micromodel(seed=3)
            write_preview(old, FIG_DIR / "seed3_standin.png", PIXEL, title="random pillars, seed 3 (stand-in)",
                          stats=stats(old))
            print(f"wrote: {JSON_OUT.relative_to(ROOT)}, {FIG_DIR.relative_to(ROOT)}/{{{NAME}_mask,{NAME},"
                  f"seed3_standin}}.png")
        return 0
    ref = load_layout(resolve_layout(NAME))
    rows = {"seed-3 stand-in": stats(random_micromodel(seed=3)), NAME: stats(ref)}
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
