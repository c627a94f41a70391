"""A benchmark report names the versions of the packages its numbers depend on."""

from __future__ import annotations

from importlib.metadata import version

import pytest

from benchmarks import run


def test_the_installed_packages_are_named_with_their_versions() -> None:
    line = run.packages()
    assert f"numpy {version('numpy')}" in line
    assert f"pymunk {version('pymunk')}" in line


def test_a_package_not_installed_is_left_out(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(run, "PACKAGES", ("numpy", "no-such-package-here"))
    assert run.packages() == f"numpy {version('numpy')}"


def test_the_results_header_carries_them() -> None:
    assert run.packages() in run.header(0.5, 100.0, 101.0)
