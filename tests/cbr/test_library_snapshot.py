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
