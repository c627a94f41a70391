"""``sins compare SUITE.yaml``: a league of learners across world families."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Annotated, Any

import typer

from sins.cli.support import (
    compile_kernels_once,
    console,
    err_console,
    handle_errors,
    progress,
    safe,
    stop_signals,
)


@handle_errors
def compare_command(
    ctx: typer.Context,
    suite: Annotated[Path, typer.Argument(help="Suite file (.yaml): families, arms, trials.")],
    out: Annotated[
        Path | None,
        typer.Option(help="Results directory (default: out/<suite name>); rerun to continue."),
    ] = None,
    quick: Annotated[
        bool, typer.Option("--quick", help="Run the suite's quick section instead (minutes).")
    ] = False,
    workers: Annotated[
        int | None, typer.Option(min=1, help="Local worker processes (default: every core).")
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="Run on a Dask cluster instead: its scheduler, tcp://HOST:PORT."),
    ] = None,
    batch: Annotated[
        int | None,
        typer.Option(help="Learners each worker runs at once, in lockstep; changes no result."),
    ] = None,
) -> None:
    """Run a league: every arm on every family's judging worlds, each against the
    reference, with the share of the headroom it captures; resumable."""
    from sins.cli.support import check_kind
    from sins.filekind import FileKind
    from sins.league import CompareProgress, run_compare

    check_kind(suite, FileKind.SUITE)
    target = out if out is not None else Path("out") / (suite.stem + ("-quick" if quick else ""))
    state = {"done": 0}
    with stop_signals() as signals, contextlib.ExitStack() as stack:
        bars: dict[str, Any] = {}

        def on_progress(p: CompareProgress) -> None:
            signals.check()
            state["done"] = p.trials_done
            if not bars:
                if p.trials_done < p.trials_total:
                    compile_kernels_once()
                bar = stack.enter_context(progress())
                bars["bar"] = bar
                bars["trials"] = bar.add_task("trials", total=p.trials_total,
                                              completed=p.trials_done, status="")
            bars["bar"].update(bars["trials"], completed=p.trials_done,
                               status=safe(f"{p.family}: {p.arm}"))

        try:
            result = run_compare(suite, target, quick=quick, workers=workers,
                                 scheduler=scheduler, batch=batch, progress=on_progress)
        except KeyboardInterrupt:
            stack.close()
            err_console.print(f"{state['done']} finished trials are kept in {safe(target)}; "
                              "rerun the same command to continue from there")
            raise
    for line in league_lines(result.table):
        console.print(line, highlight=False)
    for path in result.files:
        console.print(f"wrote {safe(path)}", highlight=False)
    ran = result.trials_run
    console.print(f"{ran} trials run now" if ran else "every trial was run before: nothing run",
                  highlight=False)


def league_lines(table: Any) -> list[str]:
    """One line per family and arm: the late median and the verdict."""
    lines = []
    for _, row in table.iterrows():
        verdict = "reference" if row["verdict"] == "reference" else (
            f"{row['verdict']} (×{row['ratio']:.3f}, p {row['p_holm']:.3g})")
        share = row["headroom_share"]
        head = "" if not math.isfinite(share) else f", headroom {share:.0%}"
        lines.append(safe(f"{row['family']}: {row['arm']}: late {row['late_median']:.1f} s, "
                          f"success {row['late_success']:.0%}, {verdict}{head}"))
    return lines
