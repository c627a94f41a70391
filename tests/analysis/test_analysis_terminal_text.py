"""``sins analyze`` on a terminal shows what the report's Markdown reads as (``|grad|``),
while ``report.md`` keeps the escaping that makes it valid Markdown (``\\|grad\\|``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from sins.analysis import markdown as md
from sins.analysis.synthetic import make_study1
from sins.cli import app


@given(st.text(max_size=40))
def test_the_terminal_reads_back_every_escaped_text_and_name(value: str) -> None:
    assert md.unmark(md.text(value)) == md.plain(value)
    assert md.unmark(md.name(value)) == md.plain(value)


def test_bold_code_and_entities_are_dropped_but_literal_text_stays() -> None:
    sentence = f"**Warning:** {md.name('max_cases')} and {md.text('a<b & |c| *d* `e`')}"
    assert md.unmark(sentence) == "Warning: max_cases and a<b & |c| *d* `e`"


def test_analyze_prints_bars_on_the_terminal_and_escapes_them_in_the_report(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TERM", "dumb")
    monkeypatch.delenv("COLUMNS", raising=False)
    results = tmp_path / "results"
    results.mkdir()
    trials = make_study1(1, experiences=6, learners=3).rename(columns={"max_cases": "|grad|"})
    trials.to_csv(results / "trials.csv", index=False)
    result = CliRunner().invoke(app, ["analyze", str(results)])
    assert result.exit_code == 0, result.output
    shown = result.stdout
    assert "factors varied: |grad|, max_case_size." in shown
    assert "Significant at 0.05: |grad|, experience, |grad|:experience" in shown
    assert "\\|" not in shown and "`" not in shown and "**" not in shown
    report = (results / "report" / "report.md").read_text(encoding="utf-8")
    assert "factors varied: \\|grad\\|, `max_case_size`." in report
    assert "| \\|grad\\| | numeric |" in report  # a table row of the report, still one cell
    assert "|grad|" not in report.replace("\\|grad\\|", "")
