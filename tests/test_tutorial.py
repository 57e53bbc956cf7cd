"""docs/tutorial.md, run as written.

Every shell command of the tutorial's ```bash blocks (the lines that start with ``porescale`` or
``python``, ``.venv/bin/`` before them allowed, a trailing backslash continuing a line) and every
```python block run in the order of the document, each of them must exit 0.  They run in a fresh
working folder that holds a link to the checkout's ``configs/`` (the tutorial runs from the
repository root and writes everything under ``out/tutorial/``), with this interpreter's ``bin/``
first on PATH (so ``porescale`` and ``python`` are the ones under test).

A python block that needs pandas (``diagnostics_frame`` or ``import pandas``) is skipped when pandas
is not installed (``porescale[test]`` does not pull it); the tutorial says so next to the block.
At the tutorial's coarse settings the whole test takes 1-2 min on two cores (numba cache warm).
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
BIN = Path(sys.executable).parent

_FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.M | re.S)
_COMMAND = re.compile(r"^(\.venv/bin/)?(porescale|python)(\s|$)")


def tutorial_steps(text: str) -> list[tuple[str, str]]:
    """The steps of the tutorial in order: ("bash", one command) and ("python", one block)."""
    steps: list[tuple[str, str]] = []
    for m in _FENCE.finditer(text):
        lang, body = m.group(1), m.group(2)
        if lang == "python":
            steps.append(("python", body))
        elif lang in ("bash", "sh", "shell"):
            for line in re.sub(r"\\\n\s*", " ", body).splitlines():
                line = line.strip()
                if _COMMAND.match(line):
                    steps.append(("bash", line))
    return steps


def _needs_pandas(code: str) -> bool:
    return "diagnostics_frame" in code or re.search(r"^\s*(import|from)\s+pandas\b", code, re.M) is not None


STEPS = tutorial_steps(TUTORIAL.read_text())


def test_tutorial_has_the_steps_it_promises():
    """The tutorial's commands cover the path from the image to the comparison, and every config or
    matrix they name exists (fast: nothing runs)."""
    commands = [s for kind, s in STEPS if kind == "bash"]
    blocks = [s for kind, s in STEPS if kind == "python"]
    joined = "\n".join(commands)
    for want in ("porescale plugins --kind surface_tension", "porescale geometry micromodel --from-png",
                 "porescale run configs/tutorial/", "porescale report drainage", "porescale snapshots",
                 "porescale export", "porescale compare configs/tutorial/"):
        assert want in joined, f"no command with {want!r} in {TUTORIAL}"
    assert any("imsave" in b for b in blocks), "no python block writes the micro-model image"
    assert any("open_run" in b and not _needs_pandas(b) for b in blocks), "no notebook block without pandas"
    assert any(_needs_pandas(b) for b in blocks), "no pandas block"
    for path in re.findall(r"configs/tutorial/[\w./-]+\.yaml", TUTORIAL.read_text()):
        assert (ROOT / path).is_file(), path
    # the run command carries the coarse, one-thread settings that keep the test short
    assert all("--threads 1" in c for c in commands if c.startswith("porescale run"))


def test_tutorial_configs_load():
    """The tutorial's matrix expands to two runs over the installed surface-tension models, and the
    image config validates (its image is made by the tutorial, so the geometry is not built here)."""
    from porescale.compare.matrix import load_matrix
    from porescale.config import load_config
    from porescale.registry import get_registry

    m = load_matrix(ROOT / "configs" / "tutorial" / "surface_tension_throat.yaml")
    models = [s.overrides for s in m.runs]
    assert len(m.runs) == 2 and m.metrics == ["p_c_rel_error"], models
    assert {"csf", "hu_adams"} <= set(get_registry().names("surface_tension"))
    r = load_config(ROOT / "configs" / "tutorial" / "image_drainage.yaml")
    assert r.config.scene.name == "micromodel_drainage" and r.scene_params.geometry == "image"
    assert r.scene_params.image == "out/tutorial/my_model.png"


def test_tutorial_runs_as_written(tmp_path):
    """Every command and python block of docs/tutorial.md, in order, exits 0; the files the
    tutorial tells the reader to open exist afterwards."""
    assert len(STEPS) >= 10
    (tmp_path / "configs").symlink_to(ROOT / "configs", target_is_directory=True)
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}", MPLBACKEND="Agg",
               PORESCALE_TRACEBACK="1")
    env.pop("PYTHONPATH", None)
    have_pandas = importlib.util.find_spec("pandas") is not None
    skipped = []
    for i, (kind, step) in enumerate(STEPS):
        if kind == "python":
            if _needs_pandas(step) and not have_pandas:
                skipped.append(i)
                continue
            script = tmp_path / f"tutorial_block_{i}.py"
            script.write_text(step)
            argv = [sys.executable, str(script)]
        else:
            cmd = re.sub(r"^\.venv/bin/", f"{BIN}/", step)
            argv = ["bash", "-c", cmd]
        r = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, (f"tutorial step {i} ({kind}) exited {r.returncode}:\n{step}\n"
                                   f"--- stdout\n{r.stdout[-3000:]}\n--- stderr\n{r.stderr[-3000:]}")
    out = tmp_path / "out" / "tutorial"
    for f in ("my_model.png", "drainage/run.h5", "drainage/run.xdmf", "drainage/drainage_report.csv",
              "drainage/drainage_report.png", "drainage/phase_snapshots.png", "drainage/vtk/run.pvd",
              "compare/results.csv", "compare/results.md"):
        assert (out / f).is_file(), f
    rows = (out / "compare" / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and all(",ok," in row for row in rows[1:]), rows
    if skipped:
        warnings.warn(f"docs/tutorial.md: python block(s) {skipped} not run: pandas is not installed")
