"""``sins sweep GRID``: parse options, call :func:`sins.sweep.run_sweep`, render.

Registered on the ``sins`` app by :mod:`sins.cli.app`; ``python -m sins.sweep GRID …``
runs it too. SIGTERM stops a sweep as Ctrl-C does: its workers go, finished learners stay
and the same command resumes.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

import sins
from sins.cli.support import (
    check_kind,
    compile_kernels_once,
    console,
    err_console,
    handle_errors,
    is_debug,
    progress,
    safe,
    stop_signals,
)

if TYPE_CHECKING:  # the sweep's modules load when a sweep runs, not for every command
    from sins.sweep.execute import SweepProgress, SweepSummary


def default_out(grid: Path) -> Path:
    """``out/<grid file stem>``: where a sweep writes without ``--out``."""
    return Path("out") / grid.stem


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def summary_table(summary: SweepSummary) -> Any:
    """A rich table: median time per cell at the first and the last experience level."""
    from rich.table import Table

    first = summary.cells[0].first.experience if summary.cells else 1
    last = summary.cells[0].last.experience if summary.cells else 1
    cells = max(1, len(summary.cells))
    per_cell = summary.learners_total // cells
    table = Table(
        title=f"median time (s) per cell over its {per_cell} learners "
        f"({_count(len(summary.cells), 'cell')}, {_count(summary.learners_total, 'learner')})"
    )
    table.add_column("cell", justify="right")
    for name in summary.label_columns:
        table.add_column(name, justify="right")
    table.add_column(f"E={first}", justify="right")
    table.add_column(f"E={last}", justify="right")
    ends = summary.cells[0].early_late if summary.cells else None
    windows = ends is not None and ends.first[0] != ends.first[1]
    if windows:  # over more than one trial at each end: not the E= columns again
        assert ends is not None
        table.add_column(f"E={ends.first[0]}–{ends.first[1]}", justify="right")
        table.add_column(f"E={ends.last[0]}–{ends.last[1]}", justify="right")
        table.add_column("late/early", justify="right")
    table.add_column(f"reached E={last}", justify="right")
    for cell in summary.cells:
        el = cell.early_late
        table.add_row(
            str(cell.cell),
            *(safe(cell.labels[name]) for name in summary.label_columns),
            f"{cell.first.median:.1f}",
            f"{cell.last.median:.1f}",
            *(
                (f"{el.early:.1f}", f"{el.late:.1f}", f"{el.ratio:.2f}×")
                if windows and el is not None
                else ()
            ),
            f"{cell.last.n_reached}/{cell.last.n}",
        )
    return table


def summary_lines(summary: SweepSummary) -> list[str]:
    """What a sweep resumed and wrote, one line each."""
    lines = []
    if summary.learners_resumed:
        lines.append(
            f"resumed: {summary.learners_resumed} of {summary.learners_total} learners were "
            "already finished"
        )
    if summary.started_by is not None:
        lines.append(
            f"note: {summary.out} was started by sins {summary.started_by}, this is "
            f"{sins.__version__}"
        )
    if summary.libraries_missing:
        lines.append(
            f"note: {summary.libraries_missing} learner(s) finished in an earlier run without "
            "--save-libraries have no library"
        )
    if len(summary.cells) == 1 and summary.cells[0].early_late is not None:
        lines.append(f"median time: {summary.cells[0].early_late.describe()}")
    trials_csv, cells_csv = summary.files[0], summary.files[1]
    lines.append(
        f"wrote {trials_csv} ({summary.trials_total} trials) and {cells_csv} "
        f"({_count(len(summary.cells), 'cell')} × "
        f"{_count(summary.trials_per_learner, 'experience level')})"
    )
    return lines


@handle_errors
def sweep_command(
    ctx: typer.Context,
    grid: Annotated[Path, typer.Argument(help="Grid file (.yaml): factors, worlds, learners.")],
    out: Annotated[
        Path | None,
        typer.Option(help="Results directory (default: out/<grid name>); rerun to resume."),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(min=1, help="Local worker processes (default: every core)."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="Run on a Dask cluster instead: its scheduler, tcp://HOST:PORT."),
    ] = None,
    save_libraries: Annotated[
        bool,
        typer.Option("--save-libraries", help="Also keep each learner's final library (.npz)."),
    ] = False,
    batch: Annotated[
        int | None,
        typer.Option(
            help="Learners each worker runs at once, in lockstep (default: up to 64); "
            "changes no result, only the speed."
        ),
    ] = None,
) -> None:
    """Run a grid of independent learners (per cell, 5 by default → median); resumable."""
    with stop_signals() as signals:
        _sweep(ctx, grid, out, workers, scheduler, save_libraries, batch, signals.check)


DASK_LOGGERS = ("distributed", "tornado", "bokeh", "asyncio")
"""Loggers a Dask client writes through (``distributed`` gives its own handlers at import)."""


@contextlib.contextmanager
def quiet_dask() -> Iterator[None]:
    """Silence the Dask client's loggers for the duration: when the scheduler goes away
    they print tracebacks of reconnection attempts, while the sweep reports the loss
    itself in one line (``--debug`` leaves them on)."""
    import distributed  # noqa: F401 (its import configures the loggers set here)

    names = {
        name
        for name in (*DASK_LOGGERS, *logging.root.manager.loggerDict)
        if name.split(".")[0] in DASK_LOGGERS
    }
    saved = {name: logging.getLogger(name).level for name in names}
    try:
        for name in names:
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
        yield
    finally:
        for name, level in saved.items():
            logging.getLogger(name).setLevel(level)


def _sweep(
    ctx: typer.Context,
    grid: Path,
    out: Path | None,
    workers: int | None,
    scheduler: str | None,
    save_libraries: bool,
    batch: int | None = None,
    check_signals: Callable[[], None] = lambda: None,
) -> None:
    from sins.filekind import FileKind
    from sins.sweep.execute import run_sweep

    check_kind(grid, FileKind.GRID)
    target = out if out is not None else default_out(grid)
    state: dict[str, Any] = {"done": 0, "trials": 0}
    with contextlib.ExitStack() as stack:
        if scheduler is not None and not is_debug(ctx):
            stack.enter_context(quiet_dask())
        # The bar starts with the first report, so bad input prints its one line alone.
        bars: dict[str, Any] = {}

        def on_progress(p: SweepProgress) -> None:
            check_signals()  # a signal whose first raise was lost stops the sweep here
            state["done"], state["trials"] = p.done, p.trials_done
            trials = p.trials_per_learner
            if not bars and p.done < p.total:
                compile_kernels_once()  # the grid checked, before the first trial
            if not bars:
                bar = stack.enter_context(progress())
                bars["bar"] = bar
                resumed = f"{p.resumed} resumed" if p.resumed else ""
                bars["learners"] = bar.add_task(
                    "learners", total=p.total, completed=p.done, status=p.executor
                )
                bars["trials"] = bar.add_task(
                    "trials", total=p.total * trials, completed=p.trials_done, status=resumed
                )
            if p.event == "start":
                return
            bar = bars["bar"]
            if p.event == "learner":
                bar.update(
                    bars["learners"], completed=p.done, status=f"last: {safe(p.last_label)}"
                )
            bar.update(
                bars["trials"],
                completed=p.trials_done,
                status=f"last trial {p.last_time:.1f} s",
            )

        try:
            summary = run_sweep(
                grid,
                target,
                workers=workers,
                scheduler=scheduler,
                save_libraries=save_libraries,
                progress=on_progress,
                batch=batch,
            )
        except KeyboardInterrupt:
            stack.close()
            err_console.print(
                f"{state['trials']} finished trials ({state['done']} whole learners) are kept "
                f"in {safe(target)}; rerun the same command to continue from there"
            )
            raise
    for line in summary.notes:
        err_console.print(f"note: {safe(line)}", highlight=False, soft_wrap=True)
    console.print(summary_table(summary))
    for line in summary_lines(summary):
        console.print(safe(line), highlight=False)
    if summary.learners_run:
        console.print(
            f"{summary.learners_run} learners ({summary.trials_run} trials) in "
            f"{summary.wall_time:.1f} s on {summary.executor}",
            highlight=False,
        )
