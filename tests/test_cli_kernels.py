"""The first run after installing says, on one line, that it compiles the simulator's
kernels, and compiles them before its first trial; later runs say nothing; input is
checked first, so a typo costs no compile (issue 31). Each process here has a numba cache
of its own (``NUMBA_CACHE_DIR``)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from tests.conftest import ColdRun, NumbaCache

LINE = re.compile(r"compiling the simulator kernels, once, ~\d+ s")
WORLD = Path(__file__).resolve().parents[1] / "worlds" / "clutter15.yaml"

pytestmark = pytest.mark.slow


def test_the_first_run_says_once_that_it_compiles(cold_run: ColdRun) -> None:
    lines = cold_run.result.stderr.splitlines()
    assert LINE.fullmatch(lines[0]), lines
    assert sum(1 for line in lines if "compiling" in line) == 1, lines


def test_the_next_run_says_nothing_of_compiling(cold_run: ColdRun, tmp_path: Path) -> None:
    again = cold_run.cache.sins(
        "run", str(WORLD), "--time-limit", "5", "--out", str(tmp_path / "again")
    )
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr


def test_help_compiles_nothing(empty_numba_cache: NumbaCache) -> None:
    result = empty_numba_cache.sins("run", "--help")
    assert result.returncode == 0, result.stderr
    assert "compiling" not in result.stderr


def test_bad_input_is_refused_before_any_compile(
    empty_numba_cache: NumbaCache, tmp_path: Path
) -> None:
    """A typo on a fresh install: its one line at once, not after the compile."""
    for args in (
        ("run", str(tmp_path / "no-such-world.yaml"), "--out", str(tmp_path / "a")),
        ("run", str(WORLD), "--trials", "0", "--out", str(tmp_path / "b")),
        ("sweep", str(tmp_path / "no-such-grid.yaml"), "--out", str(tmp_path / "c")),
    ):
        result = empty_numba_cache.sins(*args)
        assert result.returncode == 2, result.stderr
        assert "compiling" not in result.stderr, args
        assert not any(empty_numba_cache.path.rglob("*.nbi")), args  # nothing compiled
