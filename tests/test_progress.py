"""Progress and logging of a run: the progress bar on an 80-column terminal (a pseudo-terminal),
the plan off a piped stdout, ``run.log``, ``--version``, ``--threads``, ``-q`` / ``-v``."""

from __future__ import annotations

import fcntl
import io
import logging
import os
import pty
import re
import select
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from porescale import logs
from porescale.cli import main
from porescale.progress import Progress

ROOT = Path(__file__).resolve().parents[1]
DROP = ["run", str(ROOT / "configs" / "two_phase" / "static_drop.yaml"), "--set", "scene.params.particles_across=20"]
CSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def _env(**extra) -> dict:
    env = dict(os.environ, **extra)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.pop("PORESCALE_TRACEBACK", None)
    return env


def run_in_terminal(argv: list[str], columns: int = 80, timeout: float = 180.0) -> tuple[int, str]:
    """(exit status, everything written) of ``argv`` with stdin, stdout and stderr on a
    pseudo-terminal of ``columns`` columns."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
    proc = subprocess.Popen(argv, stdin=slave, stdout=slave, stderr=slave, cwd=ROOT, close_fds=True,
                            env=_env(COLUMNS=str(columns), LINES="24"))
    os.close(slave)
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.5)
            if not ready:
                continue
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: every writer closed its end
                break
            if not data:
                break
            chunks.append(data)
        else:
            proc.kill()
            raise AssertionError("the run did not end in time: " + b"".join(chunks).decode(errors="replace")[-2000:])
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    return proc.returncode, b"".join(chunks).decode("utf-8", errors="replace")


def screen_lines(text: str, columns: int) -> tuple[list[str], list[str]]:
    """The lines a terminal of ``columns`` columns keeps from ``text``, where a carriage return
    goes back to the start of the line and the next text overwrites it; and the lines that were
    wider than ``columns`` when a carriage return came: a terminal wrapped them, the carriage
    return went back to the start of the last row only, and the rows above stay behind (stale).
    A long line ended by a newline (the plan) just wraps."""
    lines, line, col, widest, stale = [], [], 0, 0, []
    for ch in CSI.sub("", text.replace("\r\n", "\n")):  # the terminal's ONLCR: \n -> \r\n
        if ch == "\n":
            lines.append("".join(line).rstrip())
            line, col, widest = [], 0, 0
        elif ch == "\r":
            if widest > columns:
                stale.append("".join(line).rstrip())
            col = 0
        else:
            if col < len(line):
                line[col] = ch
            else:
                line.append(ch)
            col += 1
            widest = max(widest, col)
    if line:
        lines.append("".join(line).rstrip())
    return lines, stale


def test_progress_on_an_80_column_terminal(tmp_path):
    out = tmp_path / "drop"
    rc, text = run_in_terminal([sys.executable, "-m", "porescale", *DROP, "--set", "time.max_steps=30",
                                "--out", str(out)], columns=80)
    lines, stale = screen_lines(text, 80)
    print("\n".join(lines[-8:]))  # the final screen, in the report of a failure
    assert rc == 0, text[-3000:]
    assert not stale, stale  # no progress update wrapped: none left a stale line behind
    assert "compiling numba kernels" in text  # the start-up phase is shown
    bars = [ln for ln in lines if "%|" in ln]
    assert len(bars) == 1, bars  # every update overwrote the one line of the bar
    assert len(bars[0]) <= 80, bars
    assert "step 30/30" in bars[-1] and "100%" in bars[-1], bars[-1]
    assert lines.index(bars[-1]) < next(i for i, ln in enumerate(lines) if ln.startswith("finished:"))
    assert any(ln.startswith("plan:") for ln in lines)  # stdout is a terminal: the plan is printed
    assert (out / "run.log").is_file()


def test_piped_stdout_has_the_results_only_and_run_log_has_everything(tmp_path):
    out = tmp_path / "drop"
    r = subprocess.run([sys.executable, "-m", "porescale", *DROP, "--set", "time.max_steps=3", "--out", str(out)],
                       cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    assert "plan:" not in r.stdout and "porescale run: scene" not in r.stdout and "note:" not in r.stdout
    assert r.stdout.startswith("finished: 3 steps"), r.stdout
    assert "plan:" in r.stderr and "porescale run: scene static_drop" in r.stderr  # logged at INFO
    assert "\r" not in r.stderr and "compiling" not in r.stderr  # no progress when stderr is not a terminal
    log = (out / "run.log").read_text()
    for text in ("DEBUG", "command: porescale run", "plan:", "note: drop", "finished: 3 steps", "output: "):
        assert text in log, text
    q = subprocess.run([sys.executable, "-m", "porescale", "-q", *DROP, "--set", "time.max_steps=2", "--out",
                        str(tmp_path / "q")], cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=180)
    assert q.returncode == 0 and q.stderr == "", q.stderr  # -q: warnings and errors only
    assert "plan:" in (tmp_path / "q" / "run.log").read_text()


def test_version(capsys):
    from porescale import __version__

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"porescale {__version__}"


@pytest.mark.parametrize("argv", [DROP, ["compare", str(ROOT / "configs" / "compare" / "poiseuille_solvers.yaml")],
                                  ["validate", "--case", "rotating_disk"]])
@pytest.mark.parametrize("n", [0, 100000])
def test_threads_out_of_range_is_one_line(argv, n, tmp_path, capsys):
    code = main(argv + ["--threads", str(n), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: --threads {n}:"), err
    assert not (tmp_path / "o").exists()


def test_global_flags_before_or_after_the_command():
    from porescale.cli import build_parser

    p = build_parser()
    assert p.parse_args(["-v", "plugins"]).verbosity == 1
    assert p.parse_args(["plugins", "-q"]).verbosity == -1
    assert p.parse_args(["plugins"]).verbosity == 0
    assert p.parse_args(DROP + ["--threads", "1", "-v"]).threads == 1


# ---- the Progress object and the run log, without a run ---------------------------------------
class _Tty(io.StringIO):
    def isatty(self):
        return True


def _sim(step, time_, dt, t_end=1.0, max_steps=None):
    return SimpleNamespace(step_count=step, time=time_, dt=dt,
                           config=SimpleNamespace(time=SimpleNamespace(t_end=t_end, max_steps=max_steps)))


def test_progress_counts_the_limit_that_ends_the_run_first_and_completes_it():
    stream = _Tty()
    p = Progress(1.0, mode="auto", stream=stream, min_interval=0.0)
    p.start(_sim(0, 0.0, 0.0, t_end=1.0, max_steps=30))
    assert "compiling numba kernels" in stream.getvalue()
    p.update(_sim(1, 0.001, 0.001, max_steps=30))  # 999 more steps to t_end: max_steps ends it
    assert p.limit == "steps" and "step 1/30" in stream.getvalue()
    p.update(_sim(2, 0.5, 0.499, max_steps=30))  # now t_end comes first
    assert p.limit == "time"
    p.close("max_steps", _sim(30, 0.6, 0.01, max_steps=30))
    last = stream.getvalue().replace("\r", "\n").strip().splitlines()[-1]
    assert "step 30/30" in last and "100%" in last, last
    p.close()  # idempotent
    q = Progress(2.0, mode="auto", stream=io.StringIO())  # not a terminal: silent
    q.start(_sim(0, 0.0, 0.0, t_end=2.0))
    q.update(_sim(1, 0.1, 0.1, t_end=2.0))
    q.close("finished")
    assert q.stream.getvalue() == ""


def test_progress_at_t_end_ends_at_100_percent():
    stream = _Tty()
    p = Progress(2.0, mode="on", stream=stream, min_interval=10.0)
    p.start(_sim(0, 0.0, 0.0, t_end=2.0))
    p.update(_sim(1, 0.1, 0.1, t_end=2.0))
    p.update(_sim(20, 2.0, 0.1, t_end=2.0))  # throttled: not shown
    p.close("finished", _sim(20, 2.0, 0.1, t_end=2.0))
    last = stream.getvalue().replace("\r", "\n").strip().splitlines()[-1]
    assert "t 2/2 s" in last and "100%" in last, last


def test_run_log_gets_debug_and_leaves_the_other_handlers_as_they_were(tmp_path, capsys):
    log = logging.getLogger("porescale.test_progress")
    root = logging.getLogger()
    seen: list[str] = []

    class Keep(logging.Handler):
        def emit(self, record):
            seen.append(record.getMessage())

    keep = Keep()
    root.addHandler(keep)
    level = logs.log.level
    logs.log.setLevel(logging.WARNING)
    try:
        with logs.run_log(tmp_path, preamble="plan: none") as path:
            with logs.run_log(tmp_path):  # re-entrant: the engine's call inside the CLI's
                log.debug("a debug line")
                log.warning("a warning")
        with pytest.raises(RuntimeError):
            with logs.run_log(tmp_path, append=True):
                raise RuntimeError("boom")
        assert logs.log.level == logging.WARNING and logs.log.propagate  # as before the run logs
    finally:
        root.removeHandler(keep)
        logs.log.setLevel(level)
    text = path.read_text()
    assert "plan: none" in text and "a debug line" in text and "a warning" in text
    assert "the run ended with RuntimeError: boom" in text
    assert seen == ["a warning"]  # the root handler saw what it saw before: no debug, no file-only lines
    assert not any(isinstance(h, logging.FileHandler) for h in logs.log.handlers)
