"""A sweep's checkpoint holds its learner's library as a snapshot (the ``.npz`` file's
arrays, packed): read back through the file's own checks, it is the library again."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from sins.agent.avoid_past import DeadEnds
from sins.cbr.library import (
    CaseLibrary,
    LibraryShape,
    library_bytes,
    library_from_snapshot,
    library_snapshot,
)
from sins.config import SinsConfig, load_config
from sins.errors import InputError

PLACE = json.dumps({"world": "0123abcd", "cell": 0.5, "side": 128}, sort_keys=True)
LibraryFactory = Callable[[LibraryShape, int, int], CaseLibrary]


@pytest.fixture(scope="module")
def config() -> SinsConfig:
    return load_config(None)


@pytest.fixture
def library_of(make_library: LibraryFactory) -> Callable[[SinsConfig, int, int], CaseLibrary]:
    def make(config: SinsConfig, n_cases: int, seed: int) -> CaseLibrary:
        shape = LibraryShape.from_config(config.learner, config.ranges)  # type: ignore[arg-type]
        return make_library(shape, n_cases, seed)

    return make


@pytest.mark.parametrize(("n_cases", "seed"), [(0, 1), (1, 2), (7, 3), (20, 4)])
def test_a_snapshot_reads_back_as_the_same_library(
    library_of: Any, config: SinsConfig, n_cases: int, seed: int
) -> None:
    original = library_of(config, n_cases, seed)
    again = library_from_snapshot(library_snapshot(original), config)
    assert library_bytes(again) == library_bytes(original)  # every array, byte for byte


def test_a_snapshot_keeps_the_dead_ends(library_of: Any, config: SinsConfig) -> None:
    original = library_of(config, 5, 9)
    kept = original.dead_ends_at(PLACE)
    kept.origin = np.array([1.5, -2.0])
    kept.cells = np.array([[3, 4], [5, 6]], dtype=np.int16)
    kept.time = np.array([0.5, 2.0], dtype=np.float32)
    again = library_from_snapshot(library_snapshot(original), config)
    assert library_bytes(again) == library_bytes(original)
    assert isinstance(again.dead_ends, DeadEnds)
    np.testing.assert_array_equal(again.dead_ends.cells, kept.cells)


def _head_and_body(data: bytes) -> tuple[list[Any], bytes]:
    line, _, body = data.partition(b"\n")
    return json.loads(line), body


def _packed(head: list[Any], body: bytes) -> bytes:
    return json.dumps(head).encode() + b"\n" + body


def _mutations(data: bytes) -> dict[str, bytes]:
    head, body = _head_and_body(data)
    cases = next(i for i, e in enumerate(head) if e[0] == "cases")
    as_object = [list(e) for e in head]
    as_object[cases][1] = "|O"
    huge = [list(e) for e in head]
    huge[cases][2] = [2**40, 2**40, 2**40]
    foreign = [list(e) for e in head]
    foreign[cases][0] = "payload"
    return {
        "empty": b"",
        "no header line": b"cases",
        "header not JSON": b"{oops\n" + body,
        "truncated body": data[:-9],
        "trailing bytes": data + b"\0",
        "object dtype": _packed(as_object, body),
        "shape beyond the bytes": _packed(huge, body),
        "foreign member": _packed(foreign, body),
        "member twice": _packed([*head, head[cases]], body),
    }


@pytest.mark.parametrize(
    "mutation",
    [
        "empty",
        "no header line",
        "header not JSON",
        "truncated body",
        "trailing bytes",
        "object dtype",
        "shape beyond the bytes",
        "foreign member",
        "member twice",
    ],
)
def test_anything_else_is_refused_in_one_line(
    library_of: Any, config: SinsConfig, mutation: str
) -> None:
    data = _mutations(library_snapshot(library_of(config, 6, 5)))[mutation]
    with pytest.raises(InputError, match="ckpt"):
        library_from_snapshot(data, config, "x.ckpt")


def test_a_snapshot_of_another_shape_is_refused_by_the_files_check(
    library_of: Any, config: SinsConfig
) -> None:
    other = config.model_copy(
        update={"learner": config.learner.model_copy(update={"max_cases": 12})}
    )
    data = library_snapshot(library_of(config, 6, 5))
    with pytest.raises(InputError, match="max_cases"):
        library_from_snapshot(data, other, "x.ckpt")


def _entry(head: list[Any], member: str) -> int:
    return next(i for i, e in enumerate(head) if e[0] == member)


def test_the_cases_are_held_ragged_and_read_back_whole(
    library_of: Any, config: SinsConfig
) -> None:
    """A learner's cases are zeros past their lengths: the snapshot holds their positions
    in use only, and reads back as the same arrays."""
    original = library_of(config, 12, 7)
    data = library_snapshot(original)
    head, _ = _head_and_body(data)
    cases = head[_entry(head, "cases")]
    assert cases[3:] == ["ragged"]
    assert cases[2] == [int(original.lengths[:12].sum()), original.cases.shape[2]]
    assert cases[2][0] < 12 * original.cases.shape[1]  # fewer rows than the whole cases
    assert library_bytes(library_from_snapshot(data, config)) == library_bytes(original)


def test_cases_with_values_past_their_lengths_are_held_whole(
    library_of: Any, config: SinsConfig
) -> None:
    original = library_of(config, 4, 8)
    original.cases[1, original.lengths[1]:] = 0.25  # not a learner's, but a file may hold it
    data = library_snapshot(original)
    head, _ = _head_and_body(data)
    assert len(head[_entry(head, "cases")]) == 3
    assert library_bytes(library_from_snapshot(data, config)) == library_bytes(original)


def _ragged_mutations(data: bytes, size: int) -> dict[str, bytes]:
    head, body = _head_and_body(data)
    cases, lengths = _entry(head, "cases"), _entry(head, "lengths")

    def edited(change: Callable[[list[Any]], None]) -> bytes:
        copy = [list(e) for e in head]
        change(copy)
        return _packed(copy, body)

    def lengths_body(values: Any) -> bytes:
        start = sum(
            int(np.prod(e[2])) * np.dtype(e[1]).itemsize for e in head[:lengths]
        )
        raw = np.asarray(values, dtype=head[lengths][1]).tobytes()
        return _packed(head, body[:start] + raw + body[start + len(raw):])

    n = head[lengths][2][0]
    rows = head[cases][2][0]
    first = size + 1  # past the case size, the total unchanged: the mask would not fit
    rest = [(rows - first) // (n - 1)] * (n - 1)
    rest[0] += rows - first - sum(rest)
    return {
        "flag on another member": edited(lambda h: h[lengths].append("ragged")),
        "unknown flag": edited(lambda h: h[cases].__setitem__(3, "zipped")),
        "rows of another width": edited(lambda h: h[cases].__setitem__(2, [
            h[cases][2][0] * h[cases][2][1] // 4, 4])),
        "text rows": edited(lambda h: h[cases].__setitem__(1, "<U1")),
        "a length past the case size": lengths_body([first, *rest]),
        "lengths that do not sum to the rows": lengths_body([1] * n),
        "a negative length": lengths_body([-1] * n),
    }


@pytest.mark.parametrize(
    "mutation",
    [
        "flag on another member",
        "unknown flag",
        "rows of another width",
        "text rows",
        "a length past the case size",
        "lengths that do not sum to the rows",
        "a negative length",
    ],
)
def test_a_ragged_snapshot_that_does_not_add_up_is_refused(
    library_of: Any, config: SinsConfig, mutation: str
) -> None:
    library = library_of(config, 6, 5)
    size = library.shape.max_case_size
    assert library.lengths[:6].sum() > size + 6  # room for the lengths the mutations write
    data = _ragged_mutations(library_snapshot(library), size)[mutation]
    with pytest.raises(InputError, match="ckpt"):
        library_from_snapshot(data, config, "x.ckpt")
