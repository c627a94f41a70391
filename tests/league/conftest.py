"""Fixtures for the league tests: the tiny suite's league, run once."""

from __future__ import annotations

from pathlib import Path

import pytest
from league_helpers import TINY_SUITE, write_suite

from sins.league import run_compare


@pytest.fixture(scope="session")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """:data:`TINY_SUITE`'s league, uninterrupted, on one local worker: ``(suite, out)``.
    Tests only read it (a league of their own goes into their ``tmp_path``)."""
    root = tmp_path_factory.mktemp("league")
    suite = write_suite(root, TINY_SUITE)
    run_compare(suite, root / "out", workers=1)
    return suite, root / "out"
