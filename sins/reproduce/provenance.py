"""Where a reproduction came from: the git revision of the sins that ran it."""

from __future__ import annotations

from pathlib import Path


def git_revision() -> str:
    """The short git revision of this sins checkout (``unknown`` outside a checkout), with
    a mark when its ``sins/`` has local changes."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5, check=False)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "sins"],
                               capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    rev = out.stdout.strip() or "unknown"
    return rev + (" (with local changes)" if dirty.stdout.strip() else "")
