"""Dead ends kept from trial to trial (``navigator.avoid_past.keep: dead-ends``;
sins.agent.avoid_past.DeadEnds): the loop erasure against hand-traced paths, what the memory
keeps and recalls, the default and ``keep: trial``, and that the Gym
environments never carry it from one episode to the next."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from sins.agent.avoid_past import DeadEnds, PastMemory, route_cells
from sins.agent.trials import iter_trials, kept_memory
from sins.cli import app
from sins.config import AvoidPastConfig, SinsConfig, config_digest, load_config
from sins.learners import make_learner
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[2]
CANYON = ROOT / "worlds" / "box-canyon.yaml"
CFG = AvoidPastConfig(gain=2.0, cell=1.0, radius=2.0, saturation=3.0, extent=8.0, goal_fade=0.0)
"""An 8 × 8 memory of 1 m cells."""
ORIGIN = np.zeros(2)


def cells(*ij: tuple[int, int]) -> list[tuple[int, int]]:
    return [tuple(c) for c in ij]


def route(*xy: tuple[float, float]) -> list[tuple[int, int]]:
    got = route_cells(np.array(xy, dtype=float), ORIGIN, 1.0, 8)
    return [(int(a), int(b)) for a, b in got]


def test_a_path_without_loops_is_its_own_route_one_cell_each():
    assert route((0.5, 0.5), (0.7, 0.5), (1.5, 0.5), (2.5, 0.5), (2.5, 1.5)) == cells(
        (0, 0), (1, 0), (2, 0), (2, 1)
    )


def test_a_dead_end_entered_and_left_is_cut_out():
    # along row 0 to x = 3, up a blind alley (3, 1) → (3, 2), back down, then on to x = 5
    path = [(0.5, 0.5), (1.5, 0.5), (2.5, 0.5), (3.5, 0.5), (3.5, 1.5), (3.5, 2.5)]
    path += [(3.5, 1.5), (3.5, 0.5), (4.5, 0.5), (5.5, 0.5)]
    assert route(*path) == cells((0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0))


def test_a_loop_is_cut_back_to_where_it_closed_and_off_grid_points_are_skipped():
    # a square loop from (1, 1) round and back to it, a step off the grid, then on
    path = [(1.5, 1.5), (2.5, 1.5), (2.5, 2.5), (1.5, 2.5), (1.5, 1.5), (-3.0, 1.5)]
    path += [(1.5, 0.5), (9.5, 0.5), (2.5, 0.5)]
    assert route(*path) == cells((1, 1), (1, 0), (2, 0))


def memory() -> PastMemory:
    m = PastMemory(CFG, 2, dt=0.5)
    live = np.ones(2, dtype=np.bool_)
    # origin: the first position less half the extent, (4, 4) - 4 = (0, 0)
    m.advance(np.array([[4.0, 4.0], [4.0, 4.0]]), np.full((2, 2), 100.0), live)
    return m


def test_keep_holds_the_time_off_the_route_and_recall_starts_the_next_trial_with_it():
    m = memory()
    m.grid[0] = 0.0
    m.grid[0, 4, 4] = 1.0  # on the route below
    m.grid[0, 5, 4] = 2.0  # on it
    m.grid[0, 4, 6] = 7.5  # a dead end beside it
    m.grid[0, 1, 1] = 0.5  # a loop's cell
    m.refresh(0)
    path = np.array([[4.5, 4.5], [5.5, 4.5]])
    kept = DeadEnds()
    m.keep(0, path, kept)
    np.testing.assert_array_equal(kept.origin, [0.0, 0.0])
    assert sorted(map(tuple, kept.cells.tolist())) == [(1, 1), (4, 6)]
    assert dict(zip(map(tuple, kept.cells.tolist()), kept.time.tolist(), strict=True)) == {
        (1, 1): 0.5,
        (4, 6): 7.5,
    }
    # robot 1 begins a trial with it: its memory is what was kept, and pushes as a
    # memory written cell by cell would
    m.reset(1)
    m.recall(1, kept)
    want = PastMemory(CFG, 1, dt=0.5)
    want.grid[0, 1, 1], want.grid[0, 4, 6] = 0.5, 7.5
    want.origin[0], want._fresh[0] = 0.0, False
    want.refresh(0)
    np.testing.assert_array_equal(m.grid[1], want.grid[0])
    np.testing.assert_array_equal(m._span[1], want._span[0])
    at = np.array([[4.5, 5.5], [4.5, 5.5]])
    live = np.array([False, True])
    push = m.advance(at, np.full((2, 2), 100.0), live)[1]
    assert push[1] < 0.0  # away from the dead end at y = 6.5


def _numpy_keep(grid: np.ndarray, path: np.ndarray, origin: np.ndarray, cell: float):
    """What PastMemory.keep computed with numpy before its compiled pass (the reference)."""
    side = grid.shape[1]
    grid = grid.copy()
    on = route_cells(path, origin, cell, side)
    grid[on[:, 0], on[:, 1]] = 0.0
    held = np.argwhere(grid != 0.0).astype(np.int16)
    return held, grid[held[:, 0], held[:, 1]]


def _numpy_spans(grid: np.ndarray) -> np.ndarray:
    side = grid.shape[1]
    held = grid != 0.0
    rows = held.any(axis=1)
    return np.stack([np.where(rows, held.argmax(axis=1), side),
                     np.where(rows, side - 1 - held[:, ::-1].argmax(axis=1), -1)], axis=1)


@pytest.mark.parametrize("seed", range(6))
def test_keep_and_the_visited_columns_are_what_numpy_computed(seed):
    """keep (loop erasure with a reused scratch, the off-route cells in one pass) and
    refresh against the numpy code they replaced, on random memories and wandering paths
    that leave the grid, loop and come back; the scratch stays clean between trials."""
    rng = np.random.default_rng(seed)
    cfg = AvoidPastConfig(gain=2.0, cell=0.5, radius=2.0, saturation=3.0, extent=10.0,
                          goal_fade=0.0)
    m = PastMemory(cfg, 1, dt=0.1)
    side = m.grid.shape[1]
    for _ in range(4):  # the same memory's scratch, trial after trial
        m.reset(0)
        m.advance(np.array([[5.0, 5.0]]), np.full((1, 2), 100.0), np.ones(1, dtype=np.bool_))
        grid = np.where(rng.random((side, side)) < 0.3, rng.random((side, side)), 0.0)
        grid[rng.random((side, side)) < 0.05] = -0.0  # signed zeros hold no time
        m.grid[0] = grid.astype(np.float32)
        m.refresh(0)
        np.testing.assert_array_equal(m._span[0], _numpy_spans(m.grid[0]))
        steps = rng.normal(0.0, 0.6, (int(rng.integers(1, 400)), 2))
        path = m.origin[0] + 5.0 + np.cumsum(steps, axis=0)  # wanders off the grid, too
        kept = DeadEnds()
        m.keep(0, path, kept)
        cells_want, time_want = _numpy_keep(m.grid[0], path, m.origin[0], cfg.cell)
        assert kept.cells.dtype == np.int16 and kept.time.dtype == np.float32
        np.testing.assert_array_equal(kept.cells, cells_want)
        np.testing.assert_array_equal(kept.time, time_want)
        assert m._where is not None and (m._where == -1).all()
        assert not m._wiped.any()
    empty = np.zeros((side, side), dtype=np.float32)
    m.grid[0] = empty
    m.refresh(0)
    np.testing.assert_array_equal(m._span[0], _numpy_spans(empty))


def test_recalling_an_empty_keep_is_a_fresh_trial():
    m = memory()
    m.reset(0)
    m.recall(0, DeadEnds())
    assert m._fresh[0]


def test_keep_is_on_by_default_and_keep_trial_keeps_nothing():
    default = SinsConfig()
    assert default.navigator.avoid_past.keep == "dead-ends"
    assert isinstance(kept_memory(default, make_learner(default), "w"), DeadEnds)
    trial = SinsConfig.model_validate({"navigator": {"avoid_past": {"keep": "trial"}}})
    assert kept_memory(trial, make_learner(trial), "w") is None
    assert config_digest(trial) != config_digest(default)
    # without the schema there is no memory to keep, and nothing changes
    paper = load_config("paper")
    assert paper.navigator.avoid_past.keep == "dead-ends"
    assert kept_memory(paper, make_learner(paper), "w") is None
    doc = paper.model_dump(mode="json")
    doc["navigator"]["avoid_past"]["keep"] = "trial"
    paper_trial = SinsConfig.model_validate(doc)
    assert kept_memory(paper_trial, make_learner(paper_trial), "w") is None
    # (no identity exceptions since version 4: a value set is a value in the digest)
    assert config_digest(paper_trial) != config_digest(paper)


def _config(keep: str, **over: object) -> SinsConfig:
    return SinsConfig.model_validate({"navigator": {"avoid_past": {"keep": keep}}, **over})


def test_a_learner_that_keeps_the_canyon_learns_to_pass_it():
    """SINS in the project's box canyon, six trials from the same start: the first trial
    is the same either way; with the dead ends kept, the last trials stay out of the U
    and take well under the time they take when every trial begins empty."""
    world = load_world(CANYON)
    runs = {}
    for keep in ("trial", "dead-ends"):
        config = _config(keep)
        records = list(iter_trials(world, config, make_learner(config), trials=6, seed=3))
        runs[keep] = [r.result for r in records]
    empty, kept = runs["trial"], runs["dead-ends"]
    np.testing.assert_array_equal(empty[0].path, kept[0].path)

    def in_canyon(path: np.ndarray) -> int:
        # steps inside the U (worlds/box-canyon.yaml: walls at x 11 and 19, y 12 to 18)
        x, y = path[:, 0], path[:, 1]
        return int(((x > 11.0) & (x < 19.0) & (y > 12.0) & (y < 18.0)).sum())

    assert all(r.reached for r in kept[-2:])
    assert sum(r.time for r in kept[-2:]) < 0.8 * sum(r.time for r in empty[-2:])
    assert in_canyon(kept[-1].path) < 0.5 * in_canyon(empty[-1].path)


def test_fixed_gains_and_a_library_reset_every_trial_keep_nothing():
    world = load_world(CANYON)
    for over in ({"learner": "fixed"}, {"learner": {"memory": "reset"}}):
        keep, trial = _config("dead-ends", **over), _config("trial", **over)
        assert kept_memory(keep, make_learner(keep), world) is None
        times = [
            [r.result.time for r in iter_trials(world, c, make_learner(c), trials=2, seed=3)]
            for c in (keep, trial)
        ]
        assert times[0] == times[1]


def test_the_gym_environment_carries_nothing_from_one_episode_to_the_next():
    """An episode is the same whatever ran before it (gymnasium's ``reset(seed=…)``),
    with the default configuration's ``keep: dead-ends`` too."""
    pytest.importorskip("gymnasium")
    from sins.gym import NavigationEnv

    env = NavigationEnv(CANYON, SinsConfig(trial={"time_limit": 60.0}))
    action = np.full(4, 0.5)

    def episode(seed: int) -> np.ndarray:
        env.reset(seed=seed)
        while True:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                assert env.result is not None
                return env.result.path

    first = episode(3)
    episode(4)
    np.testing.assert_array_equal(episode(3), first)


def test_sins_run_keeps_dead_ends_and_refuses_a_wrong_value(tmp_path: Path):
    config = tmp_path / "c.yaml"
    config.write_text("trial: {time_limit: 30}\nnavigator: {avoid_past: {keep: dead-ends}}\n")
    out = tmp_path / "out"
    args = ["run", str(CANYON), "--config", str(config), "--out", str(out), "--trials", "2"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.stderr
    assert len((out / "trials.csv").read_text().splitlines()) == 3
    assert "keep: dead-ends" in (out / "config.yaml").read_text()
    config.write_text("navigator: {avoid_past: {keep: forever}}\n")
    bad = tmp_path / "bad"
    args = ["run", str(CANYON), "--config", str(config), "--out", str(bad)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert "keep" in result.stderr and "dead-ends" in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not bad.exists()
