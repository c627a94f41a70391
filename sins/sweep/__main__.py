"""``python -m sins.sweep GRID [--out DIR] [--workers N | --scheduler ADDR]``: the same as
``sins sweep GRID …`` (an entry point: the one place here that calls the CLI)."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> None:
    """Run ``sins sweep`` with ``argv`` (default: the command line)."""
    from sins.cli import main as sins_main

    args = sys.argv[1:] if argv is None else argv
    debug = [a for a in args if a == "--debug"]
    sins_main([*debug, "sweep", *(a for a in args if a != "--debug")])


if __name__ == "__main__":
    main()
