import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: the test files that run longest (minutes each), collected first so that the workers of
#: ``pytest -n auto --dist loadfile`` start on them and the short files fill in around them
LONGEST_FIRST = ("test_tutorial.py", "test_throat_entry_pressure.py", "test_capillary_wave.py",
                 "test_spurious_currents.py", "test_taylor_green.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: the rest keep their order


def run_cli(args, cwd=None, extra_path=(), timeout=300):
    """Run ``python -m porescale ARGS`` in a subprocess; returns CompletedProcess."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([*map(str, extra_path), str(ROOT), env.get("PYTHONPATH", "")])
    return subprocess.run([sys.executable, "-m", "porescale", *args], cwd=cwd or ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def demo_config():
    return ROOT / "configs" / "demo" / "rotating_disk.yaml"
