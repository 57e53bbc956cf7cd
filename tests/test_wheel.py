"""porescale as an installed package: the wheel, the example configs inside it, and what a new user
runs first.

The last test builds the sdist and the wheel from it (what ``python -m build`` does, without build
isolation so that it needs no network), installs the wheel without its dependencies into a fresh
virtual environment and makes the dependencies importable there by a ``.pth`` file naming this
environment's site-packages.  porescale's own editable install here is a ``__editable__*.pth``
finder, and ``.pth`` files inside a folder that a ``.pth`` file adds are not processed, so the
wheel's porescale is the one imported (asserted).  Then, in an empty working folder: ``porescale
--help``, ``porescale examples``, a README run of ``configs/...``, ``porescale validate`` and the
shipped pillar layout (``porescale geometry micromodel --from-json kunz2015_reference``), with
nothing written into the installed package.  The tests before it check the same pieces in this
environment: a config path naming an example, ``porescale examples [copy]``, the plugin-API check
of the registry and the one-line error of a missing Dask.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import time
import venv
import zipfile
from pathlib import Path

import pytest

from porescale.cli import main
from porescale.config import examples_dir, load_raw, repository_root
from porescale.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
#: what the build needs of the checkout (setup.py maps configs/ into the package)
BUILD_INPUTS = ("pyproject.toml", "setup.py", "README.md", "LICENSE", "CITATION.cff", "porescale", "configs")


def _config_files() -> list[str]:
    """The files of configs/ that the wheel must ship (setup.py's CONFIG_FILES patterns)."""
    patterns = _setup_patterns()
    return sorted(p.relative_to(ROOT / "configs").as_posix() for p in (ROOT / "configs").rglob("*")
                  if p.is_file() and any(p.match(pat) for pat in patterns) and "__pycache__" not in p.parts)


def _setup_patterns() -> list[str]:
    import ast

    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "CONFIG_FILES" for t in node.targets):
            return list(ast.literal_eval(node.value))
    raise AssertionError("setup.py defines no CONFIG_FILES")


# ---------------------------------------------------------------------------------------------
# the pieces, in this environment
# ---------------------------------------------------------------------------------------------
def test_repository_is_detected_and_its_configs_are_the_examples():
    assert repository_root() == ROOT
    assert examples_dir() == ROOT / "configs"
    from porescale import validate

    assert validate.CASES == ROOT / "configs" / "validation" / "cases.yaml"
    assert validate.DOC == ROOT / "docs" / "validation.md"


def test_a_config_path_naming_an_example_loads_it_anywhere(tmp_path, monkeypatch, caplog):
    monkeypatch.chdir(tmp_path)
    want = load_raw(ROOT / "configs" / "kunz2015" / "poiseuille.yaml")
    with caplog.at_level("INFO", logger="porescale"):
        assert load_raw("configs/kunz2015/poiseuille.yaml") == want
        assert load_raw("kunz2015/poiseuille.yaml") == want
    notes = [r.getMessage() for r in caplog.records if "porescale's example" in r.getMessage()]
    assert len(notes) == 2 and notes[0].startswith("note: configs/kunz2015/poiseuille.yaml: not in "), notes
    # a file in the working folder wins
    mine = tmp_path / "configs" / "kunz2015" / "poiseuille.yaml"
    mine.parent.mkdir(parents=True)
    mine.write_text("scene: {name: mine}\n")
    assert load_raw("configs/kunz2015/poiseuille.yaml") == {"scene": {"name": "mine"}}
    with pytest.raises(ConfigError, match="no such config file .*porescale examples"):
        load_raw("configs/kunz2015/no_such_example.yaml")
    with pytest.raises(ConfigError, match="no such config file"):
        load_raw("../configs/kunz2015/poiseuille.yaml")


def test_examples_lists_and_copies_without_overwriting(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["examples"]) == 0
    out = capsys.readouterr().out.splitlines()
    names = [line.split()[0] for line in out]
    assert names == _config_files()
    assert any(line.split(None, 1) == ["demo/rotating_disk.yaml", "Kinematic demo of the core: a free disk of particles "
                                       "in rigid rotation (one revolution)."] for line in out)

    assert main(["examples", "copy"]) == 0
    dest = tmp_path / "porescale-examples"
    assert sorted(p.relative_to(dest).as_posix() for p in dest.rglob("*") if p.is_file()) == names
    capsys.readouterr()
    mine = dest / "demo" / "rotating_disk.yaml"
    mine.write_text("# mine\n")
    assert main(["examples", "copy", "configs/demo/rotating_disk.yaml", "kunz2015", "hydrostatic"]) == 0
    assert mine.read_text() == "# mine\n"
    assert f"skipped {mine.relative_to(tmp_path)}: exists" in capsys.readouterr().out
    assert main(["examples", "copy", "demo/rotating_disk", "--to", "elsewhere"]) == 0
    assert (tmp_path / "elsewhere" / "demo" / "rotating_disk.yaml").is_file()
    assert main(["examples", "copy", "rotating_disk", "--force"]) == 0
    assert mine.read_text() == (ROOT / "configs" / "demo" / "rotating_disk.yaml").read_text()
    assert main(["examples", "copy", "nope"]) == 2
    assert capsys.readouterr().err.startswith("error: examples copy nope: no such example")


def test_plugin_for_another_api_is_left_out_with_one_warning(tmp_path, monkeypatch, capsys):
    from porescale import PLUGIN_API
    from porescale.registry import build_registry

    site = tmp_path / "site"
    for module, dist, api in [("porescale_oldapi", "porescale-oldapi", PLUGIN_API - 1),
                              ("porescale_sameapi", "porescale-sameapi", PLUGIN_API)]:
        (site / module).mkdir(parents=True)
        (site / module / "__init__.py").write_text(
            f"from porescale.hooks import hookimpl\n"
            f"from porescale.builtin.kernels.standard import WendlandC2\n"
            f"PORESCALE_PLUGIN_API = {api}\n"
            f"class K(WendlandC2):\n    name = {module!r}\n"
            f"@hookimpl\ndef porescale_kernels():\n    return [K]\n")
        info = site / f"{module}-0.3.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.3\n")
        (info / "entry_points.txt").write_text(f"[porescale]\n{module} = {module}\n")
        (info / "RECORD").write_text("")
    monkeypatch.syspath_prepend(str(site))
    try:
        reg = build_registry()
    finally:
        for m in ("porescale_oldapi", "porescale_sameapi"):
            sys.modules.pop(m, None)
    err = [line for line in capsys.readouterr().err.splitlines() if "porescale_oldapi" in line]
    assert len(err) == 1 and err[0].startswith("warning: plugin entry point 'porescale_oldapi'"), err
    assert f"'porescale-oldapi' 0.3 is written for porescale plugin API {PLUGIN_API - 1}" in err[0]
    assert f"has plugin API {PLUGIN_API}" in err[0] and err[0].endswith("left out")
    assert "porescale_oldapi" not in reg.names("kernel") and "porescale_sameapi" in reg.names("kernel")
    assert any("porescale_oldapi" in w for w in reg.load_warnings)


def test_the_example_plugins_declare_this_plugin_api():
    import importlib

    from porescale import PLUGIN_API

    for module in ("porescale_gaussian.plugin", "porescale_hu_adams.plugin", "porescale_pairwise.plugin"):
        try:
            mod = importlib.import_module(module)
        except ImportError:
            continue  # not installed here
        assert mod.PORESCALE_PLUGIN_API == PLUGIN_API, module


@pytest.mark.parametrize("command", [["compare", "configs/compare/poiseuille_solvers.yaml"],
                                     ["validate", "--quick", "--case", "rotating_disk"]])
def test_missing_dask_is_one_line_naming_the_extra(command, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` raises ImportError
    assert main([*command, "--out", str(tmp_path / "o"), *(["--doc", str(tmp_path / "v.md")]
                                                            if command[0] == "validate" else [])]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("warning:")]
    assert len(err) == 1 and "not installed" in err[0] and "pip install 'porescale[compare]'" in err[0], err


# ---------------------------------------------------------------------------------------------
# the wheel, installed
# ---------------------------------------------------------------------------------------------
def _run(args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=kw.pop("timeout", 300), **kw)


def _setuptools_here() -> str | None:
    """Why this environment cannot build the wheel without build isolation, or None."""
    try:
        import setuptools
    except ImportError:
        return "setuptools is not installed here"
    major = int(setuptools.__version__.split(".")[0])
    return None if major >= 77 else f"setuptools {setuptools.__version__} < 77 (pyproject.toml's build requirement)"


def _build(tmp: Path) -> tuple[Path, Path]:
    """(sdist, wheel built from the unpacked sdist) of a copy of the checkout's build inputs."""
    src = tmp / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc", "*.egg-info")
    for name in BUILD_INPUTS:
        p = ROOT / name
        if p.is_dir():
            shutil.copytree(p, src / name, ignore=ignore)
        elif p.is_file():
            shutil.copy2(p, src / name)
    why = _setuptools_here()
    if why is None:  # the PEP 517 hooks in this environment: offline
        hook = "import sys, setuptools.build_meta as b; print(getattr(b, sys.argv[1])(sys.argv[2]))"
        r = _run([sys.executable, "-c", hook, "build_sdist", tmp / "dist"], cwd=src)
        assert r.returncode == 0, r.stderr[-3000:]
        sdist = tmp / "dist" / r.stdout.strip().splitlines()[-1]
        with tarfile.open(sdist) as tar:
            kw = {"filter": "data"} if hasattr(tarfile, "data_filter") else {}
            tar.extractall(tmp / "unpacked", **kw)
        (unpacked,) = (tmp / "unpacked").iterdir()
        r = _run([sys.executable, "-c", hook, "build_wheel", tmp / "dist"], cwd=unpacked)
        assert r.returncode == 0, r.stderr[-3000:]
        return sdist, tmp / "dist" / r.stdout.strip().splitlines()[-1]
    # an isolated build (pip fetches setuptools: needs the package index)
    r = _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", tmp / "dist", src])
    if r.returncode != 0:
        pytest.skip(f"cannot build a wheel here ({why}; an isolated build failed: "
                    f"{(r.stderr.strip().splitlines() or ['?'])[-1]})")
    return None, next((tmp / "dist").glob("porescale-*.whl"))


def _site_packages(python: Path) -> Path:
    r = _run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"])
    assert r.returncode == 0, r.stderr
    return Path(r.stdout.strip())


def _files(folder: Path) -> set[str]:
    """The files under ``folder``, less the caches Python and numba keep next to the sources."""
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts}


def test_wheel_installs_and_runs_the_readme_commands(tmp_path):
    t0 = time.perf_counter()
    sdist, wheel = _build(tmp_path)
    shipped = _config_files()
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    in_wheel = sorted(n[len("porescale/example_configs/"):] for n in names if n.startswith("porescale/example_configs/"))
    assert in_wheel == shipped and len(shipped) >= 20
    assert not [n for n in names if n.startswith(("configs/", "docs/", "tests/"))], "files outside the package"
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    layouts = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "porescale" / "micromodel" / "data").glob("*.json"))
    assert layouts and set(layouts) <= set(names), "the shipped pillar layouts (setup.py PACKAGE_DATA)"
    if sdist is not None:
        with tarfile.open(sdist) as tar:
            members = {m.name.split("/", 1)[1] for m in tar.getmembers() if "/" in m.name}
        assert {f"configs/{n}" for n in shipped} <= members and {"LICENSE", "setup.py"} <= members
        assert set(layouts) <= members

    # a fresh virtual environment with the wheel and this environment's dependencies
    env_dir = tmp_path / "venv"
    try:
        venv.EnvBuilder(with_pip=False, symlinks=os.name != "nt").create(env_dir)
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"cannot create a virtual environment here: {type(exc).__name__}: {exc}")
    bindir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / ("python.exe" if os.name == "nt" else "python")
    r = _run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps", "--no-index", wheel])
    assert r.returncode == 0, r.stderr[-3000:]
    site = _site_packages(python)
    here = sorted({sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]})
    (site / "porescale-test-dependencies.pth").write_text("".join(f"{p}\n" for p in here))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env.update(PATH=f"{bindir}{os.pathsep}{env.get('PATH', '')}", PYTHONNOUSERSITE="1", MPLBACKEND="Agg",
               PORESCALE_TRACEBACK="1")
    work = tmp_path / "work"  # the user's empty working folder
    work.mkdir()
    r = _run([python, "-c", "import porescale, importlib.metadata as m; print(porescale.__file__); "
                            "print(m.distribution('porescale').locate_file(''))"], env=env, cwd=work)
    assert r.returncode == 0, r.stderr
    module_file, dist_root = r.stdout.split()
    assert Path(module_file).resolve().is_relative_to(site.resolve()), r.stdout  # the wheel's, not the checkout's
    assert Path(dist_root).resolve() == site.resolve(), r.stdout
    before = _files(site)

    porescale = bindir / "porescale"

    def cli(*args, **kw):
        res = _run([porescale, *args], cwd=work, env=env, **kw)
        assert res.returncode == 0 and "Traceback" not in res.stderr, (args, res.stdout[-2000:], res.stderr[-3000:])
        return res

    assert "examples" in cli("--help").stdout
    listing = cli("examples").stdout.splitlines()
    assert [line.split()[0] for line in listing] == shipped
    r = cli("run", "configs/demo/rotating_disk.yaml", "--out", "run1", "--set", "scene.params.particles_per_radius=5")
    assert (work / "run1" / "run.h5").is_file()
    assert f"using porescale's example {site / 'porescale' / 'example_configs' / 'demo' / 'rotating_disk.yaml'}" \
        in r.stderr + r.stdout
    r = cli("validate", "--quick", "--case", "rotating_disk", "--out", "vq")
    assert (work / "vq" / "validation.md").is_file(), r.stdout
    assert "| [rotating_disk](#rotating_disk) | rotating_disk |" in (work / "vq" / "validation.md").read_text()
    assert "pillars: " in cli("geometry", "micromodel", "--from-json", "kunz2015_reference").stdout
    cli("examples", "copy", "demo")
    assert (work / "porescale-examples" / "demo" / "rotating_disk.yaml").is_file()
    assert _files(site) == before, "porescale wrote into the installed package"
    assert sorted(p.name for p in work.iterdir()) == ["porescale-examples", "run1", "vq"]
    print(f"wheel test: {time.perf_counter() - t0:.1f} s")
