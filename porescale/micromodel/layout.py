"""Pillar layouts as files: :func:`write_layout`, :func:`load_layout`, and the layouts that ship with
porescale (``porescale/micromodel/data/<name>.json``: :func:`shipped_layouts`,
:func:`resolve_layout`).

The file is JSON, every length in metres::

    {"name": "...", "description": "...",
     "length": 2.5e-3, "width": 1.0e-3,
     "generator": {"function": "random_micromodel", "seed": 0, "porosity": 0.7, ...},
     "pillars": [[x, y, r], ...]}

x is measured from the start of the porous part, y from the bottom wall (as the ``pillars`` list of
the ``micromodel_drainage`` scene).  ``generator`` (optional, may be null) records the keyword
arguments of :func:`porescale.micromodel.random_micromodel` that made the layout (``MicroModel.generator``,
``function`` naming the generator), so that it can be regenerated; ``name`` and ``description`` are optional text.  Numbers are written with ``repr``, so
a written layout reads back bit for bit.

Shipped layouts:

* ``kunz2015_reference``: the reference micro-model with the statistics Kunz et al. (2015) quote
  (mean pore diameter 160 um, channel widths 80 ... 500 um); docs/validation/31-micromodel-geometry.md.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from porescale.micromodel.errors import GeometryError
from porescale.micromodel.model import MicroModel

#: the folder of the layouts that ship with porescale (package data)
DATA_DIR = Path(__file__).resolve().parent / "data"


def shipped_layouts() -> list[str]:
    """Names of the shipped layouts (the stems of ``data/*.json``), sorted."""
    return sorted(p.stem for p in DATA_DIR.glob("*.json"))


def resolve_layout(value: str, field: str = "pillars_file") -> Path:
    """The file a ``pillars_file`` value names: the path itself when it is a file (a file always
    wins), else the shipped layout of that name; otherwise a :class:`GeometryError` on ``field``."""
    p = Path(str(value))
    if p.is_file():
        return p
    if str(value) in shipped_layouts():
        return DATA_DIR / f"{value}.json"
    raise GeometryError(field, f"{str(value)!r} is not a file, nor the name of a layout shipped with "
                               f"porescale ({', '.join(shipped_layouts()) or 'none'})")


def _positive(doc: dict, key: str, where: str, field: str) -> float:
    v = doc.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0.0):
        raise GeometryError(field, f"{where}: '{key}' must be a positive length [m], not {v!r}")
    return float(v)


def load_layout(path, field: str = "pillars_file") -> MicroModel:
    """The pillar model of a layout file (format in the module docstring).  Every mistake is one
    :class:`GeometryError` on ``field``: no such file, not JSON, a missing or non-positive
    ``length``/``width``, ``pillars`` not a non-empty list of [x, y, r] (finite numbers, r > 0),
    pillars that overlap each other, a wall or an end (``MicroModel.min_gap`` <= 0).  The model's
    ``min_throat`` is its smallest gap, its ``seed`` the generator's (if recorded)."""
    p = Path(path)
    where = str(path)
    if not p.is_file():
        raise GeometryError(field, f"{where!r} is not a file")
    try:
        doc = json.loads(p.read_text())
    except UnicodeDecodeError:
        raise GeometryError(field, f"{where}: not a text (JSON) file") from None
    except json.JSONDecodeError as exc:
        raise GeometryError(field, f"{where}: not JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(doc, dict):
        raise GeometryError(field, f"{where}: the top level must be an object with length, width and pillars")
    length = _positive(doc, "length", where, field)
    width = _positive(doc, "width", where, field)
    rows = doc.get("pillars")
    if not isinstance(rows, list) or not rows:
        raise GeometryError(field, f"{where}: 'pillars' must be a non-empty list of [x, y, r] [m]")
    for k, row in enumerate(rows):
        if not (isinstance(row, list) and len(row) == 3
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row)):
            raise GeometryError(field, f"{where}: pillar {k} is {row!r}, not [x, y, r] of three finite numbers [m]")
        if row[2] <= 0.0:
            raise GeometryError(field, f"{where}: pillar {k}: radius {row[2]!r} m must be positive")
    a = np.asarray(rows, dtype=np.float64)
    gen = doc.get("generator")
    gen = {k: v for k, v in gen.items() if k != "function"} if isinstance(gen, dict) else None
    seed = gen.get("seed") if gen is not None and isinstance(gen.get("seed"), int) else None
    mm = MicroModel(length=length, width=width, centres=a[:, :2], radii=a[:, 2], seed=seed)
    gap = mm.min_gap()
    if not gap > 0.0:
        raise GeometryError(field, f"{where}: pillars overlap each other, a wall or an end of the porous part "
                                   f"(smallest gap {gap:g} m)")
    return MicroModel(length=length, width=width, centres=mm.centres, radii=mm.radii, min_throat=gap, seed=seed,
                      generator=gen)


def write_layout(mm: MicroModel, path, name: str = "", description: str = "") -> Path:
    """Write the pillar model ``mm`` as a layout file (one pillar per line), with its
    ``generator`` (the arguments of :func:`random_micromodel` that made it; null when unknown)."""
    if mm.is_image:
        raise GeometryError("geometry", "a layout file holds pillars, not an image")
    gen = None if mm.generator is None else {"function": "porescale.micromodel.random_micromodel", **mm.generator}
    head = {"name": name, "description": description, "length": float(mm.length), "width": float(mm.width),
            "generator": gen}
    lines = ["{"] + [f"  {json.dumps(k)}: {json.dumps(v)}," for k, v in head.items()] + ['  "pillars": [']
    rows = [json.dumps([float(x), float(y), float(r)]) for (x, y), r in zip(mm.centres, mm.radii)]
    lines += [f"    {row}" + ("," if k + 1 < len(rows) else "") for k, row in enumerate(rows)] + ["  ]", "}"]
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    return out
