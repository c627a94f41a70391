"""The ``sins`` command line: a thin layer over the library.

* :mod:`sins.cli.app` — ``app`` (the typer application) and ``main`` (the console script).
* :mod:`sins.cli.support` — consoles, progress bars, error lines, the help layout.
* :mod:`sins.cli.console` — a rich console that wraps nothing in a pipe; ``clean``/``safe``.
* One module per command group: :mod:`~sins.cli.world`, :mod:`~sins.cli.run`,
  :mod:`~sins.cli.library` (and ``trace``), :mod:`~sins.cli.analyze`,
  :mod:`~sins.cli.sweep`, :mod:`~sins.cli.robot`, :mod:`~sins.cli.reproduce`.

Nothing outside this package imports it (but the ``python -m`` entry points).
"""

from sins.cli.app import app, main

__all__ = ["app", "main"]
