"""The dead ends a case library keeps (format version 2; sins.cbr.library): saved and
loaded bit for bit, a version-1 file read as holding none, every spoilt member refused
in one line, and a run continued from the library continuing them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sins.agent.avoid_past import DeadEnds
from sins.agent.trials import dead_end_place, iter_trials
from sins.cbr.library import (
    LIBRARY_VERSION,
    MAX_DEAD_END_TIME,
    library_bytes,
    load_library,
    save_library,
)
from sins.config import SinsConfig
from sins.errors import InputError
from sins.learners import make_learner
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[2]
CANYON = ROOT / "worlds" / "box-canyon.yaml"
PLACE = json.dumps({"world": "0123abcd", "cell": 0.5, "side": 8}, sort_keys=True)


def kept() -> DeadEnds:
    return DeadEnds(
        origin=np.array([-3.25, 1.5]),
        cells=np.array([[0, 7], [3, 2], [7, 7]], dtype=np.int16),
        time=np.array([0.1, 12.5, 3.0], dtype=np.float32),
    )


@pytest.fixture
def library(shape_of: Any, make_library: Any) -> Any:
    lib = make_library(shape_of(), 2, 5)
    lib.dead_ends, lib.dead_ends_place = kept(), PLACE
    return lib


def test_dead_ends_are_saved_and_loaded_bit_for_bit(tmp_path: Path, library: Any) -> None:
    path = tmp_path / "lib.npz"
    save_library(library, path)
    loaded = load_library(path)
    assert loaded.dead_ends_place == PLACE
    for name in ("origin", "cells", "time"):
        got, want = getattr(loaded.dead_ends, name), getattr(library.dead_ends, name)
        np.testing.assert_array_equal(got, want)
        assert got.dtype == want.dtype
    assert library_bytes(loaded) == path.read_bytes()
    with np.load(path, allow_pickle=False) as npz:
        assert int(npz["version"]) == LIBRARY_VERSION == 2


def test_dead_ends_of_another_place_are_replaced_by_new_ones(library: Any) -> None:
    held = library.dead_ends
    assert library.dead_ends_at(PLACE) is held
    other = library.dead_ends_at(PLACE.replace("0123abcd", "ffff"))
    assert other is not held and other.origin is None and other.cells.shape == (0, 2)
    assert library.dead_ends is other


def test_a_version_1_file_loads_with_no_dead_ends(
    tmp_path: Path, library: Any, npz_writer: Any
) -> None:
    """A version-1 file holds what version 2 holds but the dead ends (the members the
    code of version 1 wrote)."""
    arrays = {k: v for k, v in library.to_arrays().items() if not k.startswith("dead_ends")}
    arrays["version"] = np.array(1)
    loaded = load_library(npz_writer(tmp_path / "v1.npz", arrays))
    assert loaded.dead_ends_place == "" and loaded.dead_ends.origin is None
    assert loaded.n_cases == library.n_cases
    np.testing.assert_array_equal(loaded.cases[:2], library.cases[:2])


SPOILT: list[tuple[str, dict[str, Any], str]] = [
    (
        "cell outside",
        {"dead_ends_cells": np.array([[0, 8], [3, 2], [7, 7]], np.int16)},
        "outside its 8×8 grid",
    ),
    ("negative cell", {"dead_ends_cells": np.array([[-1, 0], [3, 2], [7, 7]], np.int16)}, "out"),
    ("cell twice", {"dead_ends_cells": np.array([[1, 1], [1, 1], [2, 2]], np.int16)}, "twice"),
    ("nan time", {"dead_ends_time": np.array([0.1, np.nan, 3.0], np.float32)}, "times outside"),
    ("zero time", {"dead_ends_time": np.array([0.1, 0.0, 3.0], np.float32)}, "times outside"),
    (
        "huge time",
        {"dead_ends_time": np.array([0.1, 2 * MAX_DEAD_END_TIME, 3.0], np.float32)},
        "times outside",
    ),
    ("short time", {"dead_ends_time": np.array([0.1], np.float32)}, "expected (2,), (m, 2)"),
    ("flat cells", {"dead_ends_cells": np.array([1, 2, 3], np.int16)}, "expected (2,), (m, 2)"),
    ("origin of 3", {"dead_ends_origin": np.zeros(3)}, "expected (2,), (m, 2)"),
    ("infinite origin", {"dead_ends_origin": np.array([np.inf, 0.0])}, "not finite"),
    ("float cells", {"dead_ends_cells": np.zeros((3, 2))}, "dtypes"),
    ("no place", {"dead_ends_place": np.array("")}, "without a place"),
    ("bad place", {"dead_ends_place": np.array("{side")}, "unreadable"),
    ("place without side", {"dead_ends_place": np.array('{"world": "w"}')}, "unreadable"),
    ("huge grid", {"dead_ends_place": np.array('{"side": 100000}')}, "more than the limit"),
    ("long place", {"dead_ends_place": np.array("x" * 600)}, "longer than"),
]


@pytest.mark.parametrize(("name", "spoil", "fragment"), SPOILT, ids=[s[0] for s in SPOILT])
def test_a_spoilt_dead_end_member_is_one_line(
    tmp_path: Path,
    library: Any,
    npz_writer: Any,
    name: str,
    spoil: dict[str, Any],
    fragment: str,
) -> None:
    path = npz_writer(tmp_path / "bad.npz", {**library.to_arrays(), **spoil})
    with pytest.raises(InputError) as info:
        load_library(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message and fragment in message, message


@pytest.mark.parametrize("missing", ["dead_ends_place", "dead_ends_cells"])
def test_a_version_2_file_without_its_dead_ends_is_refused(
    tmp_path: Path, library: Any, npz_writer: Any, missing: str
) -> None:
    arrays = {k: v for k, v in library.to_arrays().items() if k != missing}
    with pytest.raises(InputError, match=missing):
        load_library(npz_writer(tmp_path / "bad.npz", arrays))


def test_a_run_continued_from_the_library_continues_its_dead_ends(tmp_path: Path) -> None:
    """Four trials in one go, and two then two more from the saved library: the same
    trials, since the library brings the canyon's dead ends back with it."""
    world = load_world(CANYON)
    config = SinsConfig(trial={"time_limit": 90.0})
    once = [r.result for r in iter_trials(world, config, make_learner(config), trials=4, seed=3)]
    learner = make_learner(config)
    first = [r.result for r in iter_trials(world, config, learner, trials=2, seed=3)]
    path = tmp_path / "lib.npz"
    save_library(learner.library, path)  # type: ignore[attr-defined]
    library = load_library(path)
    assert library.dead_ends_place == dead_end_place(world, config.navigator.avoid_past)
    assert library.dead_ends.cells.shape[0] > 0
    again = make_learner(config, library)
    rest = [
        r.result
        for r in iter_trials(world, config, again, trials=2, seed=3, experience_start=2)
    ]
    for got, want in zip(first + rest, once, strict=True):
        assert (got.time, got.reached, got.steps) == (want.time, want.reached, want.steps)
        np.testing.assert_array_equal(got.path, want.path)
    # the same library in another world starts that world's dead ends afresh
    other = load_world(ROOT / "worlds" / "clutter15.yaml")
    assert dead_end_place(other, config.navigator.avoid_past) != library.dead_ends_place


def test_library_show_says_what_dead_ends_it_holds(library: Any, shape_of: Any) -> None:
    from sins.cbr.library import CaseLibrary
    from sins.cbr.summary import library_summary

    head, _ = library_summary(library)
    assert "dead ends: 3 cells of 0.5 m holding 15.6 s (world 0123abcd)" in head
    head, _ = library_summary(CaseLibrary(shape_of()))
    assert "dead ends: none kept" in head


def test_sins_run_says_when_the_library_holds_another_worlds_dead_ends(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from sins.cli import app

    lib, config = tmp_path / "lib.npz", tmp_path / "c.yaml"
    config.write_text("trial: {time_limit: 40}\n")
    runner = CliRunner()
    args = ["run", str(CANYON), "--library", str(lib), "--config", str(config)]
    result = runner.invoke(app, [*args, "--out", str(tmp_path / "a")])
    assert result.exit_code == 0, result.stderr
    assert load_library(lib).dead_ends.cells.shape[0] > 0
    assert "dead ends" not in result.stderr
    again = runner.invoke(app, [*args, "--out", str(tmp_path / "b")])  # the same world: no note
    assert again.exit_code == 0 and "dead ends" not in again.stderr
    clutter = str(ROOT / "worlds" / "clutter15.yaml")
    args[1] = clutter
    other = runner.invoke(app, [*args, "--out", str(tmp_path / "c")])
    assert other.exit_code == 0, other.stderr
    assert "holds the dead ends of another world" in other.stderr
    library = load_library(lib)
    assert library.dead_ends_place == dead_end_place(
        load_world(Path(clutter)), SinsConfig().navigator.avoid_past
    )


def test_a_library_saved_before_its_first_trial_ends_loads(tmp_path: Path) -> None:
    """A run that fails in its first trial still saves a library (``sins robot`` does):
    its dead ends have a place but nothing yet, and it must load."""
    from sins.cbr.library import CaseLibrary

    library = CaseLibrary.empty(SinsConfig())
    library.dead_ends_at(PLACE)  # what iter_trials does before the first trial
    path = tmp_path / "lib.npz"
    save_library(library, path)
    loaded = load_library(path)
    assert loaded.dead_ends_place == "" and loaded.dead_ends.origin is None


def test_a_frozen_library_uses_its_dead_ends_and_keeps_them_as_they_were() -> None:
    world = load_world(CANYON)
    config = SinsConfig(
        trial={"time_limit": 90.0}, learner={"memory": "frozen", "freeze_after": 1}
    )
    learner = make_learner(config)
    list(iter_trials(world, config, learner, trials=1, seed=3))
    library = learner.library  # type: ignore[attr-defined]
    after_one = (library.dead_ends.cells.copy(), library.dead_ends.time.copy())
    assert after_one[0].shape[0] > 0  # learnt while the library learnt
    list(iter_trials(world, config, learner, trials=2, seed=3, experience_start=1))
    np.testing.assert_array_equal(library.dead_ends.cells, after_one[0])
    np.testing.assert_array_equal(library.dead_ends.time, after_one[1])


def test_odd_places_and_a_version_1_file_with_dead_ends_are_refused(
    tmp_path: Path, library: Any, npz_writer: Any
) -> None:
    empty = {
        "dead_ends_origin": np.zeros(2),
        "dead_ends_cells": np.zeros((0, 2), np.int16),
        "dead_ends_time": np.zeros(0, np.float32),
    }
    bad = {**library.to_arrays(), **empty, "dead_ends_place": np.array('{"side": -5}')}
    with pytest.raises(InputError, match="more than the limit"):
        load_library(npz_writer(tmp_path / "a.npz", bad))
    old = {**library.to_arrays(), "version": np.array(1)}
    with pytest.raises(InputError, match="version-1 case library cannot hold dead ends"):
        load_library(npz_writer(tmp_path / "b.npz", old))
