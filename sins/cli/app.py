"""The ``sins`` command: its root options and where each command group lives.

Each command parses, validates, calls one library function and renders
(:mod:`sins.cli.support` holds what they share). Errors the user can fix
(``InputError``) print one line and exit 2; runtime failures (``RunFailure``) exit 1;
``--debug`` adds the traceback. The commands that simulate (``run``, ``sweep``,
``reproduce``, ``robot``) compile the simulator's kernels, once their input is checked,
if this machine has not cached them yet, saying so on one line
(:func:`sins.cli.support.compile_kernels_once`).
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from sins import __version__
from sins.cli.analyze import analyze
from sins.cli.compare import compare_command
from sins.cli.config import config_app
from sins.cli.library import library_app, trace_app
from sins.cli.policy import policy_app
from sins.cli.reproduce import reproduce_command
from sins.cli.robot import robot_app
from sins.cli.run import run
from sins.cli.support import (
    command,
    console,
    err_console,
    error_line,
    safe,
    sins_typer,
)
from sins.cli.sweep import sweep_command
from sins.cli.world import world_app
from sins.errors import SinsError

app = sins_typer(
    name="sins",
    help="SINS: a reactive robot navigator tuned on-line by continuous case-based reasoning.",
    no_args_is_help=True,
)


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


app.add_typer(world_app, name="world")
app.add_typer(config_app, name="config")
app.add_typer(library_app, name="library")
app.add_typer(trace_app, name="trace")
command(app, "run")(run)
command(app, "analyze")(analyze)
app.add_typer(robot_app, name="robot")
app.add_typer(policy_app, name="policy")
command(app, "sweep")(sweep_command)
command(app, "reproduce")(reproduce_command)
command(app, "compare")(compare_command)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point. A ``SinsError`` that escapes a command still becomes
    one line and its exit code."""
    args = sys.argv[1:] if argv is None else argv
    try:
        app(args=args, prog_name="sins")
    except SinsError as err:
        if "--debug" in args:
            import traceback

            traceback.print_exc()
        err_console.print(f"[bold red]error:[/] {safe(error_line(err))}", highlight=False,
                          soft_wrap=True)
        sys.exit(err.exit_code)
