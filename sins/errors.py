"""Errors the CLI turns into one readable line and an exit code.

``InputError`` (exit 2) is for anything the user handed us that is wrong: a missing or
malformed file, an unknown config key, a foreign ``.npz``. ``RunFailure`` (exit 1) is for
a run that started from good input and failed (a serial cable pulled mid-run).

A message that names one of the caller's parameters marks it with :func:`param`:
``str(err)`` shows the parameter's name (``out``), as a Python caller knows it, and
:meth:`SinsError.render` lets the command line show its own spelling (``--out``). The
library never spells a command-line flag itself.
"""

from __future__ import annotations

import re
from collections.abc import Callable

_MARK = "\x1f"
_PARAM = re.compile(f"{_MARK}param:([a-z_][a-z0-9_]*){_MARK}")


def param(name: str) -> str:
    """``name``, a parameter of the function that raises, as marked inside an error message.

    ``str(err)`` shows it as ``name``; the CLI renders it as the option it came from.
    """
    return f"{_MARK}param:{name}{_MARK}"


def plain_name(name: str) -> str:
    """How a marked parameter reads outside the CLI: its own name."""
    return name


class SinsError(Exception):
    """Base class: ``str(err)`` is the one line shown to the user."""

    exit_code = 1

    def render(self, spell: Callable[[str], str] = plain_name) -> str:
        """The message with each :func:`param` spelt by ``spell`` (default: its name)."""
        text = super().__str__()
        return _PARAM.sub(lambda m: spell(m.group(1)), text)

    def __str__(self) -> str:
        return self.render()


class InputError(SinsError):
    """Bad input: a file, option or value the user can fix. Exit code 2."""

    exit_code = 2


class LockBusy(InputError):
    """What the run would write is locked by another process (``sins.fileio.file_lock``).
    Exit code 2, like any input the user can fix: wait for the other run, or choose
    another output."""


class RunFailure(SinsError):
    """A runtime failure after the input was accepted. Exit code 1."""

    exit_code = 1
