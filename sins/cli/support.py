"""What every ``sins`` command shares: its consoles, progress bars, errors and help layout.

* :data:`console` (results, stdout) and :data:`err_console` (errors, status, progress;
  stderr) never wrap a line when they do not write to a terminal (:mod:`sins.cli.console`).
* :func:`handle_errors` turns a :class:`~sins.errors.SinsError` into one line on stderr
  and its exit code (``InputError`` 2, ``RunFailure`` 1, Ctrl-C 130); with ``sins
  --debug`` it prints the traceback too and keeps the exit code. The parameters a library
  error names (:func:`sins.errors.param`) are shown as the options they came from.
* :func:`compile_kernels_once`: a command that simulates calls it once its input is
  checked (a typo costs no compile), before its first trial: it compiles the simulator's
  kernels if numba's cache lacks them, saying so on one line.
* :class:`SinsGroup` and :class:`SinsCommand`, the click classes of every command: a flag
  shows no value in the help, an argument reads ``WORLD_FILE`` in the usage line, and a
  usage error (an unknown option, ``--seed -1``) is one line and exit 2.
"""

from __future__ import annotations

import functools
import inspect
import signal
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import Any, TypeVar

import typer
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from typer._click.exceptions import ClickException, UsageError
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption
from typer.exceptions import Abort

from sins.cli.console import cli_console, safe
from sins.errors import InputError, SinsError
from sins.filekind import FileKind, sniff

console = cli_console()
err_console = cli_console(stderr=True)  # unwrapped lines in a pipe: see sins.cli.console

F = TypeVar("F", bound=Callable[..., Any])


def flag(name: str) -> str:
    """The option a library parameter comes from: ``time_limit`` → ``--time-limit``."""
    return "--" + name.replace("_", "-")


def warn_line(text: str) -> None:
    """One ``warning:`` line on stderr (``text`` already safe for the terminal)."""
    err_console.print(f"warning: {text}", highlight=False, soft_wrap=True)


def error_line(err: SinsError) -> str:
    """The one line a library error is shown as, its parameters spelt as options."""
    return err.render(flag)


def _takers(kind: FileKind, path: str) -> str:
    """Which command reads a file of ``kind`` (at ``path``), as a clause of an error."""
    takers = {
        FileKind.WORLD: f"run it with: sins run {path}, or draw it with: sins world show {path}",
        FileKind.GRID: f"run it with: sins sweep {path}",
        FileKind.SUITE: f"run it with: sins compare {path}",
        FileKind.CONFIG: f"use it with: sins run WORLD --config {path}",
        FileKind.CALIBRATION: f"use it with: sins robot --calibration {path}",
        FileKind.LIBRARY: f"show it with: sins library show {path}, or continue it with: "
        f"sins run WORLD --library {path}",
        FileKind.TRIALS: f"analyse its directory with: sins analyze {Path(path).parent}",
        FileKind.TRACE: f"draw it with: sins trace plot {path}",
        FileKind.RUN_RESULTS: f"analyse it with: sins analyze {path}",
        FileKind.SWEEP_RESULTS: f"analyse it with: sins analyze {path}",
        FileKind.MAP: f"import it as a world with: sins world import {path} --start X,Y "
        "--goal X,Y -o WORLD.yaml",
        FileKind.GAZEBO: f"import it as a world with: sins world import {path} -o WORLD.yaml",
        FileKind.IMAGE: "open it in an image viewer (a map's image is read through its "
        "YAML: sins world import MAP.yaml)",
    }
    return takers[kind]


def check_kind(path: Path, *expected: FileKind) -> None:
    """Refuse ``path`` when it is positively another kind of sins file than ``expected``
    (:func:`sins.filekind.sniff`): one line saying what it is and which command takes it.
    A file of an expected or unrecognised kind passes (its loader reports its problems)."""
    kind = sniff(path)
    if kind is None or kind in expected:
        return
    raise InputError(
        f"{path}: is {kind.description}, not {expected[0].description}; "
        f"{_takers(kind, str(path))}"
    )


def os_error_line(err: OSError) -> str:
    """An operating-system error as one line: the file it concerns and the system's
    reason (``out/x.csv: No space left on device``)."""
    reason = err.strerror or str(err) or type(err).__name__
    name = err.filename if err.filename is not None else None
    return f"{name}: {reason}" if name is not None else f"{type(err).__name__}: {reason}"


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


def _traceback() -> None:
    """The traceback of the exception being handled, on stderr (``--debug``)."""
    print(traceback.format_exc(), file=sys.stderr, end="")


def handle_errors(func: F) -> F:
    """Turn ``SinsError`` into one line on stderr and its exit code; ``--debug`` prints the
    traceback before that line, with the same exit code.

    A command that takes ``ctx: typer.Context`` can see ``--debug``.
    """

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        ctx = kwargs.get("ctx")
        try:
            return func(*args, **kwargs)
        except SinsError as err:
            if is_debug(ctx):
                _traceback()
            raise report_error(error_line(err), err.exit_code) from None
        except KeyboardInterrupt:
            err_console.print("interrupted")
            raise typer.Exit(130) from None
        except (typer.Exit, typer.Abort):
            raise
        except OSError as err:  # the system refused something at run time: not a bug
            if is_debug(ctx):
                _traceback()
            raise report_error(os_error_line(err), 1) from None
        except Exception as err:  # a bug: still one line, but say how to see more
            if is_debug(ctx):
                _traceback()
                raise report_error(f"internal error: {type(err).__name__}: {err}", 1) from None
            raise report_error(
                f"internal error: {type(err).__name__}: {err} "
                "(rerun with --debug for the traceback)",
                1,
            ) from None

    return wrapper  # type: ignore[return-value]


def time_left() -> tuple[ProgressColumn, ...]:
    """A bar's time column when it counts down: ``0:01:12 left``."""
    return TimeRemainingColumn(), TextColumn("left")


def time_elapsed() -> tuple[ProgressColumn, ...]:
    """A bar's time column when it counts up (no estimate of the total): ``0:01:12 elapsed``."""
    return TimeElapsedColumn(), TextColumn("elapsed")


def progress() -> Progress:
    """The progress bars of a command, on stderr: description, bar, n/total, status, time
    left."""
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[status]}"),
        *time_left(),
        console=err_console,
        transient=False,
    )


class StopSignals:
    """SIGINT and SIGTERM while a command runs: each raises its error in the main thread at
    once (SIGINT ``KeyboardInterrupt``, SIGTERM ``sigterm()``), as Python's own Ctrl-C
    does, so the library's clean-up runs as for any error (the library installs no signal
    handler itself). The error is also remembered: a raise that lands where Python drops
    it (inside a finalizer, ``Exception ignored in …``) is raised again by :meth:`check`,
    which the command calls at each step or trial boundary it is told of. A signal that
    lands while numba loads or compiles a kernel is not raised there at all (an error
    raised inside llvmlite's callbacks is dropped, and the kernel left half-loaded can
    crash the process): :meth:`check` raises it. SIGINT is caught
    even when the process inherited it ignored (a background job of a non-interactive
    shell, a supervisor's ``kill -INT``). Outside the main thread, nothing changes."""

    def __init__(
        self, sigterm: Callable[[], BaseException] = lambda: KeyboardInterrupt("SIGTERM")
    ) -> None:
        self._sigterm = sigterm
        self.pending: BaseException | None = None
        """The error of a signal received and not yet raised by :meth:`check`."""
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        import threading

        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self._previous[signum] = signal.signal(signum, self._received)
        return self

    def __exit__(self, kind: object, value: object, tb: object) -> None:
        for signum, previous in self._previous.items():
            # None: a handler installed by C code, which Python cannot put back
            signal.signal(signum, signal.SIG_DFL if previous is None else previous)
        self._previous.clear()
        if kind is None:
            self.check()  # a signal lost after the last check still ends the command

    def _received(self, signum: int, frame: FrameType | None) -> None:
        error = KeyboardInterrupt() if signum == signal.SIGINT else self._sigterm()
        self.pending = error
        if _in_native_loader(frame):
            # numba loading or compiling a kernel (llvmlite calls back into Python from
            # C): an error raised there is dropped, and the half-loaded kernel can crash
            # the process. It is raised by the next check instead (a step or trial on).
            return
        raise error

    def check(self) -> None:
        """Raise the error of a signal received since the last call (if its first raise
        was lost), else nothing."""
        error, self.pending = self.pending, None
        if error is not None:
            raise error


_NATIVE_LOADERS = ("numba.", "llvmlite.")
"""Packages inside which a signal's error is not raised at once (:meth:`StopSignals._received`)."""


def _in_native_loader(frame: FrameType | None) -> bool:
    """Whether the code a signal interrupted runs inside numba or llvmlite (any frame of
    its stack)."""
    while frame is not None:
        if str(frame.f_globals.get("__name__", "")).startswith(_NATIVE_LOADERS):
            return True
        frame = frame.f_back
    return False


def stop_signals(sigterm: Callable[[], BaseException] | None = None) -> StopSignals:
    """:class:`StopSignals`: Ctrl-C raises ``KeyboardInterrupt``, SIGTERM ``sigterm()``
    (default: ``KeyboardInterrupt`` too, so a sweep stops its workers, records that it was
    interrupted and leaves a directory to resume)."""
    return StopSignals(sigterm) if sigterm is not None else StopSignals()


def compile_kernels_once() -> None:
    """Compile the simulator's kernels when numba's cache lacks them — the first run after
    installing or upgrading sins, or on another processor — after one line on stderr
    saying so (:func:`sins.engine.kernels.compile_kernels`); else nothing (milliseconds).
    ``sins run``, ``sweep``, ``reproduce`` and ``robot`` call it after checking their
    input and before their first trial, in the parent process, so that no trial waits
    for a compile and no worker compiles them again."""
    from sins.engine.kernels import COMPILE_SECONDS, compile_kernels, kernels_cached

    if kernels_cached():
        return
    err_console.print(
        f"compiling the simulator kernels, once, ~{COMPILE_SECONDS} s",
        highlight=False,
        soft_wrap=True,
    )
    compile_kernels()


# ---------------------------------------------------------------- help and usage


def _tidy(params: Sequence[Any]) -> None:
    """A flag takes no value, so its help shows none (typer prints ``<bool>``); an
    argument is named in capitals, as click does (``WORLD_FILE``)."""
    for p in params:
        if isinstance(p, TyperOption) and (p.is_flag or p.count):
            p.metavar = ""
        elif isinstance(p, TyperArgument) and p.metavar is None and p.name:
            p.metavar = p.name.upper()


def _usage_pieces(command: Any, ctx: Any) -> list[str]:
    """``[OPTIONS] WORLD_FILE``: arguments as click writes them (typer braces them)."""
    pieces = [command.options_metavar] if command.options_metavar else []
    for p in command.get_params(ctx):
        if not isinstance(p, TyperArgument):
            continue
        name = p.metavar or (p.name or "").upper()
        if not p.required:
            name = f"[{name}]"
        pieces.append(name + ("..." if p.nargs != 1 else ""))
    return pieces


def _reflow(help_text: str | None) -> str | None:
    """Each paragraph of a docstring as one line, for the help to wrap to the terminal
    (typer keeps a docstring's line breaks after its first paragraph)."""
    if not help_text:
        return help_text
    paragraphs = inspect.cleandoc(help_text).split("\n\n")
    return "\n\n".join(
        p if p.startswith("\b") else " ".join(line.strip() for line in p.splitlines())
        for p in paragraphs
    )


class _SinsHelp:
    """What :class:`SinsCommand` and :class:`SinsGroup` share: tidy parameters, reflowed
    help, a help option without a value."""

    params: list[Any]
    help: str | None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        _tidy(self.params)
        self.help = _reflow(self.help)

    def get_help_option(self, ctx: Any) -> Any:
        option = super().get_help_option(ctx)  # type: ignore[misc]
        if option is not None:
            _tidy([option])
        return option


class SinsCommand(_SinsHelp, TyperCommand):
    """A ``sins`` command: see the module docstring."""

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        return _usage_pieces(self, ctx)


class SinsGroup(_SinsHelp, TyperGroup):
    """A ``sins`` command group (``sins``, ``sins world``, …): see the module docstring.

    As the root, its :meth:`main` prints a usage error as one line, exit 2, unless
    ``--debug`` is among the arguments (then click's full usage message).
    """

    def collect_usage_pieces(self, ctx: Any) -> list[str]:
        return [*_usage_pieces(self, ctx), self.subcommand_metavar]

    def main(self, args: Sequence[str] | None = None, *pos: Any, **kwargs: Any) -> Any:
        argv = list(sys.argv[1:] if args is None else args)
        if "--debug" in argv or kwargs.get("standalone_mode", True) is False:
            return super().main(argv, *pos, **kwargs)
        kwargs["standalone_mode"] = False
        try:
            code = super().main(argv, *pos, **kwargs)
        except UsageError as err:
            where = err.ctx.command_path if err.ctx is not None else "sins"
            message = f"{err.format_message()} (see '{where} --help')"
            err_console.print(f"[bold red]error:[/] {safe(message)}", highlight=False,
                              soft_wrap=True)
            sys.exit(err.exit_code)
        except ClickException as err:
            err_console.print(f"[bold red]error:[/] {safe(err.format_message())}",
                              highlight=False, soft_wrap=True)
            sys.exit(err.exit_code)
        except Abort:
            err_console.print("aborted")
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


def command(app: typer.Typer, name: str | None = None, **kwargs: Any) -> Callable[[F], F]:
    """``app.command(name)`` with the ``sins`` help layout (:class:`SinsCommand`)."""
    return app.command(name, cls=SinsCommand, **kwargs)


def sins_typer(**kwargs: Any) -> typer.Typer:
    """A ``typer.Typer`` with the ``sins`` help layout and no shell completion."""
    return typer.Typer(cls=SinsGroup, add_completion=False, pretty_exceptions_enable=False,
                       **kwargs)
