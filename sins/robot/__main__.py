"""``python -m sins.robot …``: the same as ``sins robot …``.

Errors become one line on stderr and the error's exit code (``InputError`` 2,
``RunFailure`` 1; Ctrl-C 130), exactly as ``sins`` itself does.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Run ``sins robot`` with ``argv`` (default: the command line); return the exit code."""
    from sins.cli import main as sins_main

    args = sys.argv[1:] if argv is None else argv
    debug = [a for a in args if a == "--debug"]
    rest = [a for a in args if a != "--debug"]
    try:
        sins_main([*debug, "robot", *rest])
    except SystemExit as done:
        code = done.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
