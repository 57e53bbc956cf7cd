"""``summary.json`` and the git revision of a run.

----------------
``write_summary`` writes pretty JSON with sorted keys.  numpy scalars and arrays become plain
numbers and (nested) lists, tuples become lists, paths strings.  Non-finite floats are written
as the *strings* ``"NaN"``, ``"Infinity"`` and ``"-Infinity"`` (the file is strict JSON);
``read_summary`` turns exactly these strings back into floats, so a summary round-trips.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np


# ---------------------------------------------------------------------------------------------
# git
# ---------------------------------------------------------------------------------------------
def git_revision(path: str | os.PathLike = ".", dirty: bool = False) -> str | None:
    """The commit hash of ``HEAD`` of the git work tree containing ``path``.

    With ``dirty=True`` ``"-dirty"`` is appended when tracked files have uncommitted changes.
    Returns None when git is missing, ``path`` is not in a repository, the repository has no
    commit yet, or anything else goes wrong; never raises.
    """
    try:
        p = Path(path)
        cwd = p if p.is_dir() else p.parent
        out = subprocess.run(["git", "rev-parse", "--verify", "-q", "HEAD"], cwd=cwd,
                             capture_output=True, text=True, timeout=10)
        rev = out.stdout.strip()
        if out.returncode != 0 or not rev:
            return None
        if dirty:
            st = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=cwd,
                                capture_output=True, text=True, timeout=10)
            if st.returncode == 0 and st.stdout.strip():
                rev += "-dirty"
        return rev
    except Exception:  # noqa: BLE001 - documented: never raises
        return None


# ---------------------------------------------------------------------------------------------
# summary.json
# ---------------------------------------------------------------------------------------------
_NONFINITE_OUT = {"nan": "NaN", "inf": "Infinity", "-inf": "-Infinity"}
_NONFINITE_IN = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def _summary_path(path: str | os.PathLike) -> Path:
    p = Path(path)
    return p if p.suffix.lower() == ".json" else p / "summary.json"


def _to_plain(obj: Any) -> Any:
    """Recursively convert to plain JSON values; non-finite floats become marker strings."""
    if isinstance(obj, np.ndarray):
        return _to_plain(obj.tolist())
    if isinstance(obj, np.generic):
        return _to_plain(obj.item())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else _NONFINITE_OUT[repr(obj)]
    if isinstance(obj, Mapping):
        return {str(k): _to_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        items = sorted(obj) if isinstance(obj, (set, frozenset)) else obj
        return [_to_plain(v) for v in items]
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, complex):
        raise TypeError("complex numbers are not supported in summary.json")
    try:  # other number types (fractions, decimals, ...)
        return _to_plain(float(obj))
    except (TypeError, ValueError):
        raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable") from None


def _from_plain(obj: Any) -> Any:
    if isinstance(obj, str):
        return _NONFINITE_IN.get(obj, obj)
    if isinstance(obj, list):
        return [_from_plain(v) for v in obj]
    if isinstance(obj, dict):
        return {k: _from_plain(v) for k, v in obj.items()}
    return obj


def write_summary(path: str | os.PathLike, summary: Mapping[str, Any]) -> Path:
    """Write ``summary`` as pretty JSON (indent 2, sorted keys) and return the file written.

    ``path`` ending in ``.json`` is the file itself; anything else is a directory (created if
    needed) that receives ``summary.json``.  NaN/inf are written as the strings ``"NaN"``,
    ``"Infinity"``, ``"-Infinity"``; the file is replaced atomically.
    """
    target = _summary_path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(_to_plain(dict(summary)), indent=2, sort_keys=True, allow_nan=False)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(text + "\n", encoding="utf-8")
    os.replace(tmp, target)
    return target


def read_summary(path: str | os.PathLike) -> dict:
    """Read a summary written by :func:`write_summary` (``"NaN"``/``"Infinity"`` -> floats)."""
    with open(_summary_path(path), encoding="utf-8") as fh:
        return _from_plain(json.load(fh))
