"""Path figures over a world: the legend sits outside the arena (inside, it hid walls), and
an imported map's axes say how they relate to the map's frame, as ``sins world show``'s."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.figure import Figure

import sins.maps.plot as mplot
import sins.robot.plots as rplots
import sins.viz.plots as splots
from sins.robot.emuworld import lab_world
from sins.sim.world import load_world

WORLDS = Path(__file__).resolve().parents[2] / "worlds"
GOAL = np.array([3.0, 0.0])


@pytest.fixture
def captured(monkeypatch: pytest.MonkeyPatch) -> list[Figure]:
    figures: list[Figure] = []

    def keep(fig: Figure, path: Path, *args: Any, **kwargs: Any) -> None:
        figures.append(fig)

    for module in (splots, rplots, mplot):
        monkeypatch.setattr(module, "save_figure", keep)
    return figures


def _outside(fig: Figure, ax: Any) -> None:
    """``ax``'s legend, as drawn, covers no part of ``ax`` nor any other panel."""
    fig.canvas.draw()
    legend = ax.get_legend()
    assert legend is not None
    box = legend.get_window_extent()
    for other in fig.axes:
        assert not box.overlaps(other.get_window_extent()), other.get_label() or other


def _robot_paths(n: int) -> dict[int, np.ndarray]:
    t = np.linspace(0.0, 1.0, 30)[:, None]
    return {k: np.hstack([3.0 * t, 0.2 * k * np.sin(math.pi * t)]) for k in range(1, n + 1)}


@pytest.mark.parametrize("trials", [5, 12])  # named in the legend; coloured by a bar
def test_the_robot_study_legend_is_outside_the_room(trials: int, captured: list[Figure],
                                                    tmp_path: Path) -> None:
    room = rplots.RoomMap.from_emu_world(lab_world())
    paths = _robot_paths(trials)
    rplots.plot_study(paths, list(paths), [30.0] * trials, [0] * trials, GOAL, 0.5,
                      tmp_path / "paths.png", room)
    fig = captured[0]
    _outside(fig, fig.axes[0])


def test_the_robot_trial_legend_is_outside_the_room(captured: list[Figure],
                                                    tmp_path: Path) -> None:
    room = rplots.RoomMap.from_emu_world(lab_world())
    rplots.plot_trial_path(_robot_paths(1)[1], GOAL, 0.5, tmp_path / "t.png", "trial 1", room)
    fig = captured[0]
    _outside(fig, fig.axes[0])


def test_the_run_paths_legend_is_outside_the_arena(captured: list[Figure],
                                                   tmp_path: Path) -> None:
    world = load_world(WORLDS / "clutter15.yaml")
    paths = [np.array([[3.0, 3.0], [4.0, 4.0 + k]]) for k in range(3)]
    splots.plot_paths(world, paths, ["trial 1", "trial 2", "trial 3"], tmp_path / "p.png",
                      times=[10.0, 20.0, 30.0])
    fig = captured[0]
    _outside(fig, fig.axes[0])


def test_an_imported_maps_paths_name_its_frame_as_world_show_does(
        captured: list[Figure], tmp_path: Path) -> None:
    world = load_world(WORLDS / "turtlebot3.yaml")
    assert world.map is not None and world.map.offset == pytest.approx((-2.85, -2.5))
    splots.plot_paths(world, [np.array([[1.0, 2.0], [2.0, 2.5]])], ["trial 1"],
                      tmp_path / "p.png", times=[12.0])
    mplot.plot_imported_world(world, WORLDS / "turtlebot3.yaml", tmp_path / "w.png")
    paths, shown = captured[0].axes[0], captured[1].axes[0]
    assert paths.get_xlabel() == "x (m) = map x + 2.85"
    assert paths.get_ylabel() == "y (m) = map y + 2.5"
    assert (paths.get_xlabel(), paths.get_ylabel()) == (shown.get_xlabel(), shown.get_ylabel())


def test_a_positive_offset_is_subtracted_and_other_worlds_are_plain_metres() -> None:
    world = load_world(WORLDS / "turtlebot3.yaml")
    assert world.map is not None
    moved = replace(world, map=world.map.model_copy(update={"offset": (3.5, -1.0)}))
    assert splots.axis_labels(moved) == ("x (m) = map x − 3.5", "y (m) = map y + 1")
    assert splots.axis_labels(load_world(WORLDS / "clutter15.yaml")) == ("x (m)", "y (m)")
