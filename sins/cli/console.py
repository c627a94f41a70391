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

Text that came from data (world, file and factor names, library metadata, error messages
quoting them) goes through :func:`clean` — or :func:`safe`, where it is printed as rich
markup — before it is printed: a control character or escape sequence in a file name
must not move the cursor, retitle the window or recolour the terminal. As a backstop,
a :class:`CliConsole` escapes control characters other than newline and tab in any text
it renders.
"""

from __future__ import annotations

import re
from typing import Any

from rich.console import Console, ConsoleDimensions
from rich.markup import escape
from rich.text import Text

_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")
"""C0 and C1 control characters (ESC starts every terminal escape sequence), DEL, and the
bidirectional overrides that can make text display in another order than it reads."""
_CONTROL_BUT_LINES = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def _escaped(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def clean(text: object) -> str:
    """``str(text)`` with every control character shown as an escape (``\\x1b``), so it
    prints as one inert line."""
    return _CONTROL.sub(_escaped, str(text))


def safe(text: object) -> str:
    """:func:`clean`, and rich markup escaped: data text inside a rich markup string."""
    return escape(clean(text))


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

    def render_str(self, text: str, **kwargs: Any) -> Text:
        """Rich's ``render_str``, with control characters (but newline and tab) escaped."""
        return super().render_str(_CONTROL_BUT_LINES.sub(_escaped, text), **kwargs)


def cli_console(*, stderr: bool = False) -> CliConsole:
    """The console a command prints its results (or, with ``stderr``, its errors) on."""
    return CliConsole(stderr=stderr)
