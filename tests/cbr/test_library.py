"""Case libraries on disk: byte-stable round trips and a one-line ``InputError`` for every
kind of bad file (never a crash, never unpickling, never silent misuse)."""

from __future__ import annotations

import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sins.cbr.library import (
    LIBRARY_VERSION,
    CaseLibrary,
    LibraryShape,
    library_bytes,
    load_library,
    save_library,
)
from sins.cbr.settings import SinsSettings
from sins.config import RangesConfig
from sins.errors import InputError

ShapeFactory = Callable[..., LibraryShape]
LibraryFactory = Callable[[LibraryShape, int, int], CaseLibrary]
NpzWriter = Callable[[Path, dict[str, Any]], Path]


def assert_refused(path: Path, *fragments: str, shape: LibraryShape | None = None) -> str:
    """``load_library`` raises a one-line ``InputError`` naming the file and the problem."""
    with pytest.raises(InputError) as info:
        load_library(path, shape)
    message = str(info.value)
    assert "\n" not in message, message
    assert str(path) in message, message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    return message


# ------------------------------------------------------------------ round trips


@settings(max_examples=40, deadline=None)
@given(
    max_cases=st.integers(1, 4),
    max_case_size=st.integers(2, 5),
    representation=st.sampled_from(["high", "low"]),
    reward_bins=st.integers(2, 4),
    reward_scope=st.sampled_from(["case", "position"]),
    fill=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_save_load_save_is_byte_identical(
    shape_of: ShapeFactory,
    make_library: LibraryFactory,
    max_cases: int,
    max_case_size: int,
    representation: str,
    reward_bins: int,
    reward_scope: str,
    fill: float,
    seed: int,
) -> None:
    shape = shape_of(max_cases, max_case_size, representation, reward_bins, reward_scope)
    n_cases = round(fill * max_cases)
    original = make_library(shape, n_cases, seed)
    with tempfile.TemporaryDirectory() as tmp:
        first, second = Path(tmp) / "a.npz", Path(tmp) / "b.npz"
        save_library(original, first)
        loaded = load_library(first, shape)
        save_library(loaded, second)
        assert first.read_bytes() == second.read_bytes()
        assert first.read_bytes() == library_bytes(original)
    assert loaded.shape == shape
    assert loaded.n_cases == n_cases
    assert loaded.experience == original.experience
    for name in ("cases", "lengths", "match_used", "match_mean", "match_var", "rewards"):
        np.testing.assert_array_equal(
            getattr(loaded, name)[:n_cases], getattr(original, name)[:n_cases]
        )
    # loaded at capacity, ready to grow
    assert loaded.cases.shape == (max_cases, max_case_size, 8)


def test_empty_library_round_trips(tmp_path: Path, shape_of: ShapeFactory) -> None:
    lib = CaseLibrary(shape_of())
    path = tmp_path / "empty.npz"
    save_library(lib, path)
    loaded = load_library(path, shape_of())
    assert (loaded.n_cases, loaded.experience, loaded.mean_length) == (0, 0, 0.0)
    assert library_bytes(loaded) == path.read_bytes()


def test_saved_file_is_a_plain_npz_without_pickles(
    tmp_path: Path, shape_of: ShapeFactory, make_library: LibraryFactory
) -> None:
    path = tmp_path / "lib.npz"
    save_library(make_library(shape_of(), 2, 1), path)
    with zipfile.ZipFile(path) as zf:
        members = zf.infolist()
    # byte-stable: fixed timestamps and a fixed order, whatever the clock says
    assert {m.date_time for m in members} == {(1980, 1, 1, 0, 0, 0)}
    assert [m.filename for m in members][:4] == [
        "format.npy",
        "version.npy",
        "meta.npy",
        "experience.npy",
    ]
    with np.load(path, allow_pickle=False) as npz:
        assert str(npz["format"]) == "sins-library"
        assert int(npz["version"]) == LIBRARY_VERSION
        assert npz["cases"].shape == (2, 4, 8)
        assert npz["rewards"].shape == (2, 1, 4, 3)


# ------------------------------------------------------------------ refusals: not a library


@pytest.fixture
def good(tmp_path: Path, shape_of: ShapeFactory, make_library: LibraryFactory) -> Path:
    """A valid saved library: 2 cases, max_cases 3, max_case_size 4, high, 3 bins."""
    path = tmp_path / "good.npz"
    save_library(make_library(shape_of(), 2, 11), path)
    return path


@pytest.fixture
def good_arrays(shape_of: ShapeFactory, make_library: LibraryFactory) -> dict[str, Any]:
    """The arrays of that library, to be spoiled one at a time."""
    return make_library(shape_of(), 2, 11).to_arrays()


def test_refuses_a_directory(tmp_path: Path) -> None:
    folder = tmp_path / "lib.npz"
    folder.mkdir()
    assert_refused(folder, "is a directory")


def test_refuses_a_missing_file(tmp_path: Path) -> None:
    assert_refused(tmp_path / "nope.npz", "no such case library")


def test_refuses_a_text_file(tmp_path: Path) -> None:
    path = tmp_path / "lib.npz"
    path.write_text("cases: [1, 2, 3]\n", encoding="utf-8")
    assert_refused(path, "not an .npz")


def test_refuses_an_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "lib.npz"
    path.write_bytes(b"")
    assert_refused(path, "not an .npz")


@pytest.mark.parametrize("keep", [0.5, 0.9, 0.99])
def test_refuses_a_truncated_file(good: Path, keep: float) -> None:
    data = good.read_bytes()
    good.write_bytes(data[: int(len(data) * keep)])
    assert_refused(good)


def test_refuses_a_bit_flipped_file(good: Path, data_offset: Callable[[Path, str], Any]) -> None:
    start, size = data_offset(good, "cases.npy")
    data = bytearray(good.read_bytes())
    middle = start + size - 8 * 8  # inside the float data, past the .npy header
    data[middle] ^= 0x10
    good.write_bytes(bytes(data))
    assert_refused(good, "corrupt", "CRC")


class Tripwire:
    """Unpickling this creates a directory: proof that something was unpickled."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, ...]:
        return (os.mkdir, (str(self.marker),))


def test_refuses_pickled_objects_without_unpickling(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    marker = tmp_path / "unpickled"
    path = npz_writer(
        tmp_path / "evil.npz",
        {**good_arrays, "cases": np.array([Tripwire(marker)], dtype=object)},
    )
    assert_refused(path, "pickled")
    assert not marker.exists()
    # the tripwire is real: loading with pickles allowed would have set it off
    with np.load(path, allow_pickle=True) as npz:
        npz["cases"]
    assert marker.exists()


def test_refuses_a_foreign_npz(tmp_path: Path, npz_writer: NpzWriter) -> None:
    path = npz_writer(tmp_path / "other.npz", {"x": np.arange(3), "y": np.eye(2)})
    assert_refused(path, "not a case library", "format")


def test_refuses_a_wrong_format_name(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    path = npz_writer(tmp_path / "w.npz", {**good_arrays, "format": np.array("sins-world")})
    assert_refused(path, "not a sins case library")


@pytest.mark.parametrize("missing", ["pred_var", "cases", "rewards", "lengths"])
def test_refuses_a_missing_array(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, missing: str
) -> None:
    arrays = {k: v for k, v in good_arrays.items() if k != missing}
    path = npz_writer(tmp_path / "m.npz", arrays)
    assert_refused(path, "missing", f"'{missing}'")


@pytest.mark.parametrize("missing", ["version", "meta", "experience"])
def test_refuses_a_missing_header_array(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, missing: str
) -> None:
    arrays = {k: v for k, v in good_arrays.items() if k != missing}
    path = npz_writer(tmp_path / "m.npz", arrays)
    assert_refused(path, f"'{missing}'")


@pytest.mark.parametrize(
    ("name", "bad"),
    [
        ("cases", np.zeros((2, 4, 9))),  # D = 9
        ("cases", np.zeros((2, 5, 8))),  # longer than max_case_size
        ("cases", np.zeros((2, 32))),  # flattened
        ("lengths", np.array([1, 2, 3], dtype=np.int64)),  # 3 lengths for 2 cases
        ("match_mean", np.zeros((2, 1))),
        ("rewards", np.zeros((2, 1, 4, 8))),  # 8 bins, the library has 3
        ("rewards", np.zeros((2, 4, 4, 3))),  # per position, the library is per case
    ],
)
def test_refuses_a_wrong_shape(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, name: str, bad: Any
) -> None:
    path = npz_writer(tmp_path / "s.npz", {**good_arrays, name: bad})
    assert_refused(path, f"'{name}'", "shape")


def test_refuses_a_future_version(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    future = np.array(LIBRARY_VERSION + 1, dtype=np.int64)
    path = npz_writer(tmp_path / "v.npz", {**good_arrays, "version": future})
    assert_refused(path, f"version {LIBRARY_VERSION + 1}", "newer", "upgrade")


def test_refuses_version_zero(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    path = npz_writer(tmp_path / "v.npz", {**good_arrays, "version": np.array(0)})
    assert_refused(path, "invalid", "version 0")


@pytest.mark.parametrize("name", ["version", "experience"])
def test_refuses_a_header_number_that_is_not_a_number(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, name: str
) -> None:
    # a ValueError from int("one") must become a one-line InputError, not a crash
    path = npz_writer(tmp_path / "v.npz", {**good_arrays, name: np.array("one")})
    assert_refused(path, name)


def test_refuses_unreadable_metadata(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    path = npz_writer(tmp_path / "j.npz", {**good_arrays, "meta": np.array("{not json")})
    assert_refused(path, "metadata")


@pytest.mark.parametrize(
    ("name", "index"),
    [("cases", (1, 0, 3)), ("match_mean", (0,)), ("pred_var", (1,)), ("rewards", (0, 0, 2, 1))],
)
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_refuses_non_finite_values(
    tmp_path: Path,
    good_arrays: dict[str, Any],
    npz_writer: NpzWriter,
    name: str,
    index: tuple[int, ...],
    value: float,
) -> None:
    bad = good_arrays[name].copy()
    bad[index] = value
    path = npz_writer(tmp_path / "f.npz", {**good_arrays, name: bad})
    assert_refused(path, f"'{name}'", "non-finite")


@pytest.mark.parametrize("lengths", [[0, 2], [2, 5]])
def test_refuses_case_lengths_out_of_range(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, lengths: list[int]
) -> None:
    arrays = {**good_arrays, "lengths": np.array(lengths, dtype=np.int64)}
    path = npz_writer(tmp_path / "l.npz", arrays)
    assert_refused(path, "lengths")


def test_refuses_more_cases_than_max_cases(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    n = 4  # the library's max_cases is 3
    arrays = {
        **good_arrays,
        "cases": np.zeros((n, 4, 8)),
        "lengths": np.ones(n, dtype=np.int64),
        "rewards": np.zeros((n, 1, 4, 3)),
        **{k: np.zeros(n) for k in ("match_mean", "match_var", "pred_mean", "pred_var")},
        **{k: np.zeros(n, dtype=np.int64) for k in ("match_used", "pred_used")},
    }
    path = npz_writer(tmp_path / "n.npz", arrays)
    assert_refused(path, "max_cases")


def test_refuses_negative_experience(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    path = npz_writer(tmp_path / "e.npz", {**good_arrays, "experience": np.array(-1)})
    assert_refused(path, "experience")


@pytest.mark.parametrize("name", ["lengths", "match_used", "pred_used"])
def test_refuses_fractional_counts(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, name: str
) -> None:
    # a float 1.5 would be silently truncated to 1 when copied into the int64 array
    bad = good_arrays[name].astype(np.float64)
    bad[0] = 1.5
    path = npz_writer(tmp_path / "c.npz", {**good_arrays, name: bad})
    assert_refused(path, f"'{name}'")


@pytest.mark.parametrize("name", ["match_used", "pred_used"])
def test_refuses_negative_counts(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, name: str
) -> None:
    # used = −5 would make update_stats divide by −4 and is_poor_match never fire
    bad = good_arrays[name].copy()
    bad[0] = -5
    path = npz_writer(tmp_path / "u.npz", {**good_arrays, name: bad})
    assert_refused(path, f"'{name}'")


@pytest.mark.parametrize(("name", "value"), [("cases", 5.0), ("cases", -0.5), ("rewards", 2.0)])
def test_refuses_values_outside_the_unit_interval(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter, name: str, value: float
) -> None:
    # cases hold normalised associations and rewards are 1 − ρ: both live in [0, 1]
    bad = good_arrays[name].copy()
    bad.flat[0] = value
    path = npz_writer(tmp_path / "r.npz", {**good_arrays, name: bad})
    assert_refused(path, f"'{name}'")


def test_refuses_a_string_array_where_numbers_belong(
    tmp_path: Path, good_arrays: dict[str, Any], npz_writer: NpzWriter
) -> None:
    # right shape, wrong dtype: must be an InputError, not a TypeError from np.isfinite
    text = np.full(good_arrays["cases"].shape, "x")
    path = npz_writer(tmp_path / "t.npz", {**good_arrays, "cases": text})
    assert_refused(path, "'cases'")


# ------------------------------------------------------------------ refusals: wrong shape of run


def run_shape(**settings: Any) -> LibraryShape:
    ranges = settings.pop("ranges", RangesConfig())
    base = {"max_cases": 3, "max_case_size": 4, "reward_bins": 3, **settings}
    return LibraryShape.from_config(SinsSettings(**base), ranges)


def test_loads_with_the_matching_run_shape(good: Path) -> None:
    lib = load_library(good, run_shape())
    assert lib.n_cases == 2


@pytest.mark.parametrize(
    ("setting", "shape"),
    [
        ("representation", run_shape(representation="low")),
        ("max_cases", run_shape(max_cases=30)),
        ("max_case_size", run_shape(max_case_size=10)),
        ("reward_bins", run_shape(reward_bins=8)),
        ("ranges", run_shape(ranges=RangesConfig(obstacle_gain=(0.0, 2.0)))),
    ],
)
def test_refuses_a_library_shaped_differently_from_the_run(
    good: Path, setting: str, shape: LibraryShape
) -> None:
    message = assert_refused(good, f"{setting}=", shape=shape)
    assert message.count("=") >= 2, message  # both the stored and the wanted value


def test_a_library_of_position_reward_tables_loads_but_no_run_uses_it(
    tmp_path: Path, shape_of: ShapeFactory, make_library: LibraryFactory
) -> None:
    """A run's library has one reward table per case (``reward_scope: case``); a file
    holding one per position still loads (``sins library show``), but not for a run."""
    assert run_shape().reward_scope == "case"
    path = tmp_path / "position.npz"
    save_library(make_library(shape_of(reward_scope="position"), 2, 11), path)
    assert load_library(path).shape.reward_scope == "position"
    message = assert_refused(path, "reward_scope: position", shape=run_shape())
    assert "version 4 removed" in message and "fresh" in message, message


def test_refusal_leaves_the_file_untouched(good: Path) -> None:
    before = good.read_bytes()
    with pytest.raises(InputError):
        load_library(good, run_shape(representation="low"))
    assert good.read_bytes() == before
