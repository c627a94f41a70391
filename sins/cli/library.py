"""``sins library show|plot`` (case libraries) and ``sins trace plot`` (a learner's trace)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from sins.cli.support import (
    check_kind,
    command,
    console,
    err_console,
    handle_errors,
    safe,
    sins_typer,
)
from sins.filekind import FileKind

library_app = sins_typer(help="Inspect case libraries (.npz).", no_args_is_help=True)
trace_app = sins_typer(help="Draw a learner's trace (sins run --trace).", no_args_is_help=True)


def _load_any_library(path: Path) -> Any:
    from sins.cbr.library import load_library

    check_kind(path, FileKind.LIBRARY)
    return load_library(path)


@command(library_app, "show")
@handle_errors
def library_show(
    ctx: typer.Context,
    library: Annotated[Path, typer.Argument(help="Case library (.npz).")],
    cases: Annotated[
        int, typer.Option(min=0, help="How many cases to list (most used first).")
    ] = 20,
) -> None:
    """Summarise a case library: shape, cases, lengths, use counts, match statistics."""
    from sins.cbr.summary import COLUMNS_CAPTION, library_summary

    lib = _load_any_library(library)
    head, rows = library_summary(lib, limit=cases)
    for line in head:
        console.print(safe(line), highlight=False)
    if rows:
        table = Table(title="cases (most used first)")
        for col in rows[0]:
            table.add_column(col, justify="right")
        for row in rows:
            table.add_row(*(safe(v) for v in row.values()))
        console.print(table)
        console.print(COLUMNS_CAPTION, style="dim", highlight=False, markup=False)


@command(library_app, "plot")
@handle_errors
def library_plot(
    ctx: typer.Context,
    library: Annotated[Path, typer.Argument(help="Case library (.npz).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")],
    case: Annotated[
        int | None, typer.Option(help="Case index (default: the most used case).")
    ] = None,
) -> None:
    """Draw one case as the paper's Fig. 3: the eight time histories."""
    from sins.cbr.summary import plot_library_case

    lib = _load_any_library(library)
    index = plot_library_case(lib, output, case)
    console.print(f"wrote {safe(output)} (case {index})")


@command(trace_app, "plot")
@handle_errors
def trace_plot(
    ctx: typer.Context,
    trace: Annotated[Path, typer.Argument(help="A trace written by 'sins run --trace'.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")],
    experience: Annotated[
        int | None,
        typer.Option(min=1, help="Draw only the trial of this experience (default: every "
                     "trial the trace holds)."),
    ] = None,
) -> None:
    """Draw the trials of a trace one after the other: gains in use, reward and learning
    decisions, case used (of a long trace, the last 10)."""
    from sins.cbr.trace import read_trace
    from sins.viz.plots import plot_trace

    check_kind(trace, FileKind.TRACE)

    frame = read_trace(trace)
    drawn = plot_trace(frame, output, experience)
    held = frame["experience"].nunique()
    which = f"experience {drawn[0]}" + (f"–{drawn[-1]}" if len(drawn) > 1 else "")
    console.print(f"wrote {safe(output)} ({which})")
    if experience is None and len(drawn) < held:
        err_console.print(f"note: the trace holds {held} trials; drew the last {len(drawn)} "
                          "(--experience N draws any one)", highlight=False)
