"""Bad input, tried as a new user would: every case ends with exit status 2 and ONE ``error:``
line on stderr naming the field (or the cause), no traceback, and nothing written.

The CLI runs in-process (``porescale.cli.main``) so that the cases fail in config loading or in
the preflight (porescale.preflight) within milliseconds; a few cases that need a separate
process (a broken third-party plugin, the console script itself) use a subprocess.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from porescale.cli import main

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs"
DISK = CFG / "demo" / "rotating_disk.yaml"
DRAIN = CFG / "kunz2015" / "mini_drainage.yaml"
DUCT = CFG / "kunz2015" / "duct_permeability.yaml"
POIS = CFG / "kunz2015" / "poiseuille.yaml"
DROP = CFG / "two_phase" / "static_drop.yaml"


def call(argv, capsys):
    """(exit status, stdout, stderr) of ``porescale ARGV`` in this process."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(code, err, fragment, status=2):
    assert "Traceback" not in err, err
    assert code == status, err
    lines = [line for line in err.strip().splitlines() if not line.startswith("warning:")]
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), lines[0]
    assert fragment in lines[0], lines[0]


# ---------------------------------------------------------------------------------------------
# porescale run: config fields through --set
# ---------------------------------------------------------------------------------------------
RUN_CASES = [
    # NaN and infinity, anywhere (run config, scene and plugin parameters, nested lists)
    ("pillar-radius-nan", DRAIN, ["scene.params.pillars=[[300.0e-6,250.0e-6,.nan]]"],
     "scene.params.pillars[0][2]: not a finite number (nan)"),
    ("pillar-x-inf", DRAIN, ["scene.params.pillars=[[.inf,250.0e-6,50.0e-6]]"],
     "scene.params.pillars[0][0]: not a finite number (inf)"),
    ("omega-nan", DISK, ["scene.params.omega=.nan"], "scene.params.omega: not a finite number (nan)"),
    ("omega-text-nan", DISK, ["scene.params.omega=nan"], "scene.params.omega: not a finite number (nan)"),
    ("dp-nan", DRAIN, ["scene.params.dp=.nan"], "scene.params.dp: not a finite number (nan)"),
    ("p-out-inf", DRAIN, ["scene.params.p_out=-.inf"], "scene.params.p_out: not a finite number (-inf)"),
    ("sigma-inf", DRAIN, ["scene.params.sigma=.inf"], "scene.params.sigma: not a finite number (inf)"),
    ("radius-minus-inf", DISK, ["scene.params.radius=-.inf"], "scene.params.radius: not a finite number (-inf)"),
    ("t-end-inf", DISK, ["time.t_end=.inf"], "time.t_end: not a finite number (inf)"),
    ("t-end-text-inf", DISK, ["time.t_end=inf"], "time.t_end: not a finite number (inf)"),
    ("dt-nan", DISK, ["time.dt=.nan"], "time.dt: not a finite number (nan)"),
    ("dx-nan", DISK, ["resolution.dx=.nan"], "resolution.dx: not a finite number (nan)"),
    ("h-over-dx-inf", DISK, ["resolution.h_over_dx=.inf"], "resolution.h_over_dx: not a finite number (inf)"),
    ("cfl-nan", DISK, ["time.cfl=.nan"], "time.cfl: not a finite number (nan)"),
    ("output-times-nan", DISK, ["output.times=[0.01,.nan]"], "output.times[1]: not a finite number (nan)"),
    ("plugin-param-nan", DISK, ["models.params.bonet_lok.min_singular=.nan"],
     "models.params.bonet_lok.min_singular: not a finite number (nan)"),
    ("plugin-param-inf", DRAIN, ["models.params.hele_shaw.depth=.inf"],
     "models.params.hele_shaw.depth: not a finite number (inf)"),
    ("shift-coefficient-nan", DUCT, ["models.params.xu2009.C=.nan"], "models.params.xu2009.C: not a finite number"),
    # negative and zero
    ("t-end-zero", DISK, ["time.t_end=0"], "time.t_end: Input should be greater than 0"),
    ("t-end-negative", DISK, ["time.t_end=-1"], "time.t_end: Input should be greater than 0"),
    ("dt-zero", DISK, ["time.dt=0"], "time.dt: Input should be greater than 0"),
    ("dt-negative", DISK, ["time.dt=-1.0e-3"], "time.dt: Input should be greater than 0"),
    ("dx-zero", DISK, ["resolution.dx=0"], "resolution.dx: Input should be greater than 0"),
    ("dx-negative", DISK, ["resolution.dx=-1.0e-6"], "resolution.dx: Input should be greater than 0"),
    ("output-times-negative", DISK, ["output.times=[-0.1]"],
     "output.times[0]: Input should be greater than or equal to 0"),
    ("output-every-zero", DISK, ["output.every=0"], "output.every: Input should be greater than or equal to 1"),
    ("max-steps-zero", DISK, ["time.max_steps=0"], "time.max_steps: Input should be greater than or equal to 1"),
    ("buffer-zero", DISK, ["output.diagnostics_buffer=0"], "output.diagnostics_buffer: Input should be greater"),
    ("radius-zero", DISK, ["scene.params.radius=0"], "scene.params.radius: Input should be greater than 0"),
    ("cfl-zero", DISK, ["time.cfl=0"], "time.cfl: Input should be greater than 0"),
    ("cfl-above-one", DISK, ["time.cfl=2"], "time.cfl: Input should be less than or equal to 1"),
    ("min-dt-ratio-one", DISK, ["time.min_dt_ratio=1"], "time.min_dt_ratio: Input should be less than 1"),
    ("viscosity-negative", DROP, ["scene.params.mu_w=-0.05"], "scene.params.mu_w: Input should be greater than 0"),
    ("h-over-dx-below-half", DISK, ["resolution.h_over_dx=0.5"], "resolution.h_over_dx: Input should be greater"),
    ("h-over-dx-too-small", DISK, ["resolution.h_over_dx=0.8"], "resolution.h_over_dx: 0.8 is below 1"),
    ("h-over-dx-quintic", DISK, ["models.kernel=quintic_spline", "resolution.h_over_dx=0.6"],
     "resolution.h_over_dx: 0.6 is below 0.667"),
    # wrong type or shape
    ("t-end-text", DISK, ["time.t_end=abc"], "time.t_end: Input should be a valid number"),
    ("every-float", DISK, ["output.every=1.5"], "output.every: Input should be a valid integer"),
    ("boundaries-not-list", DUCT, ["models.boundaries=morris_wall"],
     "models.boundaries: Input should be a valid list"),
    ("kernel-list", DISK, ["models.kernel=[wendland_c2,cubic_spline]"],
     "models.kernel: Input should be a valid string"),
    ("scene-params-scalar", DISK, ["scene.params=5"], "scene.params: Input should be a valid dictionary"),
    ("progress-unknown", DISK, ["output.progress=maybe"], "output.progress: Input should be 'auto', 'on' or 'off'"),
    ("pillar-two-numbers", DRAIN, ["scene.params.pillars=[[1.0e-4,2.0e-4]]"], "scene.params.pillars[0]"),
    ("pillars-text", DRAIN, ["scene.params.pillars=abc"], "scene.params.pillars: Input should be a valid list"),
    ("set-without-equals", DISK, ["time.t_end"], "--set time.t_end: expected PATH=VALUE"),
    ("set-empty-path", DISK, ["=3"], "--set =3: empty field path"),
    ("set-into-scalar", DISK, ["time.t_end.x=1"], "time.t_end: is not a section"),
    # unknown fields and plugin names
    ("unknown-scene-param", DISK, ["scene.params.radiuss=1"], "scene.params.radiuss: unknown field"),
    ("unknown-time-field", DISK, ["time.tend=1"], "time.tend: unknown field"),
    ("unknown-section", DISK, ["foo.bar=1"], "foo: unknown field"),
    ("unknown-plugin-param", DISK, ["models.params.bonet_lok.nope=1"], "models.params.bonet_lok.nope: unknown field"),
    ("unknown-kernel", DISK, ["models.kernel=wendlnd_c2"], "did you mean 'wendland_c2'"),
    ("unknown-scheme", DISK, ["models.scheme=nope"], "models.scheme: unknown scheme 'nope'"),
    ("unknown-scene", DISK, ["scene.name=nope"], "scene.name: unknown scene 'nope'"),
    ("unknown-boundary", DUCT, ["models.boundaries=[morris_wall,nope]"], "models.boundaries[1]: unknown boundary"),
    ("unknown-surface-tension", DROP, ["models.surface_tension=cfs"],
     "models.surface_tension: unknown surface_tension"),
    ("params-of-unselected", DISK, ["models.params.cubic_spline.x=1"],
     "models.params.cubic_spline: parameters given for a plugin that is not selected"),
    # micro-model geometries
    ("pillars-overlap", DRAIN, ["scene.params.pillars=[[170.0e-6,250.0e-6,100.0e-6],[250.0e-6,250.0e-6,100.0e-6]]"],
     "scene.params.pillars: pillars overlap"),
    ("pillar-through-wall", DRAIN, ["scene.params.pillars=[[170.0e-6,50.0e-6,100.0e-6]]"],
     "scene.params.pillars: pillars overlap"),
    ("pillar-gap-under-2dx", DRAIN, ["scene.params.pillars=[[400.0e-6,250.0e-6,240.0e-6]]"],
     "scene.params.pillars: the narrowest gap"),
    ("pillar-radius-negative", DRAIN, ["scene.params.pillars=[[170.0e-6,250.0e-6,-1.0e-5]]"],
     "must be positive"),
    ("pillar-radius-zero", DRAIN, ["scene.params.pillars=[[170.0e-6,250.0e-6,0.0]]"], "must be positive"),
    ("pillars-empty", DRAIN, ["scene.params.pillars=[]"], "non-empty list"),
    ("radius-max-below-min", DRAIN, ["scene.params.geometry=random_pillars", "scene.params.pillars=null",
                                     "scene.params.radius_max=1.0e-5"], "radius_max"),
    ("porosity-above-one", DRAIN, ["scene.params.porosity=1.5"], "scene.params.porosity: Input should be less than 1"),
    ("image-missing", DRAIN, ["scene.params.geometry=image", "scene.params.image=/nonexistent/mm.png",
                              "scene.params.pixel_size=1.0e-5"],
     "scene.params.image: '/nonexistent/mm.png' is not a file"),
    ("image-without-pixel-size", DRAIN, ["scene.params.geometry=image", "scene.params.image=mm.png"],
     "image, pixel_size: both are required"),
    ("pillars-file-missing", DRAIN, ["scene.params.pillars=null", "scene.params.pillars_file=/nonexistent/mm.json"],
     "scene.params.pillars_file: '/nonexistent/mm.json' is not a file"),
    ("dx-not-dividing-width", DRAIN, ["resolution.dx=7.0e-6"], "resolution.dx: 7e-06 m does not divide the width"),
    # checks of the built scene and of the time step at t = 0 (porescale.preflight)
    ("empty-domain", DISK, ["resolution.dx=1.0e-3"], "resolution.dx: 0.001 m gives 0 fluid particles"),
    ("two-phase-without-surface-tension", DROP, ["models.surface_tension=null", "models.params.csf=null"],
     "models.surface_tension: scene 'static_drop' has both fluid phases"),
    ("fixed-dt-above-viscous-limit", POIS, ["time.dt=1.0", "scene.params.particles_across=10"],
     "time.dt: 1 s exceeds the stability limit viscous"),
    ("fixed-dt-duct", DUCT, ["time.dt=1.0e-3", "scene.params.particles_across=10", "time.max_steps=100"],
     "time.dt: 0.001 s exceeds the stability limit body_force"),
    ("fixed-dt-above-cfl", DISK, ["time.dt=1.0e-2", "scene.params.particles_per_radius=5"],
     "time.dt: 0.01 s exceeds the stability limit cfl"),
    # size estimate before anything is built
    ("too-many-particles-across", DROP, ["scene.params.particles_across=200000"],
     "scene.params.particles_across: 200000 gives about 4e+10 particles"),
    ("too-fine-dx", DISK, ["resolution.dx=1.0e-12"], "resolution.dx: 1e-12 m gives about"),
    ("too-many-per-side", CFG / "validation" / "taylor_green.yaml", ["scene.params.particles_per_side=1000000"],
     "scene.params.particles_per_side: 1e+06 gives about"),
]


@pytest.mark.parametrize("config, sets, fragment", [c[1:] for c in RUN_CASES], ids=[c[0] for c in RUN_CASES])
def test_run_bad_input(config, sets, fragment, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a relative image path or default output folder lands here
    out = tmp_path / "out"
    argv = ["run", config, "--out", out]
    for s in sets:
        argv += ["--set", s]
    code, stdout, err = call(argv, capsys)
    assert_one_line(code, err, fragment)
    assert not out.exists(), "a failed check left output behind"
    assert not (tmp_path / "out").exists() and list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------------------------
# porescale run: config files, images, output paths
# ---------------------------------------------------------------------------------------------
def _file_cases(tmp: Path) -> dict[str, tuple[list, str]]:
    text = tmp / "notes.txt"
    text.write_text("not an image\n")
    binary = tmp / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00\x81garbage")
    (tmp / "bad.yaml").write_text("scene: [unclosed\n")
    (tmp / "list.yaml").write_text("- 1\n- 2\n")
    (tmp / "empty.yaml").write_text("")
    (tmp / "notime.yaml").write_text("scene: {name: rotating_disk}\n")
    (tmp / "folder.yaml").mkdir()
    afile = tmp / "afile"
    afile.write_text("x")
    return {
        "config-missing": (["run", tmp / "nope.yaml"], "nope.yaml: no such config file"),
        "config-bad-yaml": (["run", tmp / "bad.yaml"], "bad.yaml: line 2 not valid YAML"),
        "config-a-list": (["run", tmp / "list.yaml"], "a config must be a mapping"),
        "config-empty": (["run", tmp / "empty.yaml"], "a config must be a mapping"),
        "config-binary": (["run", binary], "cannot be read as a text file"),
        "config-a-folder": (["run", tmp / "folder.yaml"], "is a folder, not a config file"),
        "config-without-time": (["run", tmp / "notime.yaml"], "time: Field required"),
        "image-not-png": (["run", DRAIN, "--set", "scene.params.geometry=image", "--set", f"scene.params.image={text}",
                           "--set", "scene.params.pixel_size=1.0e-5"], "cannot be read as an image"),
        "out-onto-a-file": (["run", DISK, "--out", afile], f"--out: {afile} exists and is a file, not a folder"),
        "out-under-a-file": (["run", DISK, "--out", afile / "sub" / "run"], f"--out: {afile / 'sub' / 'run'} is under"),
        "out-read-only": (["run", DISK, "--out", "/proc/porescale-test/run"], "--out: /proc/porescale-test/run is not "
                                                                               "writable"),
        "output-dir-onto-a-file": (["run", DISK, "--set", f"output.dir={afile}"], "output.dir: "),
        "output-dir-read-only": (["run", DISK, "--set", "output.dir=/sys/porescale-test"], "output.dir: "),
    }


FILE_CASES = ["config-missing", "config-bad-yaml", "config-a-list", "config-empty", "config-binary",
              "config-a-folder", "config-without-time", "image-not-png", "out-onto-a-file", "out-under-a-file",
              "out-read-only", "output-dir-onto-a-file", "output-dir-read-only"]


@pytest.mark.parametrize("case", FILE_CASES)
def test_run_bad_files_and_output_paths(case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv, fragment = _file_cases(tmp_path)[case]
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = call(argv, capsys)
    assert_one_line(code, err, fragment)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written (no out/)
    if (tmp_path / "afile").exists():
        assert (tmp_path / "afile").read_text() == "x"


# ---------------------------------------------------------------------------------------------
# porescale compare: matrix files
# ---------------------------------------------------------------------------------------------
MATRIX_CASES = [
    ("matrix-missing", None, "no such matrix file"),
    ("matrix-bad-yaml", "base: [unclosed\n", "not valid YAML"),
    ("matrix-a-list", "- 1\n", "a matrix must be a mapping"),
    ("matrix-unknown-key", f"base: {DISK}\naxis: {{resolution.dx: [1.0e-5]}}\n", "axis: unknown key"),
    ("matrix-unknown-axis", f"base: {DISK}\naxes: {{scene.params.nope: [1, 2]}}\n",
     "no run has a valid config: scene.params.nope: unknown field"),
    ("matrix-unknown-section-axis", f"base: {DISK}\naxes: {{modles.kernel: [cubic_spline]}}\n",
     "modles: unknown field"),
    ("matrix-unknown-plugin", f"base: {DISK}\naxes: {{models.kernel: [no_such_kernel]}}\n",
     "unknown kernel 'no_such_kernel'"),
    ("matrix-axis-not-list", f"base: {DISK}\naxes: {{resolution.dx: 3}}\n", "must be a non-empty list"),
    ("matrix-resolution-not-axis", f"base: {DISK}\naxes: {{resolution.dx: [1.0e-5]}}\nresolution: scene.params.x\n",
     "is not an axis"),
    ("matrix-base-missing", "axes: {resolution.dx: [1.0e-5]}\n", "base: missing"),
    ("matrix-base-file-missing", "base: nowhere.yaml\naxes: {resolution.dx: [1.0e-5]}\n", "no such config file"),
    ("matrix-axis-nan", f"base: {DISK}\naxes: {{scene.params.omega: [.nan]}}\n", "not a finite number (nan)"),
    ("matrix-too-large", f"base: {DISK}\naxes: {{resolution.dx: [1.0e-12]}}\n", "resolution.dx: 1e-12 m gives about"),
]


@pytest.mark.parametrize("text, fragment", [c[1:] for c in MATRIX_CASES], ids=[c[0] for c in MATRIX_CASES])
def test_compare_bad_matrix(text, fragment, tmp_path, capsys):
    m = tmp_path / "m.yaml"
    if text is not None:
        m.write_text(text)
    out = tmp_path / "o"
    code, _, err = call(["compare", m, "--out", out], capsys)
    assert_one_line(code, err, fragment)
    assert not out.exists()


@pytest.mark.parametrize("argv, fragment", [
    (["--workers", "0"], "--workers 0: must be at least 1"),
    (["--out", "FILE"], "--out: "),
    (["--out", "/proc/porescale-test"], "not writable"),
], ids=["workers-zero", "out-onto-a-file", "out-read-only"])
def test_compare_bad_options(argv, fragment, tmp_path, capsys):
    m = tmp_path / "m.yaml"
    m.write_text(f"base: {DISK}\naxes: {{scene.params.particles_per_radius: [4]}}\n")
    (tmp_path / "FILE").write_text("x")
    argv = [str(tmp_path / a) if a == "FILE" else a for a in argv]
    code, _, err = call(["compare", m, *argv], capsys)
    assert_one_line(code, err, fragment)


# ---------------------------------------------------------------------------------------------
# porescale validate: case files and options
# ---------------------------------------------------------------------------------------------
VALIDATE_CASES = [
    ("cases-missing", None, "no such case index"),
    ("cases-bad-yaml", "cases: [unclosed\n", "not valid YAML"),
    ("cases-not-a-list", "cases: 3\n", "expected a mapping with a list 'cases'"),
    ("case-not-a-mapping", "cases: [just-a-name]\n", "cases[0]: a case must be a mapping"),
    ("case-without-config", "cases:\n  - {name: a}\n", "cases[0]: a case needs name and config"),
    ("case-unknown-key", f"cases:\n  - {{name: a, config: {DISK}, bound: {{x: 1}}}}\n", "a case needs name and config"),
    ("case-config-missing", "cases:\n  - {name: a, config: nowhere.yaml}\n", "case a: config"),
    ("case-bound-text", f"cases:\n  - {{name: a, config: {DISK}, bounds: {{x: small}}}}\n",
     "cases[0].bounds.x: 'small' is not a finite number"),
    ("case-bound-nan", f"cases:\n  - {{name: a, config: {DISK}, bounds: {{x: .nan}}}}\n", "cases[0].bounds.x"),
    ("case-quick-not-list", f"cases:\n  - {{name: a, config: {DISK}, quick: time.t_end=1}}\n",
     "cases[0].quick: must be a list"),
    ("cases-duplicate", f"cases:\n  - {{name: a, config: {DISK}}}\n  - {{name: a, config: {DISK}}}\n",
     "validation case names must be unique: a"),
    ("case-unknown-name", f"cases:\n  - {{name: a, config: {DISK}, bounds: {{x: 1}}}}\n", "--case nope: no such case"),
]


@pytest.mark.parametrize("text, fragment", [c[1:] for c in VALIDATE_CASES], ids=[c[0] for c in VALIDATE_CASES])
def test_validate_bad_cases_file(text, fragment, tmp_path, capsys):
    p = tmp_path / "cases.yaml"
    if text is not None:
        p.write_text(text)
    out = tmp_path / "o"
    code, _, err = call(["validate", "--cases", p, "--case", "nope", "--out", out, "--doc", tmp_path / "v.md"],
                        capsys)
    assert_one_line(code, err, fragment)
    assert not out.exists() and not (tmp_path / "v.md").exists()


@pytest.mark.parametrize("argv, fragment", [
    (["--workers", "0"], "--workers 0: must be at least 1"),
    (["--doc", "DIR"], "--doc: "),
    (["--out", "/proc/porescale-test"], "not writable"),
], ids=["workers-zero", "doc-a-folder", "out-read-only"])
def test_validate_bad_options(argv, fragment, tmp_path, capsys):
    (tmp_path / "DIR").mkdir()
    argv = [str(tmp_path / a) if a == "DIR" else a for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "o")]
    code, _, err = call(["validate", "--case", "rotating_disk", *argv], capsys)
    assert_one_line(code, err, fragment)
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------------------------
# porescale geometry micromodel, porescale plugins, argparse
# ---------------------------------------------------------------------------------------------
GEOMETRY_CASES = [
    ("png-read-only", ["--png", "/proc/porescale-test/mm.png"], "--png: "),
    ("png-under-a-file", ["--png", "FILE/mm.png"], "--png: "),
    ("png-a-folder", ["--png", "TMP"], "is a folder, not a file"),
    ("from-png-missing", ["--from-png", "TMP/nope.png", "--pixel-size", "1e-5"], "--from-png: "),
    ("from-png-not-an-image", ["--from-png", "FILE", "--pixel-size", "1e-5"], "cannot be read as an image"),
    ("from-png-without-pixel-size", ["--from-png", "FILE"], "--pixel-size: is required with --from-png"),
    ("pixel-size-negative", ["--from-png", "FILE", "--pixel-size", "-1"], "--pixel-size: "),
    ("length-nan", ["--length", "nan"], "--length: nan is not a finite number"),
    ("width-inf", ["--width", "inf"], "--width: inf is not a finite number"),
    ("porosity-above-one", ["--porosity", "1.5"], "--porosity: 1.5"),
    ("radius-min-negative", ["--radius-min", "-1"], "--radius-min: "),
    ("dx-zero", ["--dx", "0", "--png", "TMP/mm.png"], "--dx: 0.0 must be a positive pixel size"),
    ("from-json-missing", ["--from-json", "TMP/nope.json"], "--from-json: "),
    ("from-json-not-json", ["--from-json", "FILE"], "not JSON (line 1"),
]


@pytest.mark.parametrize("argv, fragment", [c[1:] for c in GEOMETRY_CASES], ids=[c[0] for c in GEOMETRY_CASES])
def test_geometry_bad_input(argv, fragment, tmp_path, capsys):
    (tmp_path / "FILE").write_text("not an image\n")
    argv = [a.replace("TMP", str(tmp_path)).replace("FILE", str(tmp_path / "FILE")) for a in argv]
    code, _, err = call(["geometry", "micromodel", *argv], capsys)
    assert_one_line(code, err, fragment)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["FILE"]


@pytest.mark.parametrize("argv, fragment", [
    (["plugins", "--kind", "kernal"], "--kind kernal: unknown kind; kinds: kernel"),
    (["plugins", "--kind", "kernal"], "did you mean 'kernel'"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
    (["run"], "give a CONFIG file"),
    (["run", DISK, "--sett", "x=1"], "unrecognized arguments: --sett"),
    (["geometry", "micromodel", "--seed", "abc"], "argument --seed: invalid int value: 'abc'"),
], ids=["plugins-unknown-kind", "plugins-kind-suggestion", "unknown-command", "run-without-config", "unknown-option",
        "geometry-seed-text"])
def test_command_line_mistakes(argv, fragment, capsys):
    """argparse's own errors: usage and one error line, exit 2."""
    code, _, err = call(argv, capsys)
    assert "Traceback" not in err and code == 2, err
    assert fragment in err


# ---------------------------------------------------------------------------------------------
# what a bad input must not do: pass silently
# ---------------------------------------------------------------------------------------------
def test_progress_off_unquoted_is_accepted():
    from porescale.config import load_config

    for raw, value in (("off", "off"), ("false", "off"), ("on", "on"), ("true", "on"), ("auto", "auto")):
        assert load_config(DISK, [f"output.progress={raw}"]).config.output.progress == value


def test_allow_unstable_dt_turns_the_error_into_a_recorded_warning():
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.errors import ConfigError
    from porescale.preflight import check_run

    sets = ["time.dt=1.0e-2", "scene.params.particles_per_radius=5"]
    with pytest.raises(ConfigError) as exc:
        check_run(Simulation(load_config(DISK, sets)))
    assert exc.value.lines[0].startswith("time.dt: 0.01 s exceeds the stability limit cfl = 0.00106 s")
    sim = Simulation(load_config(DISK, sets + ["time.allow_unstable_dt=true"]))
    warnings = check_run(sim)
    assert len(warnings) == 1 and "time.dt: 0.01 s exceeds" in warnings[0] and "running anyway" in warnings[0]
    assert check_run(sim) == warnings  # idempotent: the engine and the CLI may both call it


def test_estimate_and_memory_limit():
    from porescale.config import load_config
    from porescale.errors import ConfigError
    from porescale.preflight import check_config, estimate_particles

    r = load_config(DROP, ["scene.params.particles_across=3000"])
    est = estimate_particles(r)
    assert est.particles == pytest.approx(9e6) and est.field == "scene.params.particles_across"
    with pytest.raises(ConfigError) as exc:
        check_config(r, memory=2 * 2 ** 30)  # 2 GiB: the run grows past that within seconds
    assert exc.value.lines[0].startswith("scene.params.particles_across: 3000 gives about 9e+06 particles")
    assert "at most 327" in exc.value.lines[0]
    assert check_config(load_config(DROP), memory=2 * 2 ** 30) == []  # 50 x 50 fits
    r = load_config(DISK, ["resolution.dx=1.0e-7"])
    assert estimate_particles(r).field == "resolution.dx"
    assert estimate_particles(r).particles == pytest.approx(1e6)


def test_memory_error_while_building_is_one_line(capsys, tmp_path, monkeypatch):
    from porescale.builtin.scenes.basic import RotatingDisk

    def build(self, sim):
        raise MemoryError("Unable to allocate 298. GiB for an array with shape (200000, 200000)")

    monkeypatch.setattr(RotatingDisk, "build", build)
    code, _, err = call(["run", DISK, "--out", tmp_path / "o"], capsys)
    assert_one_line(code, err, "scene.params.particles_per_radius: out of memory while building the scene")
    assert not (tmp_path / "o").exists()


def test_internal_error_is_one_line(capsys, tmp_path, monkeypatch):
    from porescale.builtin.scenes.basic import RotatingDisk

    def build(self, sim):
        raise ValueError("zero-size array to reduction operation maximum which has no identity")

    monkeypatch.setattr(RotatingDisk, "build", build)
    monkeypatch.delenv("PORESCALE_TRACEBACK", raising=False)
    code, _, err = call(["run", DISK, "--out", tmp_path / "o"], capsys)
    assert_one_line(code, err, "internal error: ValueError: zero-size array", status=1)
    assert "PORESCALE_TRACEBACK=1" in err


# ---------------------------------------------------------------------------------------------
# subprocesses: the console entry point, and a third-party plugin that fails to import
# ---------------------------------------------------------------------------------------------
@pytest.fixture
def broken_plugin_site(tmp_path):
    site = tmp_path / "site"
    (site / "porescale_broken").mkdir(parents=True)
    (site / "porescale_broken" / "__init__.py").write_text("import no_such_module_anywhere\n")
    info = site / "porescale_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: porescale-broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[porescale]\nbroken = porescale_broken\n")
    (info / "RECORD").write_text("")
    return site


def test_plugin_that_fails_to_import_is_one_warning(broken_plugin_site, cli, tmp_path):
    r = cli(["plugins", "--kind", "kernel"], extra_path=[broken_plugin_site])
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: plugin entry point 'broken'"), r.stderr
    assert "'porescale-broken'" in lines[0] and "ModuleNotFoundError" in lines[0]
    assert "wendland_c2" in r.stdout  # the rest of porescale works
    bad = cli(["run", str(DISK), "--set", "time.t_end=.inf", "--out", str(tmp_path / "o")],
              extra_path=[broken_plugin_site])
    assert bad.returncode == 2 and "error: time.t_end: not a finite number (inf)" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_console_script_exit_status(cli, tmp_path):
    r = cli(["run", str(DRAIN), "--set", "scene.params.pillars=[[300.0e-6,250.0e-6,.nan]]",
             "--out", str(tmp_path / "o")])
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == "error: scene.params.pillars[0][2]: not a finite number (nan)"
    assert not (tmp_path / "o").exists()
