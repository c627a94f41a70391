"""``sins run --trace`` and ``sins trace plot`` from the command line; ``--config paper``."""

from __future__ import annotations

import csv
from pathlib import Path

from typer.testing import CliRunner

from sins.cbr.trace import TRACE_COLUMNS
from sins.cli import app

PNG = b"\x89PNG\r\n\x1a\n"
runner = CliRunner()


def invoke(*args: object):
    return runner.invoke(app, [str(a) for a in args])


def one_line_error(result, fragment: str) -> None:
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], lines


def test_run_writes_a_trace_and_trace_plot_draws_it(
    tiny_world_file: Path, short_config_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    trace = tmp_path / "trace.csv"
    result = invoke(
        "run",
        tiny_world_file,
        "--trials",
        2,
        "--out",
        out,
        "--config",
        short_config_file,
        "--trace",
        trace,
    )
    assert result.exit_code == 0, (result.stdout, result.stderr)
    assert f"wrote {trace}" in result.stdout
    with trace.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows and list(rows[0]) == list(TRACE_COLUMNS)
    assert {r["experience"] for r in rows} == {"1", "2"}
    png = tmp_path / "trace.png"
    result = invoke("trace", "plot", trace, "-o", png, "--experience", 1)
    assert result.exit_code == 0, (result.stdout, result.stderr)
    assert png.read_bytes().startswith(PNG)
    one_line_error(invoke("trace", "plot", trace, "-o", png, "--experience", 9), "experience 9")
    one_line_error(invoke("trace", "plot", tmp_path / "nope.csv", "-o", png), "no such file")
    one_line_error(invoke("trace", "plot", trace, "-o", tmp_path / "t.jpg"), "PNG")


def test_trace_is_refused_for_fixed_gains_and_odd_names(
    tiny_world_file: Path, tmp_path: Path
) -> None:
    one_line_error(
        invoke(
            "run",
            tiny_world_file,
            "--learner", "fixed",
            "--out",
            tmp_path / "o",
            "--trace",
            tmp_path / "t.csv",
        ),
        "--trace records SINS' learning cycles; the fixed learner has none",
    )
    one_line_error(
        invoke("run", tiny_world_file, "--out", tmp_path / "o", "--trace", tmp_path / "t.txt"),
        ".csv",
    )
    assert not (tmp_path / "o" / "trials.csv").exists()


def test_config_paper_names_the_shipped_configuration(
    tiny_world_file: Path, tmp_path: Path
) -> None:
    result = invoke(
        "run",
        tiny_world_file,
        "--trials",
        1,
        "--time-limit",
        10,
        "--out",
        tmp_path / "o",
        "--config",
        "paper",
    )
    assert result.exit_code == 0, (result.stdout, result.stderr)
    one_line_error(
        invoke("run", tiny_world_file, "--out", tmp_path / "p", "--config", "papr"),
        "papr",
    )
