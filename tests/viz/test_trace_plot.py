"""``sins trace plot`` draws every trial the trace holds (the last ten of a longer one),
one after the other on one time axis, each labelled by its experience."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.figure import Figure
from typer.testing import CliRunner

import sins.viz.plots as splots
from sins.cbr.trace import CycleRecord, read_trace, trace_csv
from sins.cli import app

PNG = b"\x89PNG\r\n\x1a\n"


def _rows(experiences: range, cycles: int = 6) -> list[dict[str, Any]]:
    rows = []
    for e in experiences:
        for k in range(1, cycles + 1):
            rows.append(CycleRecord(
                experience=e, time=float(k), case=e % 3, position=k, rho=0.2, reward=0.8,
                collisions=0, good=k % 3 != 0, action="explore" if k == 2 else "reinforce",
                extended=False, expected=0.5, next_case=e % 3, next_position=k + 1, sm=0.1,
                created=k == 1, n_cases=3, gains_used=(0.5, 1.0, 0.3, 10.0),
                gains_next=(0.5, 1.0, 0.3, 10.0)).row())
    return rows


def _trace(tmp_path: Path, experiences: range) -> Path:
    path = tmp_path / "trace.csv"
    path.write_text(trace_csv(_rows(experiences)))
    return path


@pytest.fixture
def captured(monkeypatch: pytest.MonkeyPatch) -> list[Figure]:
    figures: list[Figure] = []
    monkeypatch.setattr(splots, "save_figure", lambda fig, path, *a, **k: figures.append(fig))
    return figures


def _segments(fig: Figure) -> list[tuple[float, float]]:
    """The time span of each gain line of the top panel (one per trial drawn)."""
    return [(float(np.min(line.get_xdata())), float(np.max(line.get_xdata())))
            for line in fig.axes[0].get_lines() if line.get_linestyle() == "-"]


def test_every_traced_trial_is_drawn_after_the_one_before(tmp_path: Path,
                                                          captured: list[Figure]) -> None:
    frame = read_trace(_trace(tmp_path, range(1, 4)))
    assert splots.plot_trace(frame, tmp_path / "t.png") == [1, 2, 3]
    fig = captured[0]
    assert _segments(fig) == [(1.0, 6.0), (7.0, 12.0), (13.0, 18.0)]  # no trial over another
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels == ["E = 1", "E = 2", "E = 3"]
    assert "experience 1–3 (18 control intervals)" in fig.get_suptitle()
    legend = [t.get_text() for t in fig.axes[4].get_legend().get_texts()]
    assert len(legend) == len(set(legend))  # each mark named once, not once per trial


def test_a_long_trace_draws_its_last_ten_and_one_trial_on_request(
        tmp_path: Path, captured: list[Figure]) -> None:
    frame = read_trace(_trace(tmp_path, range(1, 14)))
    assert splots.plot_trace(frame, tmp_path / "t.png") == list(range(4, 14))
    assert len(_segments(captured[0])) == 10
    assert splots.plot_trace(frame, tmp_path / "t.png", experience=2) == [2]
    assert len(_segments(captured[1])) == 1 and not captured[1].axes[0].texts
    assert captured[1].axes[-1].get_xlabel().startswith("time in trial")


def test_cli_says_which_trials_it_drew_and_when_it_left_some_out(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TERM", "dumb")
    monkeypatch.delenv("COLUMNS", raising=False)
    runner, png = CliRunner(), tmp_path / "t.png"
    result = runner.invoke(app, ["trace", "plot", str(_trace(tmp_path, range(1, 4))),
                                 "-o", str(png)])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == f"wrote {png} (experience 1–3)" and not result.stderr
    assert png.read_bytes().startswith(PNG)
    result = runner.invoke(app, ["trace", "plot", str(_trace(tmp_path, range(1, 26))),
                                 "-o", str(png)])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == f"wrote {png} (experience 16–25)"
    assert result.stderr.strip() == ("note: the trace holds 25 trials; drew the last 10 "
                                     "(--experience N draws any one)")
    result = runner.invoke(app, ["trace", "plot", str(tmp_path / "trace.csv"), "-o", str(png),
                                 "--experience", "3"])
    assert result.stdout.strip() == f"wrote {png} (experience 3)" and not result.stderr

