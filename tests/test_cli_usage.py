"""How ``sins`` reads to a new user (issue 13, *The CLI*): help that shows no value for a
flag and names arguments as ``WORLD_FILE``, paragraphs unbroken at any width, one-line
usage errors (exit 2), ``--debug`` keeping the exit code, and ``sins run GRID`` pointing at
``sins sweep``. Through the console script's ``main`` and in subprocesses, as a user runs it."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import sins
from sins.cli import main

REPO = Path(sins.__file__).resolve().parents[1]


def _sins(*args: str, columns: str | None = None) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    env["TERM"] = "dumb"
    if columns is not None:
        env["COLUMNS"] = columns
    return subprocess.run(
        [sys.executable, "-m", "sins.cli", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        cwd=REPO,
    )


def _exit(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as done:
        main(args)
    out, err = capsys.readouterr()
    code = done.value.code
    return (code if isinstance(code, int) else 0), out, err


@pytest.mark.parametrize("columns", [None, "80", "120"])
def test_run_help_shows_flags_without_a_value_and_the_argument_in_capitals(
    columns: str | None,
) -> None:
    result = _sins("run", "--help", columns=columns)
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert "Usage: sins run [OPTIONS] WORLD_FILE" in text
    assert "{world_file}" not in text and "<bool>" not in text
    assert re.search(r"--plot\s+Write paths.png", text), text
    assert re.search(r"--learner\s+<str>\s+Who sets the gains", text), text
    assert "--static" not in text and "--tuner" not in text  # deprecated: hidden
    # The docstring's second paragraph is reflowed, not broken where the source broke it.
    flat = " ".join(line.strip(" │") for line in text.splitlines())
    assert "saved after every trial, so learning continues" in re.sub(r"\s+", " ", flat)
    assert not re.search(r"every\s*\n\s*trial,\s*\n", text)


def test_every_command_help_has_no_bool_metavar(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # Through main in this process (the help text is the question, not the process; the
    # subprocess tests above cover ``sins run --help`` as a user runs it), in _sins's
    # environment.
    monkeypatch.delenv("COLUMNS", raising=False)
    monkeypatch.delenv("LINES", raising=False)
    monkeypatch.setenv("TERM", "dumb")
    for args in (["--help"], ["sweep", "--help"], ["robot", "--help"], ["world", "generate",
                 "--help"], ["reproduce", "--help"], ["analyze", "--help"]):
        code, out, err = _exit(args, capsys)
        assert code == 0, (args, err)
        assert "Usage: sins" in out, (args, out)
        assert "<bool>" not in out and "{" not in out.split("\n\n")[0], args


def test_a_usage_error_is_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = _exit(["run", "--seed", "-1", "w.yaml"], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "--seed" in lines[0] and "sins run --help" in lines[0]
    code, _, err = _exit(["run", "--plot", "true"], capsys)  # a flag takes no value
    assert code == 2 and err.strip().splitlines() == ["error: true: no such file"], err
    code, _, err = _exit(["run", "--static", "true"], capsys)  # deprecated, still a flag
    assert code == 2, err
    assert err.strip().splitlines() == [
        "warning: --static is deprecated; use --learner fixed",
        "error: true: no such file",
    ], err


def test_debug_keeps_the_exit_code_of_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["world", "show", str(tmp_path / "nope.yaml"), "-o", str(tmp_path / "x.png")]
    code, _, err = _exit(args, capsys)
    assert code == 2 and "Traceback" not in err
    code, _, err = _exit(["--debug", *args], capsys)
    assert code == 2
    assert "Traceback (most recent call last)" in err and "no such file" in err


def test_a_sweep_grid_given_to_run_suggests_sweep(capsys: pytest.CaptureFixture[str]) -> None:
    grid = REPO / "experiments" / "smoke.yaml"
    code, _, err = _exit(["run", str(grid), "--out", "/nonexistent/x"], capsys)
    assert code == 2
    assert f"run it with: sins sweep {grid}" in err and "unknown key" not in err


def test_python_m_sins_sweep_still_runs_the_sweep_command() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "sins.sweep", "--help"], capture_output=True, text=True,
        timeout=120, env={**os.environ, "TERM": "dumb"},
    )
    assert result.returncode == 0, result.stderr
    assert "Usage: sins sweep [OPTIONS] GRID" in result.stdout
