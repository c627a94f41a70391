"""Hostile case libraries: whatever a file claims, loading it costs bounded memory and ends
in a one-line ``InputError`` (issue 11, *Resources*)."""

from __future__ import annotations

import io
import json
import os
import tracemalloc
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sins.cbr.library import (
    MAX_COUNT,
    MAX_EXPERIENCE,
    CaseLibrary,
    LibraryShape,
    load_library,
    save_library,
)
from sins.errors import InputError

ShapeFactory = Callable[..., LibraryShape]
LibraryFactory = Callable[[LibraryShape, int, int], CaseLibrary]

MEMORY_BOUND = 32 * 2**20
"""Peak memory any refusal below may take (the hostile claims are 64 MiB to 10⁹ GB)."""


def npy_bytes(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asarray(array), allow_pickle=False)
    return buf.getvalue()


def write_members(path: Path, members: dict[str, bytes | Iterator[bytes]]) -> Path:
    """A zip of ``NAME.npy`` members (deflated; an iterator is streamed chunk by chunk)."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                for chunk in [data] if isinstance(data, bytes) else data:
                    fh.write(chunk)
    return path


def zeros(total: int, chunk: int = 2**22) -> Iterator[bytes]:
    block = bytes(chunk)
    for start in range(0, total, chunk):
        yield block[: min(chunk, total - start)]


def refused_within_bound(path: Path, *fragments: str) -> str:
    """Loading ``path`` fails with one line holding ``fragments``, peaking under the bound."""
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as info:
            load_library(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    message = str(info.value)
    assert "\n" not in message, message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    assert peak < MEMORY_BOUND, f"peak {peak / 2**20:.0f} MiB"
    return message


@pytest.fixture
def members(shape_of: ShapeFactory, make_library: LibraryFactory) -> dict[str, bytes]:
    """The members of a valid 2-case library (max_cases 3), as .npy bytes."""
    arrays = make_library(shape_of(), 2, 11).to_arrays()
    return {name: npy_bytes(value) for name, value in arrays.items()}


def test_an_extra_member_is_refused_before_it_is_inflated(
    tmp_path: Path, members: dict[str, bytes]
) -> None:
    path = write_members(tmp_path / "bomb.npz", {**members, "junk": zeros(64 * 2**20)})
    assert path.stat().st_size < 2**20  # a small file that inflates to 64 MiB
    refused_within_bound(path, "unexpected member 'junk.npy'")


def test_a_member_larger_than_its_metadata_allows_is_not_read(
    tmp_path: Path, members: dict[str, bytes]
) -> None:
    header = npy_bytes(np.zeros((0, 4, 8)))[:128]
    path = write_members(tmp_path / "big.npz", {**members, "cases": [header, *zeros(64 * 2**20)]})  # type: ignore[dict-item]
    refused_within_bound(path, "'cases'", "more than its metadata allows")


def test_an_array_header_claiming_millions_of_cases_is_refused(
    tmp_path: Path, members: dict[str, bytes]
) -> None:
    claim = npy_bytes(np.zeros((0, 4, 8))).replace(b"(0, 4, 8)", b"(10000000, 4, 8)")
    path = write_members(tmp_path / "claim.npz", {**members, "cases": claim})
    refused_within_bound(path, "'cases'")


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("max_cases", 10_000_000, "max_cases"),
        ("max_case_size", 10**9, "max_case_size"),
        ("reward_bins", 2**62, "reward_bins"),
        ("max_cases", True, "integer"),
        ("max_cases", 0, "max_cases"),
    ],
)
def test_metadata_outside_the_config_limits_is_refused(
    tmp_path: Path, members: dict[str, bytes], key: str, value: Any, fragment: str
) -> None:
    meta = json.loads(str(np.lib.format.read_array(io.BytesIO(members["meta"]))))
    meta[key] = value
    spoiled = {**members, "meta": npy_bytes(np.array(json.dumps(meta)))}
    path = write_members(tmp_path / "meta.npz", spoiled)
    refused_within_bound(path, fragment)


def test_deeply_nested_metadata_is_refused(tmp_path: Path, members: dict[str, bytes]) -> None:
    deep = "[" * 5000 + "]" * 5000
    path = write_members(tmp_path / "deep.npz", {**members, "meta": npy_bytes(np.array(deep))})
    refused_within_bound(path, "metadata")


@pytest.mark.parametrize("experience", [MAX_EXPERIENCE + 1, 2**63 - 1])
def test_experience_beyond_the_limit_is_refused(
    tmp_path: Path, shape_of: ShapeFactory, make_library: LibraryFactory, experience: int
) -> None:
    lib = make_library(shape_of(), 2, 11)
    lib.experience = experience
    path = tmp_path / "old.npz"
    save_library(lib, path)
    refused_within_bound(path, "experience", str(MAX_EXPERIENCE))


def test_use_counts_beyond_the_limit_are_refused(
    tmp_path: Path, shape_of: ShapeFactory, make_library: LibraryFactory
) -> None:
    lib = make_library(shape_of(), 2, 11)
    lib.match_used[0] = MAX_COUNT + 1
    path = tmp_path / "counts.npz"
    save_library(lib, path)
    refused_within_bound(path, "match_used")


def test_a_device_is_refused_without_reading_it(tmp_path: Path) -> None:
    link = tmp_path / "lib.npz"
    link.symlink_to("/dev/zero")
    refused_within_bound(link, "not a regular file")


def test_a_fifo_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "lib.npz"
    os.mkfifo(fifo)
    refused_within_bound(fifo, "not a regular file")


def test_a_truncated_library_is_corrupt_not_foreign(
    tmp_path: Path, shape_of: ShapeFactory, make_library: LibraryFactory
) -> None:
    path = tmp_path / "cut.npz"
    save_library(make_library(shape_of(), 2, 11), path)
    data = path.read_bytes()
    for keep in (0.3, 0.7, 0.99):
        path.write_bytes(data[: int(len(data) * keep)])
        message = refused_within_bound(path, "corrupt")
        assert "not an .npz" not in message
