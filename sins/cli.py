"""The ``sins`` command: parse, validate, call one library function, render.

Errors the user can fix (``InputError``) print one line and exit 2; runtime failures
(``RunFailure``) exit 1; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from sins import __version__
from sins.console import cli_console, safe
from sins.errors import InputError, SinsError

app = typer.Typer(
    name="sins",
    help="SINS: a reactive robot navigator tuned on-line by continuous case-based reasoning.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
world_app = typer.Typer(help="Generate and draw worlds.", no_args_is_help=True)
library_app = typer.Typer(help="Inspect case libraries (.npz).", no_args_is_help=True)
app.add_typer(world_app, name="world")
app.add_typer(library_app, name="library")
trace_app = typer.Typer(help="Draw a learner's trace (sins run --trace).", no_args_is_help=True)
app.add_typer(trace_app, name="trace")

console = cli_console()
err_console = cli_console(stderr=True)  # unwrapped lines in a pipe: see sins.console

F = TypeVar("F", bound=Callable[..., Any])


def is_debug(ctx: typer.Context | None) -> bool:
    """Whether ``sins --debug`` was given (the root command's context holds it)."""
    if ctx is None:
        return False
    obj = ctx.find_root().obj
    return bool(isinstance(obj, dict) and obj.get("debug"))


def report_error(message: str, exit_code: int) -> typer.Exit:
    """Print one line on stderr (verbatim: no rich markup) and return the exit to raise."""
    err_console.print(f"[bold red]error:[/] {safe(message)}", highlight=False, soft_wrap=True)
    return typer.Exit(exit_code)


def handle_errors(func: F) -> F:
    """Turn ``SinsError`` into one line on stderr and its exit code (unless ``--debug``).

    Every command takes ``ctx: typer.Context`` first, so ``--debug`` can be seen here.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        ctx = kwargs.get("ctx")
        try:
            return func(*args, **kwargs)
        except SinsError as err:
            if is_debug(ctx):
                raise
            raise report_error(str(err), err.exit_code) from None
        except KeyboardInterrupt:
            err_console.print("interrupted")
            raise typer.Exit(130) from None
        except (typer.Exit, typer.Abort):
            raise
        except Exception as err:  # a bug: still one line, but say how to see more
            if is_debug(ctx):
                raise
            raise report_error(
                f"internal error: {type(err).__name__}: {err} "
                "(rerun with --debug for the traceback)",
                1,
            ) from None

    return wrapper  # type: ignore[return-value]


def _version(value: bool) -> None:
    if value:
        console.print(f"sins {__version__}")
        raise typer.Exit(0)


@app.callback()
def root(
    ctx: typer.Context,
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks.")] = False,
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """SINS command-line tool."""
    ctx.obj = {"debug": debug}


def progress() -> Progress:
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[status]}"),
        TimeRemainingColumn(),
        console=err_console,
        transient=False,
    )


# ---------------------------------------------------------------- world


@world_app.command("generate")
@handle_errors
def world_generate(
    ctx: typer.Context,
    output: Annotated[Path, typer.Option("-o", "--output", help="World file to write (.yaml).")],
    kind: Annotated[str, typer.Option(help="clutter, box-canyon or lab.")] = "clutter",
    clutter: Annotated[float, typer.Option(help="Covered fraction, in (0, 0.6).")] = 0.15,
    seed: Annotated[int, typer.Option(min=0, help="Random seed (clutter worlds).")] = 0,
    width: Annotated[float, typer.Option(help="Arena width (m).")] = 30.0,
    height: Annotated[float, typer.Option(help="Arena height (m).")] = 30.0,
    r_min: Annotated[float, typer.Option(help="Smallest obstacle radius (m).")] = 0.4,
    r_max: Annotated[float, typer.Option(help="Largest obstacle radius (m).")] = 1.2,
    min_gap: Annotated[
        float, typer.Option(help="Smallest edge-to-edge gap between obstacles (m).")
    ] = 1.0,
    robot_radius: Annotated[
        float, typer.Option(help="Robot radius for the solvability check (m).")
    ] = 0.34,
) -> None:
    """Generate a world: random clutter, a box canyon, or the paper's lab room."""
    from sins.sim.generate import (
        check_clutter_request,
        generate_box_canyon,
        generate_clutter,
        generate_lab,
    )
    from sins.sim.world import save_world

    if kind not in ("clutter", "box-canyon", "lab"):
        raise InputError(f"unknown world kind '{kind}' (choose clutter, box-canyon or lab)")
    # Every option is checked, whichever kind uses it: none is silently ignored as nan.
    check_clutter_request(clutter, seed, width, height, r_min, r_max, min_gap, robot_radius)
    if kind == "clutter":
        world = generate_clutter(
            clutter,
            seed,
            width=width,
            height=height,
            start=(min(3.0, width / 10), min(3.0, height / 10)),
            goal=(width - min(3.0, width / 10), height - min(3.0, height / 10)),
            r_min=r_min,
            r_max=r_max,
            min_gap=min_gap,
            robot_radius=robot_radius,
        )
    elif kind == "box-canyon":
        world = generate_box_canyon(width=width, height=height)
    else:
        world = generate_lab()
    save_world(world, output)
    detail = f", {100 * world.covered_fraction:.2f} % covered" if world.circles.shape[0] else ""
    console.print(
        f"wrote {safe(output)} ({world.kind}, {world.circles.shape[0]} obstacles{detail})"
    )


@world_app.command("show")
@handle_errors
def world_show(
    ctx: typer.Context,
    world_file: Annotated[Path, typer.Argument(help="World file (.yaml).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")],
) -> None:
    """Draw a world to a PNG."""
    from sins.plots import plot_world
    from sins.sim.world import load_world

    world = load_world(world_file)
    plot_world(world, output)
    console.print(f"wrote {safe(output)}")


# ---------------------------------------------------------------- run


def parse_params(text: str) -> dict[str, float]:
    """``--params`` as ``0.5,1.5,0.5,10`` or ``obstacle_gain=0.5,goal_gain=1.5`` (short
    names ``Go, Gg, Gn, Pn`` work too)."""
    from sins.config import ParamsConfig, check_field
    from sins.params import PARAM_NAMES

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


@app.command("run")
@handle_errors
def run(
    ctx: typer.Context,
    world_file: Annotated[Path, typer.Argument(help="World file (.yaml).")],
    trials: Annotated[int, typer.Option(min=1, help="Number of trials.")] = 1,
    seed: Annotated[int, typer.Option(min=0, help="Root random seed.")] = 0,
    out: Annotated[Path, typer.Option(help="Output directory.")] = Path("out/run"),
    static: Annotated[
        bool,
        typer.Option("--static", help="Fixed gains, no learning (the non-learning navigator)."),
    ] = False,
    library: Annotated[
        Path | None,
        typer.Option(help="Case library (.npz): loaded if it exists, saved after each trial."),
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
            help="Configuration file (.yaml), or the name of a shipped one: 'paper' (the "
            "paper's learning rules; see docs/design.md)."
        ),
    ] = None,
    params: Annotated[
        str | None,
        typer.Option(
            help="Gains: 'Go,Gg,Gn,Pn' (obstacle, goal, noise gain, noise persistence) or "
            "'obstacle_gain=0.3,Gg=2,...'. The static navigator's gains; SINS starts from them."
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
) -> None:
    """Run trials of one agent in a world, learning across them (--static: fixed gains).

    With --library the case library is loaded if it exists and saved after every trial,
    so learning continues across invocations; without it, it lives for this run only.
    After a crash, the same command continues (see docs/reliability.md).
    """
    from sins.config import MAX_SEED, MAX_TRIALS, TrialConfig, check_field, check_number
    from sins.errors import LockBusy
    from sins.runner import RunRequest, execute_run, prepare_run
    from sins.sim.world import check_goal_tolerance

    check_number(trials, "--trials", 1, MAX_TRIALS, integer=True)
    check_number(seed, "--seed", 0, MAX_SEED, integer=True)
    if time_limit is not None:
        check_field(TrialConfig, "time_limit", time_limit, "--time-limit", unit="s")
    request = RunRequest(
        world_file=world_file,
        trials=trials,
        seed=seed,
        out=out,
        static=static,
        library=library,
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
        raise LockBusy(f"{err}; rerun with --wait to wait for it") from None
    try:
        check_goal_tolerance(prepared.world, prepared.config.trial.goal_tolerance)
    except InputError:
        prepared.close()  # releases the run's locks
        raise
    for line in prepared.messages:  # repairs of what a crash left
        err_console.print(f"note: {safe(line)}", highlight=False, soft_wrap=True)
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
    with prepared, progress() as bar:  # the run's locks are held until it ends
        task = bar.add_task("trials", total=trials, status="")

        def on_trial(row: dict[str, Any]) -> None:
            table.add_row(
                str(row["trial"]),
                "–" if row["mode"] == "static" else str(row["experience"]),
                f"{row['time']:.1f}",
                "yes" if row["reached"] else "[red]no[/]",
                str(row["collisions"]),
                str(row["virtual_collisions"]),
                f"{row['path_length']:.1f}",
                str(row["n_cases"]),
            )
            bar.update(task, advance=1, status=f"last {row['time']:.1f} s")

        frames: list[Any] = []  # the GIF's bar, made at its first frame

        def on_frame(done: int, total: int) -> None:
            if not frames:
                frames.append(bar.add_task("GIF frames", total=total, status=""))
            bar.update(frames[0], completed=done)

        summary = execute_run(prepared, on_trial=on_trial,
                              on_frame=on_frame if animate is not None else None)
    console.print(table)
    for line in summary.messages:
        console.print(safe(line), highlight=False)


# ---------------------------------------------------------------- library


def _load_any_library(path: Path) -> Any:
    from sins.cbr.library import load_library

    return load_library(path)


@library_app.command("show")
@handle_errors
def library_show(
    ctx: typer.Context,
    library: Annotated[Path, typer.Argument(help="Case library (.npz).")],
    cases: Annotated[
        int, typer.Option(min=0, help="How many cases to list (most used first).")
    ] = 20,
) -> None:
    """Summarise a case library: shape, cases, lengths, use counts, match statistics."""
    from sins.cbr.summary import library_summary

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


@library_app.command("plot")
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


@trace_app.command("plot")
@handle_errors
def trace_plot(
    ctx: typer.Context,
    trace: Annotated[Path, typer.Argument(help="A trace written by 'sins run --trace'.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")],
    experience: Annotated[
        int | None,
        typer.Option(min=1, help="The trial to draw, by experience (default: the last)."),
    ] = None,
) -> None:
    """Draw one trial of a trace: gains in use, reward and learning decisions, case used."""
    from sins.cbr.trace import read_trace
    from sins.plots import plot_trace

    frame = read_trace(trace)
    plot_trace(frame, output, experience)
    console.print(f"wrote {safe(output)}")


# ---------------------------------------------------------------- analyze


@app.command("analyze")
@handle_errors
def analyze(
    ctx: typer.Context,
    results: Annotated[Path, typer.Argument(help="A results directory holding trials.csv.")],
    out: Annotated[
        Path | None, typer.Option(help="Report directory (default: RESULTS/report).")
    ] = None,
    response: Annotated[
        str,
        typer.Option(
            help="Trial column to model: time, path_length, collisions or virtual_collisions."
        ),
    ] = "time",
    alpha: Annotated[
        float,
        typer.Option(help="Significance level for tests, intervals and verdicts, in (0, 1)."),
    ] = 0.05,
) -> None:
    """Regression / ANOVA report like the paper's tables (5.3–5.7)."""
    from sins.analysis import AnalysisOptions
    from sins.analysis import analyze as run_analysis

    options = AnalysisOptions(response=response, alpha=alpha)  # bad values: InputError
    result = run_analysis(results, out, console=console, options=options)
    console.print(
        f"wrote {safe(result.report)} and {len(result.files)} files in {safe(result.out_dir)}"
    )


def _mount_subapps() -> None:
    """Commands that live beside their library: ``sins robot …`` and ``sins sweep``."""
    from sins.robot.cli import robot_app

    if robot_app.registered_callback is not None and robot_app.registered_callback.callback:
        robot_app.registered_callback.callback = handle_errors(
            robot_app.registered_callback.callback
        )
    for command in robot_app.registered_commands:
        if command.callback is not None:
            command.callback = handle_errors(command.callback)
    app.add_typer(robot_app, name="robot")

    from sins.sweep.cli import sweep_command

    app.command("sweep")(sweep_command)

    from sins.reproduce.cli import reproduce_command

    app.command("reproduce")(reproduce_command)


_mount_subapps()


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point. A ``SinsError`` that escapes a command still becomes
    one line and its exit code."""
    args = sys.argv[1:] if argv is None else argv
    try:
        app(args=args, prog_name="sins")
    except SinsError as err:
        if "--debug" in args:
            raise
        err_console.print(f"[bold red]error:[/] {safe(err)}", highlight=False, soft_wrap=True)
        sys.exit(err.exit_code)


if __name__ == "__main__":
    main()
