"""The headline tables on a rich console (the only place the analysis prints)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import pandas as pd
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from sins.analysis import markdown as md
from sins.analysis import verdicts
from sins.analysis.markdown import P_COLUMNS, fmt_num, fmt_p
from sins.analysis.result import ANALYSES, Outcome
from sins.analysis.summary import summary_items


def rich_table(frame: pd.DataFrame, title: str, columns: list[str] | None = None) -> Table:
    """A rich table of ``frame`` with the report's number formatting."""
    cols = columns or [str(c) for c in frame.columns]
    table = Table(title=title, title_justify="left", show_edge=False)
    for c in cols:
        justify: Literal["left", "right"] = (
            "left" if c in {"term", "terms", "source"} else "right")
        table.add_column(escape(md.plain(c)), justify=justify)
    for _, row in frame.iterrows():
        table.add_row(
            *[escape(md.plain(fmt_p(row[c]) if c in P_COLUMNS else fmt_num(row[c])))
              for c in cols]
        )
    return table


def _plain(markdown: str) -> str:
    """A report sentence for the terminal: the text its Markdown shows (no escapes, code
    spans or bold markers), no control characters."""
    return md.unmark(markdown)


def show_headline(o: Outcome, console: Console, report: Path) -> None:
    """Print the summary, coefficients, ANOVA, best subsets and the key verdicts."""
    source = escape(md.plain(o.study.source))
    console.print(f"[bold]Analysis of[/bold] {source}: {len(o.study.trials)} trials, "
                  f"{o.study.n_cells} cell(s), {o.fit.n} medians")
    for item in summary_items(o):
        console.print("• " + _plain(item), markup=False)
    console.print(rich_table(o.tables["coefficients"], "Coefficients"))
    console.print(rich_table(o.tables["anova_regression"], "Regression ANOVA"))
    console.print(_plain(verdicts.model(o)), markup=False)
    if "best_subsets" in o.tables:
        console.print(rich_table(o.tables["best_subsets"], "Best subsets",
                                 ["k", "terms", "r2_adj", "sigma", "cp", "bic", "hierarchical"]))
    for pt in o.surface_points:
        console.print(_plain(verdicts.surface_point(o, pt)), markup=False)
    if "dependence" in o.tables:
        console.print(_plain(verdicts.dependence(o)), markup=False)
    if "categorical" in o.tables:
        console.print(_plain(verdicts.categorical(o)), markup=False)
    for name, why in o.skipped.items():
        console.print(f"[dim]skipped {escape(ANALYSES[name])}: {escape(md.plain(why))}[/dim]")
    console.print(f"Report: {escape(md.plain(report))}")
