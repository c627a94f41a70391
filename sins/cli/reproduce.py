"""``sins reproduce --out DIR``: parse options, call :func:`sins.reproduce.reproduce`,
show one progress bar over the whole plan, print where the report is.

A bar is redrawn in place, which only a terminal can show: written to a pipe or a log,
rich prints it once, when it stops, so the minutes of a full plan would pass in silence.
There the command prints one line per stage as the stage finishes instead.

Registered on the ``sins`` app by :mod:`sins.cli.app`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from sins.cli.console import clean
from sins.cli.support import (
    check_kind,
    compile_kernels_once,
    console,
    err_console,
    handle_errors,
    stop_signals,
    time_elapsed,
)
from sins.config import preset_list
from sins.filekind import FileKind

if TYPE_CHECKING:
    from sins.reproduce import ReproduceProgress


@handle_errors
def reproduce_command(
    ctx: typer.Context,
    out: Annotated[
        Path, typer.Option(help="Output directory; rerun the same command to resume.")
    ] = Path("out/reproduction"),
    quick: Annotated[
        bool,
        typer.Option("--quick", help="The same plan at a reduced size (minutes), to check "
                     "the pipeline."),
    ] = False,
    config: Annotated[
        str,
        typer.Option(help=f"Configuration reproduced: {preset_list()}, or a YAML file."),
    ] = "paper",
    workers: Annotated[
        int | None, typer.Option(min=1, help="Local worker processes (default: every core).")
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option(help="Run the sweeps on a Dask cluster: tcp://HOST:PORT.")
    ] = None,
    alpha: Annotated[
        float, typer.Option(help="Significance level of the verdicts and intervals.")
    ] = 0.05,
) -> None:
    """Reproduce the paper's section 5 (studies 1–3, 5.5, 5.9, Fig. 2) and write
    DIR/reproduction.md: each finding beside the paper's, with a verdict."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TaskID, TextColumn

    from sins.errors import InputError
    from sins.reproduce import reproduce

    if workers is not None and scheduler is not None:
        raise InputError("give --workers or --scheduler, not both (a cluster has its own workers)")
    check_kind(Path(config), FileKind.CONFIG)
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("trials"), *time_elapsed())
    # The bar starts with the first progress report: what reproduce refuses up front (a bad
    # --config, --alpha, --out) is one line with no empty bar before it.
    bar = Progress(*columns, console=err_console, transient=False)
    task: TaskID | None = None
    signals = stop_signals()
    lines = not err_console.is_terminal  # a bar only where it can be redrawn
    started: list[bool] = []

    def on_progress(p: ReproduceProgress) -> None:
        nonlocal task
        signals.check()  # a signal whose first raise was lost stops here
        if not started:
            started.append(True)
            compile_kernels_once()  # the options checked, before the first trial
        if lines:
            if p.finished:
                err_console.print(stage_line(p), highlight=False, markup=False,
                                  soft_wrap=True)
            return
        if task is None:
            bar.start()
            task = bar.add_task("reproduce", total=None)
        bar.update(task, completed=p.done, total=p.total, description=p.stage)

    try:
        with signals:
            result = reproduce(out, quick=quick, config=config, workers=workers,
                               scheduler=scheduler, alpha=alpha, progress=on_progress)
    finally:
        if task is not None:  # a bar never started would still print an empty line
            bar.stop()
    counts = result.findings["verdict"].value_counts().to_dict()
    shown = ", ".join(f"{n} {k}" for k, n in counts.items())
    console.print(f"{len(result.findings)} findings: {shown}", soft_wrap=True, highlight=False)
    console.print(f"wrote {result.report} ({result.wall_time / 60:.1f} min)", soft_wrap=True,
                  highlight=False, markup=False)


def stage_line(p: ReproduceProgress) -> str:
    """The line a finished stage prints where no bar can be drawn: its name, the trials it
    ran (and kept from an earlier run), its time and, last, what it is."""
    if p.ran and p.kept:
        did = f"ran {p.ran} trials ({p.kept} kept from an earlier run)"
    elif p.ran:
        did = f"ran {p.ran} trials"
    else:
        did = f"kept its {p.kept} trials from an earlier run"
    return (f"{clean(p.stage)}: {did} in {p.seconds:.1f} s ({p.done}/{p.total} trials of "
            f"the plan) — {clean(p.title)}")
