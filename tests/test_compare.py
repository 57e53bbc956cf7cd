"""`porescale compare`: matrix expansion, one-line errors, reports, and Dask execution with a
worker that dies in the middle of a small matrix."""

import csv
import json
from pathlib import Path

import pytest

from porescale.compare.matrix import load_matrix
from porescale.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
DISK = ROOT / "configs" / "demo" / "rotating_disk.yaml"


def _write(tmp_path, text, name="m.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_product_expands_every_combination_with_overrides(tmp_path):
    m = load_matrix(_write(tmp_path, f"""
base: {DISK}
set: {{time.t_end: 0.001}}
axes:
  models.correction: [bonet_lok, {{value: none, label: plain, set: {{models.kernel: cubic_spline}}}}]
  scene.params.particles_per_radius: [4, 6, 8]
"""))
    assert len(m.runs) == 6
    assert m.resolution == "scene.params.particles_per_radius"
    assert len({r.run_id for r in m.runs}) == 6
    plain = [r for r in m.runs if r.variant == {"models.correction": "plain"}]
    assert [r.resolution for r in plain] == [4, 6, 8]
    assert 'models.kernel="cubic_spline"' in plain[0].overrides
    assert 'time.t_end=0.001' in plain[0].overrides


def test_variant_axis_is_named_override_sets_not_a_config_path(tmp_path):
    """The ``variant`` axis: each value names a set of overrides and writes no ``variant=...``
    override of its own; the reference (no ``set``) runs the base config as it is."""
    m = load_matrix(_write(tmp_path, f"""
base: {DISK}
axes:
  variant:
    - {{value: reference}}
    - {{value: plain, set: {{models.correction: none, models.kernel: cubic_spline}}}}
  scene.params.particles_per_radius: [4, 6]
"""))
    assert [(r.variant["variant"], r.resolution) for r in m.runs] == [("reference", 4), ("reference", 6),
                                                                      ("plain", 4), ("plain", 6)]
    assert not any(o.startswith("variant=") for r in m.runs for o in r.overrides)
    assert m.runs[0].overrides == ["scene.params.particles_per_radius=4"]
    assert 'models.correction="none"' in m.runs[2].overrides and 'models.kernel="cubic_spline"' in m.runs[2].overrides
    from porescale.config import load_config
    for r in m.runs:  # every run config validates
        load_config(DISK, r.overrides)


def test_listed_combinations_run_only_those(tmp_path):
    m = load_matrix(_write(tmp_path, f"""
base: {DISK}
axes:
  models.correction: [bonet_lok, none]
  resolution.dx: [1.0e-5, 5.0e-6]
combinations:
  - {{models.correction: none, resolution.dx: 1.0e-5}}
  - {{models.correction: bonet_lok, resolution.dx: 5.0e-6}}
"""))
    assert [(r.variant["models.correction"], r.resolution) for r in m.runs] == [("none", 1e-5), ("bonet_lok", 5e-6)]


@pytest.mark.parametrize("text, fragment", [
    ("base: nowhere.yaml\naxes: {{resolution.dx: [1.0]}}", "no such config file"),
    ("base: {disk}\naxes: {{resolution.dx: 3}}", "non-empty list"),
    ("base: {disk}\naxes: {{resolution.dx: [1]}}\nresolution: scene.params.x", "is not an axis"),
    ("base: {disk}\naxis: {{resolution.dx: [1]}}", "axis: unknown key"),
])
def test_matrix_mistakes_are_one_line_errors(tmp_path, text, fragment):
    p = _write(tmp_path, text.format(disk=DISK))
    with pytest.raises(ConfigError) as exc:
        load_matrix(p)
    assert any(fragment in line for line in exc.value.lines)


def test_cli_bad_matrix_exits_2_without_traceback(tmp_path, cli):
    p = _write(tmp_path, f"base: {DISK}\naxes: {{models.kernel: [no_such_kernel]}}\n")
    r = cli(["compare", str(p), "--out", str(tmp_path / "o")])
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert "unknown kernel 'no_such_kernel'" in r.stderr and r.stderr.startswith("error: ")


def test_worker_killed_mid_matrix_keeps_others_retries_and_resumes(tmp_path):
    """Four rotating-disk runs on a 2-worker local cluster.  Run `ppr-6` kills its own worker
    process (SIGKILL) at step 2 on its first attempt: the scheduler reruns it once and it
    finishes.  Run `ppr-8` kills its worker on its first two attempts: it becomes a failed row
    naming the dead worker.  The other runs are unaffected.  A rerun of the same matrix skips
    the three finished runs (their summary.json is valid) and retries only the failed one,
    which now finishes (its attempt counter is past the kill hook's two attempts)."""
    from porescale.compare.execute import run_matrix
    from porescale.compare.report import write_reports

    p = _write(tmp_path, f"""
base: {DISK}
set: {{time.t_end: 0.004, output.every: 1000}}
axes:
  scene.params.particles_per_radius: [4, 5, 6, 8]
testing:
  kill_worker: {{match: "(per_radius-6|per_radius-8)$", at_step: 2, attempts: 1}}
""")
    # per-run attempts: make ppr-8 die twice
    m = load_matrix(p)
    for spec in m.runs:
        if spec.run_id.endswith("-8"):
            spec.testing["kill_worker"]["attempts"] = 2
    out = tmp_path / "out"
    rows = dict((s.run_id, r) for s, r in run_matrix(m, out, n_workers=2))
    ids = [s.run_id for s in m.runs]
    r4, r5, r6, r8 = (rows[i] for i in ids)
    assert r4["status"] == r5["status"] == "ok" and r4["attempts"] == r5["attempts"] == 1
    assert r6["status"] == "ok" and r6["attempts"] == 2 and r6["stable"]
    assert r8["status"] == "failed" and "worker process died" in r8["failure"]
    assert r4["errors"]["position_error_max"] < 1e-3

    files = write_reports(m, list(zip(m.runs, rows.values())), out, "porescale compare m.yaml")
    table = list(csv.DictReader(open(files["csv"])))
    assert len(table) == 4 and [t["status"] for t in table] == ["ok", "ok", "ok", "failed"]
    assert "**failed**" in files["md"].read_text()
    assert files["png"].stat().st_size > 0

    again = dict((s.run_id, r) for s, r in run_matrix(load_matrix(p), out, n_workers=2))
    assert [again[i].get("resumed", False) for i in ids] == [True, True, True, False]
    assert again[ids[3]]["status"] == "ok" and again[ids[3]]["attempts"] == 3
    assert json.loads((out / "runs" / ids[0] / "summary.json").read_text())["status"] == "finished"


def test_task_recomputed_after_its_result_was_lost_does_not_run_again(tmp_path, monkeypatch):
    """Dask recomputes a finished task whose result lived on a worker that then died (the
    race behind a CI failure: a run counted 2 attempts though it had run once).  A second call
    of the task under the same submission returns the finished run's row without running it
    again; a new submission runs it afresh."""
    import numba
    import yaml

    from porescale.compare.execute import run_task

    # run_task is a worker's task: it pins numba to one thread.  Here it runs in the test
    # process, so keep the process's NUMBA_NUM_THREADS (numba refuses a changed value once its
    # threads run) and give the thread count back afterwards.
    monkeypatch.setenv("NUMBA_NUM_THREADS", str(numba.config.NUMBA_NUM_THREADS))
    threads = numba.get_num_threads()
    monkeypatch.setattr(numba, "set_num_threads", lambda n: None)

    base = yaml.safe_load(DISK.read_text())
    d = tmp_path / "r"
    first = run_task(base, "r", ["time.t_end=0.002", "output.every=1000"], str(d), submission="s1")
    assert first["status"] == "ok" and first["attempts"] == 1
    mtime = (d / "summary.json").stat().st_mtime_ns
    again = run_task(base, "r", ["time.t_end=0.002", "output.every=1000"], str(d), submission="s1")
    assert again["attempts"] == 1 and (d / "summary.json").stat().st_mtime_ns == mtime
    fresh = run_task(base, "r", ["time.t_end=0.002", "output.every=1000"], str(d), submission="s2")
    assert fresh["attempts"] == 2 and (d / "summary.json").stat().st_mtime_ns != mtime
    assert numba.get_num_threads() == threads


def _fake_rows(matrix, out, **kwargs):
    """run_matrix without Dask: the first run finishes, every other one fails."""
    from porescale.compare.execute import failed_row

    (Path(out) / "runs").mkdir(parents=True, exist_ok=True)
    ok = {"status": "ok", "stable": True, "failure": "", "wall_time_s": 1.0, "steps": 3, "particles": 10,
          "ppe_iterations_mean": float("nan"), "errors": {"position_error_max": 1e-6}, "attempts": 1}
    return [(spec, ok if i == 0 else failed_row("step 3: non-finite velocity", 1))
            for i, spec in enumerate(matrix.runs)]


def test_cli_exits_1_and_counts_the_failed_runs(tmp_path, monkeypatch, capsys):
    """A matrix with a failed run is not a success: exit 1 and one line saying how many failed."""
    from porescale.cli import main
    from porescale.compare import execute

    monkeypatch.setattr(execute, "run_matrix", _fake_rows)
    p = _write(tmp_path, f"base: {DISK}\naxes: {{scene.params.particles_per_radius: [4, 5, 6]}}\n")
    assert main(["compare", str(p), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: 2 of 3 runs failed (reasons in {tmp_path / 'o' / 'results.md'})"]
    monkeypatch.setattr(execute, "run_matrix", lambda m, out, **kw: _fake_rows(m, out)[:1])
    p1 = _write(tmp_path, f"base: {DISK}\naxes: {{scene.params.particles_per_radius: [4]}}\n", "one.yaml")
    assert main(["compare", str(p1), "--out", str(tmp_path / "o1")]) == 0


def test_compile_warm_up_is_timed_apart_once_per_worker(tmp_path, monkeypatch):
    """Each run compiles on its worker before it is timed (a 2-step warm-up of its own config);
    the warm-up's time is the row's compile_time_s, 0 once the worker has compiled for those
    models, and a column of results.csv."""
    import numba
    import yaml

    from porescale.compare import execute
    from porescale.compare.report import write_csv

    monkeypatch.setenv("NUMBA_NUM_THREADS", str(numba.config.NUMBA_NUM_THREADS))
    monkeypatch.setattr(numba, "set_num_threads", lambda n: None)
    monkeypatch.setattr(execute, "_WARMED", set())
    base = yaml.safe_load(DISK.read_text())
    first = execute.run_task(base, "a", ["time.t_end=0.002", "output.every=1000"], str(tmp_path / "a"))
    second = execute.run_task(base, "b", ["time.t_end=0.003", "output.every=1000"], str(tmp_path / "b"))
    assert first["status"] == second["status"] == "ok"
    assert first["compile_time_s"] > 0 and second["compile_time_s"] == 0.0
    assert not list((tmp_path / "a").glob(".warmup-*")), "the warm-up's scratch folder is removed"
    m = load_matrix(_write(tmp_path, f"base: {DISK}\naxes: {{scene.params.particles_per_radius: [4, 5]}}\n"))
    path = write_csv(m, list(zip(m.runs, [first, second])), tmp_path / "results.csv")
    rows = list(csv.DictReader(open(path)))
    assert [float(r["compile_time_s"]) for r in rows] == [first["compile_time_s"], 0.0]


def test_plot_redrawn_from_an_existing_results_csv(tmp_path, capsys):
    """python -m porescale.compare.report RESULTS.csv redraws the work-precision plot without runs."""
    from porescale.compare.report import main, read_csv

    csv_path = ROOT / "docs" / "compare" / "poiseuille_solvers.csv"
    out = tmp_path / "wp.png"
    assert main([str(csv_path), "--out", str(out)]) == 0
    assert out.stat().st_size > 0
    matrix, rows = read_csv(csv_path)
    assert len(rows) == 12 and matrix.title == "PPE solvers on Poiseuille flow (Kunz Sect. 4.1.1, coarse, t* = 1.66)"
    assert all(r["errors"]["velocity_error_mean"] > 0 for _, r in rows)
    assert main([str(tmp_path / "none.csv")]) == 2
    assert capsys.readouterr().err.strip().endswith("no such file (a results.csv of porescale compare)")
