"""Robot figures: the room moved into the start frame by hand-computed values, path panels
that keep the room's aspect ratio, every trial drawn, and "no map" without a room."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

from sins.robot.emuworld import EmuWorld, lab_world
from sins.robot.plots import RoomMap, _trials_text, plot_study, plot_trial_path

GOAL = np.array([3.0, 0.0])


def test_the_room_is_drawn_in_the_start_frame() -> None:
    # start (1, 1) facing +y: world (1, 3) is 2 m ahead (+x), world (0, 1) is 1 m left (+y)
    room = EmuWorld(
        width=4.0, height=5.0, start=(1.0, 1.0), goal=(1.0, 4.0),
        obstacles=np.array([[1.0, 3.0, 0.5], [0.0, 1.0, 0.2]]), start_heading=math.pi / 2,
    )
    moved = RoomMap.from_emu_world(room)
    np.testing.assert_allclose(moved.circles, [[2.0, 0.0, 0.5], [0.0, 1.0, 0.2]], atol=1e-12)
    # the first wall is the bottom side (0,0)-(4,0): 1 m behind the start, spanning y 1 .. -3
    np.testing.assert_allclose(moved.segments[0], [-1.0, 1.0, -1.0, -3.0], atol=1e-12)
    assert room.goal_in_start_frame() == pytest.approx((3.0, 0.0))


def _paths(n: int) -> dict[int, np.ndarray]:
    t = np.linspace(0.0, 1.0, 30)[:, None]
    return {k: np.hstack([3.0 * t, 0.2 * k * np.sin(math.pi * t)]) for k in range(1, n + 1)}


def _size(path: Path) -> tuple[int, int]:
    height, width = mpimg.imread(path).shape[:2]
    return width, height


def test_the_path_panel_keeps_the_rooms_aspect(tmp_path: Path) -> None:
    room = RoomMap.from_emu_world(lab_world())
    paths = _paths(12)
    times, virtual = [30.0 + k for k in paths], [k % 3 for k in paths]
    plot_study(paths, list(paths), times, virtual, GOAL, 0.5, tmp_path / "room.png", room)
    plot_study(paths, list(paths), times, virtual, GOAL, 0.5, tmp_path / "nomap.png")
    width, height = _size(tmp_path / "room.png")
    assert width > 1.5 * height  # a wide room beside two metric panels, not a strip
    assert _size(tmp_path / "nomap.png")[0] > 0
    plot_trial_path(paths[1], GOAL, 0.5, tmp_path / "one.png", "trial 1", room)
    w1, h1 = _size(tmp_path / "one.png")
    extent = np.ptp(room.points(), axis=0)
    assert w1 / h1 == pytest.approx(extent[0] / extent[1], rel=0.35)


def test_the_title_says_which_trials_are_drawn() -> None:
    assert _trials_text([1, 2, 3], [1, 2, 3]) == "all 3 trials"
    assert _trials_text([4, 5], [1, 2, 3, 4, 5]).startswith("trials 4–5 of 5 (this run")
    assert _trials_text([5], [1, 2, 3, 4, 5]).startswith("trial 5 of 5")
