"""``sins run WORLD_FILE``: trials of one agent in one world (:mod:`sins.runner`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from rich.table import Table

from sins.cli.support import (
    StopSignals,
    check_kind,
    compile_kernels_once,
    console,
    err_console,
    error_line,
    handle_errors,
    progress,
    safe,
    warn_line,
)
from sins.config import preset_list
from sins.errors import InputError


def deprecated_learner(learner: str | None, static: bool, tuner: str | None) -> str | None:
    """``--learner``, from the spellings it replaced (``--static``: ``fixed``; ``--tuner
    NAME``: ``NAME``), each with a warning line; two that disagree are refused."""
    chosen = {"--learner": learner}
    if static:
        warn_line("--static is deprecated; use --learner fixed")
        chosen["--static"] = "fixed"
    if tuner is not None:
        warn_line(f"--tuner is deprecated; use --learner {safe(tuner)}")
        chosen["--tuner"] = tuner
    named = {flag: kind for flag, kind in chosen.items() if kind is not None}
    if len(set(named.values())) > 1:
        raise InputError(
            "choose the learner once: " + ", ".join(f"{f} {k}" for f, k in named.items())
        )
    return next(iter(named.values()), None)


def parse_params(text: str) -> dict[str, float]:
    """``--params`` as ``0.5,1.5,0.5,10`` or ``obstacle_gain=0.5,goal_gain=1.5`` (short
    names ``Go, Gg, Gn, Pn`` work too)."""
    from sins.agent.params import PARAM_NAMES
    from sins.config import ParamsConfig, check_field

    short = dict(zip(("go", "gg", "gn", "pn"), PARAM_NAMES, strict=True))
    parts = [p.strip() for p in text.split(",") if p.strip()]
    if not parts:
        raise InputError(
            f"--params {text!r}: no values; give {len(PARAM_NAMES)} numbers "
            f"({', '.join(PARAM_NAMES)}) or name=value pairs"
        )
    if all("=" not in p for p in parts):
        if len(parts) != len(PARAM_NAMES):
            raise InputError(
                f"--params needs {len(PARAM_NAMES)} numbers ({', '.join(PARAM_NAMES)}), "
                f"got {len(parts)}"
            )
        pairs = list(zip(PARAM_NAMES, parts, strict=True))
    else:
        pairs = []
        for p in parts:
            if "=" not in p:
                raise InputError(f"--params: '{p}' is not name=value")
            k, v = (s.strip() for s in p.split("=", 1))
            pairs.append((short.get(k.lower(), k), v))
    out: dict[str, float] = {}
    for k, v in pairs:
        if k not in PARAM_NAMES:
            import difflib

            close = difflib.get_close_matches(k, PARAM_NAMES, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise InputError(
                f"--params: unknown parameter '{k}'{hint} (parameters: {', '.join(PARAM_NAMES)})"
            )
        if k in out:
            raise InputError(f"--params: {k} is given twice")
        try:
            value = float(v)
        except ValueError:
            raise InputError(f"--params: {k}={v!r} is not a number") from None
        out[k] = check_field(ParamsConfig, k, value, f"--params {k}")
    return out


@handle_errors
def run(
    ctx: typer.Context,
    world_file: Annotated[Path, typer.Argument(help="World file (.yaml).")],
    trials: Annotated[int, typer.Option(min=1, help="Number of trials.")] = 1,
    seed: Annotated[int, typer.Option(min=0, help="Root random seed.")] = 0,
    out: Annotated[Path, typer.Option(help="Output directory.")] = Path("out/run"),
    learner: Annotated[
        str | None,
        typer.Option(
            help="Who sets the gains: sins (case-based reasoning, the default), momentum "
            "(Learning Momentum; no --library), tpe or cmaes (a black-box optimiser of the "
            "four gains, one setting per trial), fixed (fixed gains, no learning), or gains "
            "found offline by sins policy train: tuned (fixed) or policy (situation-"
            "dependent), each with --policy FILE. Replaces the configuration's learner (with "
            "its defaults, unless the file names it)."
        ),
    ] = None,
    static: Annotated[
        bool,
        typer.Option("--static", hidden=True, help="Deprecated: --learner fixed."),
    ] = False,
    library: Annotated[
        Path | None,
        typer.Option(
            help="The learner's file (.npz; SINS' case library, a tuner's history): loaded "
            "if it exists, saved after each trial."
        ),
    ] = None,
    policy: Annotated[
        Path | None,
        typer.Option(
            help="The file of --learner policy or tuned (.npz, written by sins policy "
            "train): sets learner.policy."
        ),
    ] = None,
    fresh: Annotated[
        bool,
        typer.Option(
            "--fresh", help="Start --library from empty and replace results already in --out."
        ),
    ] = False,
    config: Annotated[
        Path | None,
        typer.Option(
            help=f"Configuration file (.yaml), or a shipped one: {preset_list()} (paper: "
            "the paper's learning rules; see docs/design.md)."
        ),
    ] = None,
    params: Annotated[
        str | None,
        typer.Option(
            help="Gains: 'Go,Gg,Gn,Pn' (obstacle, goal, noise gain, noise persistence) or "
            "'obstacle_gain=0.3,Gg=2,...'. Fixed gains' gains; every learner starts from them."
        ),
    ] = None,
    time_limit: Annotated[
        float | None, typer.Option(help="Seconds per trial (overrides config).")
    ] = None,
    plot: Annotated[
        bool, typer.Option("--plot", help="Write paths.png (paths + learning curve).")
    ] = False,
    animate: Annotated[
        Path | None, typer.Option(help="Render the last trial as an animated GIF.")
    ] = None,
    trace: Annotated[
        Path | None,
        typer.Option(
            help="Write the learner's control cycles (case, ρ, decision, gains) as a CSV; "
            "draw it with 'sins trace plot'."
        ),
    ] = None,
    wait: Annotated[
        bool,
        typer.Option(
            "--wait",
            help="If another run is using --library or --out, wait for it to finish "
            "instead of refusing.",
        ),
    ] = False,
    tuner: Annotated[
        str | None,
        typer.Option(hidden=True, help="Deprecated: --learner NAME."),
    ] = None,
) -> None:
    """Run trials of one learner in a world, learning across them (--learner fixed: fixed
    gains).

    With --library the case library is loaded if it exists and saved after every trial, so
    learning continues across invocations; without it, it lives for this run only. After a
    crash or Ctrl-C, the same command finishes the --trials it was asked (counted from the
    library's experience when it first started; rows keep their numbers); once finished, it
    runs nothing and shows what it wrote (another --trials or --out runs more). A learner
    without --library cannot continue (its cases were in memory). See docs/reliability.md.
    """
    from sins.config import MAX_SEED, MAX_TRIALS, TrialConfig, check_field, check_number
    from sins.errors import LockBusy
    from sins.filekind import FileKind
    from sins.runner import RunRequest, execute_run, prepare_run

    check_kind(world_file, FileKind.WORLD)
    for path, kind in ((config, FileKind.CONFIG), (library, FileKind.LIBRARY)):
        if path is not None:
            check_kind(path, kind)
    check_number(trials, "--trials", 1, MAX_TRIALS, integer=True)
    check_number(seed, "--seed", 0, MAX_SEED, integer=True)
    if time_limit is not None:
        check_field(TrialConfig, "time_limit", time_limit, "--time-limit", unit="s")
    learner = deprecated_learner(learner, static, tuner)
    request = RunRequest(
        world_file=world_file,
        trials=trials,
        seed=seed,
        out=out,
        learner=learner,
        library=library,
        policy=policy,
        fresh=fresh,
        config_file=config,
        params=parse_params(params) if params else None,
        time_limit=time_limit,
        plot=plot,
        animate=animate,
        trace=trace,
        wait=wait,
    )

    def on_wait(reason: str) -> None:
        err_console.print(f"waiting: {safe(reason)}", highlight=False, soft_wrap=True)

    try:
        prepared = prepare_run(request, on_wait=on_wait)
    except LockBusy as err:
        raise LockBusy(f"{error_line(err)}; rerun with --wait to wait for it") from None
    for line in prepared.repairs:  # repairs of what a crash left
        err_console.print(f"note: {safe(line)}", highlight=False, soft_wrap=True)
    if not prepared.finished_before:
        compile_kernels_once()  # the input checked: the first trial waits for no compile
    table = Table(title=f"sins run {safe(world_file)}", show_lines=False)
    for col in (
        "trial",
        "exp",
        "time (s)",
        "reached",
        "collisions",
        "virtual",
        "path (m)",
        "cases",
    ):
        table.add_column(col, justify="right")
    if prepared.finished_before:  # pasted twice: show what the first time wrote
        with prepared:
            summary = execute_run(prepared)
        for row in summary.rows:
            table.add_row(*_cells(row))
        console.print(table)
        for line in finished_lines(summary, out):
            console.print(safe(line), highlight=False)
        return
    signals = StopSignals()
    with prepared, progress() as bar, signals:  # the run's locks are held until it ends
        task = bar.add_task(
            "trials", total=trials, completed=prepared.done_before, status=""
        )

        def on_trial(row: dict[str, Any]) -> None:
            table.add_row(*_cells(row))
            bar.update(task, advance=1, status=f"last {row['time']:.1f} s")
            signals.check()  # a signal whose first raise was lost stops at this boundary

        frames: list[Any] = []  # the GIF's bar, made at its first frame

        def on_frame(done: int, total: int) -> None:
            if not frames:
                frames.append(bar.add_task("GIF frames", total=total, status=""))
            bar.update(frames[0], completed=done)

        try:
            summary = execute_run(prepared, on_trial=on_trial,
                                  on_frame=on_frame if animate is not None else None)
        except KeyboardInterrupt:
            bar.stop()
            err_console.print(_interrupted_line(prepared), highlight=False, soft_wrap=True)
            raise typer.Exit(130) from None
    console.print(table)
    for line in summary_lines(summary):
        console.print(safe(line), highlight=False)


def _cells(row: dict[str, Any]) -> tuple[str, ...]:
    """A trial's row of the table."""
    return (
        str(row["trial"]),
        "–" if row["mode"] == "fixed" else str(row["experience"]),
        f"{row['time']:.1f}",
        "yes" if row["reached"] else "[red]no[/]",
        str(row["collisions"]),
        str(row["virtual_collisions"]),
        f"{row['path_length']:.1f}",
        str(row["n_cases"]),
    )


def finished_lines(summary: Any, out: Path) -> list[str]:
    """What a command already finished says when run again (a
    :class:`sins.runner.RunSummary` with ``finished_before``)."""
    n = len(summary.rows)
    lines = [
        f"nothing to run: {out} already holds the finished results of this command "
        f"({n} trial{'' if n == 1 else 's'}, {summary.trials_csv}); another --trials or "
        "--out runs more, --fresh runs it again"
    ]
    if summary.early_late is not None:
        lines.append(f"median time: {summary.early_late.describe()}")
    return lines


def _interrupted_line(prepared: Any) -> str:
    """What Ctrl-C left (a :class:`sins.runner.PreparedRun`), and whether the same command
    can continue it."""
    done = prepared.trials_done()
    asked = prepared.request.trials
    line = f"interrupted after {done} of {asked} trials"
    if not prepared.learns or prepared.request.library is not None:
        return line + ": the same command finishes the run"
    if prepared.persists:
        return line + ": this learner had no --library, so it cannot continue"
    return line + ": this learner kept what it learnt in memory only, so it cannot continue"


def summary_lines(summary: Any) -> list[str]:
    """What a run wrote (a :class:`sins.runner.RunSummary`), one line per file."""
    now, before = len(summary.rows), summary.done_before
    n = now + before
    counts = f"{n} trial{'' if n == 1 else 's'}"
    if before:
        counts += f": {now} now, {before} before the interruption"
    if summary.rows_in_file > n:
        counts += f"; {summary.rows_in_file} rows in all"
    lines = [
        f"wrote {summary.trials_csv} ({counts}; columns: {summary.columns}) and its "
        f"configuration {summary.config_file}"
    ]
    if summary.library is not None:
        cases = "" if summary.library_cases is None else f", {summary.library_cases} cases"
        lines.append(f"saved {summary.library} (experience {summary.library_experience}{cases})")
    if summary.trace is not None:
        lines.append(f"wrote {summary.trace} ({summary.trace_cycles} control intervals)")
    if summary.plot is not None:
        lines.append(f"wrote {summary.plot}")
    if summary.animation is not None:
        lines.append(f"wrote {summary.animation} (trial {summary.animated_experience})")
    if summary.early_late is not None:
        lines.append(f"median time: {summary.early_late.describe()}")
    return lines

