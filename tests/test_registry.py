"""Plugin registry: built-ins through the public hooks, entry points, duplicates, unknown names."""

import sys
import textwrap
import types

import pytest

from porescale.errors import DuplicatePluginError, UnknownPluginError
from porescale.hooks import hookimpl
from porescale.interfaces import KINDS
from porescale.registry import build_registry, get_registry
from porescale.builtin.kernels.standard import WendlandC2

from conftest import run_cli


def test_builtins_are_registered_through_hooks():
    reg = get_registry()
    assert set(reg.kinds()) == set(KINDS)
    assert {"wendland_c2", "wendland_c4", "cubic_spline", "quintic_spline"} <= set(reg.names("kernel"))
    assert {"none", "shepard", "bonet_lok"} <= set(reg.names("correction"))
    assert reg.entry("kernel", "wendland_c2").package == "porescale"


def test_unknown_name_lists_available_and_suggests():
    with pytest.raises(UnknownPluginError) as exc:
        get_registry().entry("kernel", "wendlnd_c2")
    msg = str(exc.value)
    assert "available:" in msg and "cubic_spline" in msg and "quintic_spline" in msg
    assert "did you mean 'wendland_c2'" in msg


def test_same_name_from_two_packages_is_an_error_naming_both():
    mod = types.ModuleType("fakepkg.plugin")

    class Clash(WendlandC2):
        name = "wendland_c2"

    @hookimpl
    def porescale_kernels():
        return [Clash]

    mod.porescale_kernels = porescale_kernels
    with pytest.raises(DuplicatePluginError) as exc:
        build_registry(extra_plugins=[mod], load_entry_points=False)
    msg = str(exc.value)
    assert "'porescale'" in msg and "'fakepkg'" in msg and "wendland_c2" in msg


PLUGIN_SRC = '''
from porescale.hooks import hookimpl
from porescale.builtin.kernels.standard import WendlandC2


class CopiedWendland(WendlandC2):
    """Wendland C2 under another name, from a separately installed package."""
    name = "test_wendland_copy"


@hookimpl
def porescale_kernels():
    return [CopiedWendland]
'''


@pytest.fixture
def entry_point_site(tmp_path):
    """A tiny installed distribution (a dist-info folder with an entry point) on a fresh path."""
    site = tmp_path / "site"
    (site / "porescale_testplugin").mkdir(parents=True)
    (site / "porescale_testplugin" / "__init__.py").write_text(PLUGIN_SRC)
    info = site / "porescale_testplugin-0.0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: porescale-testplugin\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text("[porescale]\ntestplugin = porescale_testplugin\n")
    (info / "RECORD").write_text("")
    return site


def test_entry_point_plugin_is_listed_and_selectable(entry_point_site, tmp_path, demo_config):
    res = run_cli(["plugins", "--kind", "kernel"], extra_path=[entry_point_site])
    assert res.returncode == 0, res.stderr
    line = next(l for l in res.stdout.splitlines() if "test_wendland_copy" in l)
    assert "porescale-testplugin 0.0.1" in line
    out = tmp_path / "run"
    res = run_cli(["run", str(demo_config), "--set", "models.kernel=test_wendland_copy",
                   "--set", "time.max_steps=2", "--out", str(out)], extra_path=[entry_point_site])
    assert res.returncode == 0, res.stderr
    assert "[test_wendland_copy]" in res.stderr  # the plan names the selected kernel
    assert (out / "summary.json").is_file()


def test_entry_point_plugin_in_process(entry_point_site, monkeypatch):
    monkeypatch.syspath_prepend(str(entry_point_site))
    reg = build_registry()
    assert reg.entry("kernel", "test_wendland_copy").package == "porescale-testplugin"
    sys.modules.pop("porescale_testplugin", None)


BROKEN_HOOK_SRC = '''
from porescale.hooks import hookimpl


@hookimpl
def porescale_kernels():
    raise RuntimeError("kernel table missing")


@hookimpl
def porescale_schemes():
    return ["not a class"]
'''


def _dist(site, module, source, dist_name, ep_name):
    (site / module).mkdir(parents=True)
    (site / module / "__init__.py").write_text(source)
    info = site / f"{module}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist_name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[porescale]\n{ep_name} = {module}\n")
    (info / "RECORD").write_text("")


def test_broken_entry_points_are_left_out_with_one_warning_each(tmp_path, monkeypatch, capsys):
    """An entry point that fails to import, and one whose hooks raise or return a non-class, are
    left out with one warning line each naming the entry point / package; the built-ins and the
    good third-party plugin stay usable."""
    site = tmp_path / "site"
    _dist(site, "porescale_noimport", "raise ImportError('needs libfoo')\n", "porescale-noimport", "noimport")
    _dist(site, "porescale_badhook", BROKEN_HOOK_SRC, "porescale-badhook", "badhook")
    _dist(site, "porescale_testplugin", PLUGIN_SRC, "porescale-testplugin", "testplugin")
    monkeypatch.syspath_prepend(str(site))
    try:
        reg = build_registry()
    finally:
        for m in ("porescale_noimport", "porescale_badhook", "porescale_testplugin"):
            sys.modules.pop(m, None)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("warning: ") for line in err), err
    assert any("entry point 'noimport'" in l and "'porescale-noimport'" in l and "needs libfoo" in l for l in err)
    assert any("'porescale-badhook'" in l and "porescale_kernels" in l and "kernel table missing" in l for l in err)
    assert any("'porescale-badhook'" in l and "not a subclass of SchemeBase" in l for l in err)
    assert reg.load_warnings == [l[len("warning: "):] for l in err]
    assert reg.entry("kernel", "test_wendland_copy").package == "porescale-testplugin"
    assert "wendland_c2" in reg.names("kernel")
