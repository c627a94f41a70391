"""Fixtures for the CBR tests: small libraries, npz writers (percepts: tests/conftest.py)."""

from __future__ import annotations

import dataclasses
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sins.cbr.library import CaseLibrary, LibraryShape
from sins.cbr.settings import SinsSettings
from sins.config import RangesConfig


def small_shape(
    max_cases: int = 3,
    max_case_size: int = 4,
    representation: str = "high",
    reward_bins: int = 3,
    reward_scope: str = "case",
) -> LibraryShape:
    settings = SinsSettings(
        max_cases=max_cases,
        max_case_size=max_case_size,
        representation=representation,  # type: ignore[arg-type]
        reward_bins=reward_bins,
    )
    shape = LibraryShape.from_config(settings, RangesConfig())
    # a run's library has one reward table per case; a file may still hold one per
    # position (``reward_scope: position``, read for ``sins library show``)
    return dataclasses.replace(shape, reward_scope=reward_scope)


def random_library(shape: LibraryShape, n_cases: int, seed: int) -> CaseLibrary:
    """A library holding ``n_cases`` cases of random lengths, values and statistics."""
    rng = np.random.default_rng(seed)
    lib = CaseLibrary(shape)
    for _ in range(n_cases):
        length = int(rng.integers(1, shape.max_case_size + 1))
        n = lib.add_case(rng.random((length, lib.cases.shape[2])))
        lib.match_used[n] = rng.integers(0, 50)
        lib.match_mean[n] = rng.random()
        lib.match_var[n] = rng.random() * 0.1
        lib.pred_used[n] = rng.integers(0, 50)
        lib.pred_mean[n] = rng.random()
        lib.pred_var[n] = rng.random() * 0.1
        lib.rewards[n] = rng.random(lib.rewards.shape[1:])
    lib.experience = int(rng.integers(0, 100))
    return lib


def write_npz(path: Path, arrays: dict[str, Any]) -> Path:
    """Write ``arrays`` as an uncompressed npz (object arrays are pickled, as numpy does)."""
    np.savez(path, **arrays)
    # np.savez appends .npz when missing; keep the exact name the test asked for
    written = path if path.suffix == ".npz" else path.with_name(path.name + ".npz")
    if written != path:
        written.rename(path)
    return path


def member_data_offset(path: Path, member: str) -> tuple[int, int]:
    """Offset and size of ``member``'s stored bytes inside the zip at ``path``."""
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo(member)
    raw = path.read_bytes()
    header = info.header_offset
    # local file header: 30 fixed bytes, then the name and the extra field
    name_len = int.from_bytes(raw[header + 26 : header + 28], "little")
    extra_len = int.from_bytes(raw[header + 28 : header + 30], "little")
    return header + 30 + name_len + extra_len, info.compress_size


# Helpers are handed out as session-scoped fixtures (test modules cannot import this
# conftest by name, and session scope keeps hypothesis's fixture health check quiet).


@pytest.fixture(scope="session")
def shape_of() -> Callable[..., LibraryShape]:
    """``shape_of(max_cases=…, max_case_size=…, …)``: see :func:`small_shape`."""
    return small_shape


@pytest.fixture(scope="session")
def make_library() -> Callable[[LibraryShape, int, int], CaseLibrary]:
    """``make_library(shape, n_cases, seed)``: see :func:`random_library`."""
    return random_library


@pytest.fixture(scope="session")
def npz_writer() -> Callable[[Path, dict[str, Any]], Path]:
    """``npz_writer(path, arrays)``: see :func:`write_npz`."""
    return write_npz


@pytest.fixture(scope="session")
def data_offset() -> Callable[[Path, str], tuple[int, int]]:
    """``data_offset(path, member)``: see :func:`member_data_offset`."""
    return member_data_offset
