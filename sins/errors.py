"""Errors the CLI turns into one readable line and an exit code.

``InputError`` (exit 2) is for anything the user handed us that is wrong: a missing or
malformed file, an unknown config key, a foreign ``.npz``. ``RunFailure`` (exit 1) is for
a run that started from good input and failed (a serial cable pulled mid-run).
"""

from __future__ import annotations


class SinsError(Exception):
    """Base class: ``str(err)`` is the one line shown to the user."""

    exit_code = 1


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
