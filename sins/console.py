"""The rich consoles of the command-line tools: rich on a terminal, unwrapped lines in a pipe.

On a terminal, rich measures the window and wraps to it, in colour. Writing to a pipe or a
file, rich would wrap at 80 columns (or ``$COLUMNS``): an error or status line — and the
path in it — would be split across lines, which breaks ``grep``, logs and tests. So when its
stream is not a terminal a :class:`CliConsole`

* never wraps printed text (soft wrap: each line goes out whole), and
* is :data:`PIPE_WIDTH` columns wide, so tables and progress lines take the width of their
  content instead of being squeezed, wrapped or cut with "…" at 80 columns;

and rich writes no colour codes there anyway. The stream is judged at each print, not when
the console is made, so a stream swapped later (``typer.testing.CliRunner``, pytest's
capture) is treated as what it is. ``FORCE_COLOR`` / ``TTY_COMPATIBLE=1`` make rich treat
the stream as a terminal, and then it behaves as on one.
"""

from __future__ import annotations

from rich.console import Console, ConsoleDimensions

PIPE_WIDTH = 100_000
"""Columns of a console whose stream is not a terminal: more than any line we print."""


class CliConsole(Console):
    """A ``rich.console.Console`` that wraps nothing when its stream is not a terminal.

    It takes the same arguments as ``Console``; see the module docstring.
    """

    @property
    def size(self) -> ConsoleDimensions:
        """The terminal's size on a terminal; :data:`PIPE_WIDTH` columns otherwise."""
        size = super().size
        if self.is_terminal:
            return size
        return ConsoleDimensions(PIPE_WIDTH, size.height)

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        self._width, self._height = new_size

    @property
    def soft_wrap(self) -> bool:
        """Default of ``print(soft_wrap=…)``: always on when the stream is not a terminal."""
        return self._soft_wrap or not self.is_terminal

    @soft_wrap.setter
    def soft_wrap(self, value: bool) -> None:
        self._soft_wrap = value


def cli_console(*, stderr: bool = False) -> CliConsole:
    """The console a command prints its results (or, with ``stderr``, its errors) on."""
    return CliConsole(stderr=stderr)
