"""The BARN Challenge's metric (:mod:`sins.maps.barn_metric`): the grid read back from
the cylinders, the Jackal's C-space, the shortest path against hand-computed lengths and
a reference graph search, the optimal time, and the score of a run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from barn_helpers import BARN_1, BARN_111, barn_layout
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import dijkstra

from sins.errors import InputError
from sins.maps.barn import BARN_GOAL, BARN_START
from sins.maps.barn_metric import (
    barn_cspace,
    barn_grid,
    barn_optimal_time,
    barn_path_length,
    barn_score,
    grid_path_length,
)
from sins.maps.gazebo import read_gazebo_world

INF = math.inf
X16 = -4.425 + 0.15 * 16
"""Gazebo x of the grid's row 16, the nearest to the start's x = −2."""


def empty_grid() -> np.ndarray:
    return np.zeros((30, 30), dtype=bool)


# ------------------------------------------------------------------ the grid and C-space


def test_the_grid_of_a_real_world_is_its_cylinders_past_the_containment_walls() -> None:
    discs = read_gazebo_world(BARN_1).discs
    grid = barn_grid(discs)
    assert grid is not None and grid.shape == (30, 30)
    assert grid[0].all() and grid[-1].all()  # the corridor's sides
    # 237 cylinders: 30 in the back wall, 2 × 33 along the sides before the grid
    assert int(grid.sum()) == 237 - 30 - 66
    # and drawn back as BARN lays a world out, the grid gives exactly those cylinders
    again = {tuple(d) for d in np.round(barn_layout(grid), 4)}
    assert again == {tuple(d) for d in np.round(discs, 4)}


@pytest.mark.parametrize(
    "change",
    ["radius", "off the lattice", "beyond the grid", "none"],
)
def test_cylinders_not_laid_out_as_barn_have_no_grid(change: str) -> None:
    discs = barn_layout(empty_grid())
    if change == "radius":
        discs[-1, 2] = 0.1
    elif change == "off the lattice":
        discs[-1, 0] += 0.01
    elif change == "beyond the grid":
        discs[-1, 1] += 0.15  # the last column's cylinder moved a column further
    else:
        discs = discs[:0]
    assert barn_grid(discs) is None


def test_the_cspace_keeps_two_cells_from_every_cylinder() -> None:
    grid = empty_grid()
    grid[10, 20] = True
    free = barn_cspace(grid)
    blocked = np.argwhere(~free)
    assert blocked.min(axis=0).tolist() == [8, 18] and blocked.max(axis=0).tolist() == [12, 22]
    assert int((~free).sum()) == 25
    # cells beyond the grid are free: a cylinder on the border blocks only its own side
    edge = empty_grid()
    edge[0, 0] = True
    assert int((~barn_cspace(edge)).sum()) == 9


# ------------------------------------------------------------------ the shortest path


def test_path_lengths_worked_by_hand() -> None:
    one_row = np.ones((1, 3), dtype=bool)
    assert grid_path_length(one_row, np.array([0.5]), np.array([0.25]), 1.0) == 2.75
    ring = np.ones((3, 3), dtype=bool)
    ring[1, 1] = False  # enter at (0, 0) only, leave from (2, 2) only: round the centre
    path = grid_path_length(ring, np.array([0.0, INF, INF]), np.array([INF, INF, 0.0]), 1.0)
    assert path == pytest.approx(2.0 + math.sqrt(2.0))  # a side step, a diagonal, a side step
    # the cheaper entry and exit through a diagonal step
    two = np.ones((2, 2), dtype=bool)
    assert grid_path_length(two, np.array([5.0, 0.0]), np.array([0.0, 5.0]), 0.1) == (
        pytest.approx(0.1 * math.sqrt(2.0))
    )
    # no diagonal step between two blocked side cells, as in BARN's generator
    pinch = np.array([[True, False], [False, True]])
    assert grid_path_length(pinch, np.array([0.0, INF]), np.array([INF, 0.0]), 1.0) == INF
    assert grid_path_length(np.zeros((2, 2), dtype=bool), np.zeros(2), np.zeros(2), 1.0) == INF


def test_an_open_corridor_is_the_straight_line_of_ten_metres() -> None:
    grid = empty_grid()
    # on the lattice: 2.175 m to the grid, 29 cells of 0.15 m, 3.475 m from it to the goal
    assert barn_path_length(grid, (X16, 3.0), (X16, 13.0)) == pytest.approx(10.0)
    assert barn_optimal_time(grid, (X16, 3.0), (X16, 13.0)) == pytest.approx(5.0)
    # the protocol's start and goal are 2.5 cm off row 16: two legs a little longer
    legs = math.hypot(0.025, 2.175) + math.hypot(0.025, 3.475)
    assert barn_path_length(grid, BARN_START, BARN_GOAL) == pytest.approx(legs + 29 * 0.15)


def _reference_length(grid: np.ndarray, start: tuple[float, float], goal: tuple[float, float]):
    """The same path by scipy's graph search over an explicit graph: a source, the 900
    cells, a sink."""
    free = barn_cspace(grid)
    source, sink = 900, 901
    graph = lil_matrix((902, 902))
    for r in range(30):
        x = -4.425 + 0.15 * r
        if free[r, 0]:
            graph[source, r * 30] = math.hypot(x - start[0], 5.175 - start[1])
        if free[r, 29]:
            graph[r * 30 + 29, sink] = math.hypot(x - goal[0], goal[1] - (5.175 + 29 * 0.15))
        for c in range(30):
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    rr, cc = r + dr, c + dc
                    if (dr, dc) == (0, 0) or not (0 <= rr < 30 and 0 <= cc < 30):
                        continue
                    if not (free[r, c] and free[rr, cc]):
                        continue
                    if dr and dc and not free[r + dr, c] and not free[r, c + dc]:
                        continue
                    graph[r * 30 + c, rr * 30 + cc] = 0.15 * math.hypot(dr, dc)
    return dijkstra(graph.tocsr(), indices=source)[sink]


def test_a_bar_across_the_grid_is_the_reference_detour() -> None:
    grid = empty_grid()
    grid[:22, 15] = True  # a bar from one side: the Jackal passes at rows 24-26 only
    length = barn_path_length(grid, BARN_START, BARN_GOAL)
    assert length > 10.3
    assert length == pytest.approx(_reference_length(grid, BARN_START, BARN_GOAL), abs=1e-9)


@pytest.mark.parametrize(("path", "seconds"), [(BARN_1, 5.1058), (BARN_111, 6.1701)])
def test_the_shipped_worlds_optimal_times(path, seconds) -> None:
    grid = barn_grid(read_gazebo_world(path).discs)
    assert grid is not None
    ot = barn_optimal_time(grid, BARN_START, BARN_GOAL)
    assert ot == pytest.approx(seconds, abs=1e-4)
    assert ot == pytest.approx(_reference_length(grid, BARN_START, BARN_GOAL) / 2.0, abs=1e-9)


def test_a_closed_grid_or_a_start_inside_it_is_refused() -> None:
    grid = empty_grid()
    grid[:, 15] = True
    assert barn_path_length(grid, BARN_START, BARN_GOAL) == INF
    with pytest.raises(InputError, match="no path across the BARN grid"):
        barn_optimal_time(grid, BARN_START, BARN_GOAL)
    with pytest.raises(InputError, match=r"start before the grid \(y < 5.175 m\)"):
        barn_path_length(empty_grid(), (-2.0, 7.0), BARN_GOAL)


# ------------------------------------------------------------------ the score


@pytest.mark.parametrize(
    ("success", "actual", "score"),
    [
        (True, 12.0, 5.0 / 12.0),  # between 2·OT and 8·OT: OT / AT
        (True, 3.0, 0.5),  # faster than 2·OT counts as 2·OT
        (True, 10.0, 0.5),
        (True, 100.0, 0.125),  # slower than 8·OT counts as 8·OT
        (False, 12.0, 0.0),  # a collision or a timeout scores nothing
    ],
)
def test_the_score_of_a_run_worked_by_hand(success, actual, score) -> None:
    assert barn_score(success, actual, 5.0) == pytest.approx(score)


@pytest.mark.parametrize(
    ("actual", "optimal", "fragment"),
    [(float("nan"), 5.0, "actual_time"), (-1.0, 5.0, "actual_time"),
     (10.0, 0.0, "optimal_time"), (10.0, float("inf"), "optimal_time")],
)
def test_the_score_refuses_impossible_times(actual, optimal, fragment) -> None:
    with pytest.raises(InputError, match=fragment):
        barn_score(True, actual, optimal)
