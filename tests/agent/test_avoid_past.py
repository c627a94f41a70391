"""The avoid-past schema (Balch & Arkin 1993; sins.agent.avoid_past.PastMemory) against
hand-computed vectors, its batch independence, its bounds, and what it is for: a box
canyon that the paper's three schemas cannot leave."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError
from typer.testing import CliRunner

from sins.agent.avoid_past import MAX_PAST_BYTES, PastMemory
from sins.agent.body import Percept
from sins.agent.navigator import Navigator
from sins.agent.params import SchemaParams
from sins.cli import app
from sins.config import MAX_PAST_CELLS, AvoidPastConfig, NavigatorConfig, SinsConfig, load_config
from sins.sim.fleet import MAX_FLEET

ROOT = Path(__file__).resolve().parents[2]
CFG = AvoidPastConfig(gain=2.0, cell=0.5, radius=2.0, saturation=3.0, extent=8.0, goal_fade=0.0)
"""A 16 × 16 memory of 0.5 m cells, centred where the robot begins, not fading at the goal."""
FAR = np.array([[100.0, 100.0]])
"""A goal far away."""


def memory(size: int = 1) -> PastMemory:
    return PastMemory(CFG, size, dt=0.1)


def at(*xy: tuple[float, float]) -> np.ndarray:
    return np.array(xy, dtype=float)


def test_an_empty_memory_pushes_nowhere_and_records_the_step() -> None:
    m = memory()
    live = np.ones(1, dtype=np.bool_)
    np.testing.assert_array_equal(m.advance(at((0.1, 0.1)), FAR, live), [[0.0, 0.0]])
    # the origin is the first position minus half the extent: (-3.9, -3.9); (0.1, 0.1)
    # is in cell (8, 8), which now holds one step
    np.testing.assert_allclose(m.origin[0], [-3.9, -3.9])
    assert m.grid[0, 8, 8] == pytest.approx(0.1)
    assert m.grid.sum() == pytest.approx(0.1)


def test_one_cell_pushes_away_from_its_centre_with_the_stated_magnitude() -> None:
    m = memory()
    live = np.ones(1, dtype=np.bool_)
    m.advance(at((0.0, 0.0)), FAR, live)  # origin (-4, -4); cell (8, 8) centred at (0.25, 0.25)
    m.grid[0] = 0.0
    m.grid[0, 8, 8] = 1.5  # seconds
    m.refresh(0)
    # from (1.25, 0.25): d = 1, weight 1.5 × (1 - 1/2) = 0.75 along +x; below the
    # saturation of 3 s the length is gain × 0.75 / 3 = 0.5
    np.testing.assert_allclose(m.advance(at((1.25, 0.25)), FAR, live), [[0.5, 0.0]], atol=1e-12)
    m.grid[0] = 0.0
    m.grid[0, 8, 8] = 30.0
    m.refresh(0)
    # saturated: weight 15 > 3, so the length is the gain, 2, pointing away (-y here)
    np.testing.assert_allclose(m.advance(at((0.25, -0.75)), FAR, live), [[0.0, -2.0]], atol=1e-12)


def test_cells_beyond_the_radius_and_the_robots_own_centre_do_not_push() -> None:
    m = memory()
    live = np.ones(1, dtype=np.bool_)
    m.advance(at((0.0, 0.0)), FAR, live)
    m.grid[0] = 0.0
    m.grid[0, 8, 8] = 5.0  # centre (0.25, 0.25)
    m.refresh(0)
    np.testing.assert_array_equal(m.advance(at((2.25, 0.25)), FAR, live), [[0.0, 0.0]])  # d = 2
    m.grid[0] = 0.0
    m.grid[0, 8, 8] = 5.0
    m.refresh(0)
    np.testing.assert_array_equal(m.advance(at((0.25, 0.25)), FAR, live), [[0.0, 0.0]])  # d = 0


def test_two_symmetric_cells_cancel_and_time_outside_the_extent_is_not_kept() -> None:
    m = memory()
    live = np.ones(1, dtype=np.bool_)
    m.advance(at((0.0, 0.0)), FAR, live)
    m.grid[0] = 0.0
    m.grid[0, 7, 8] = m.grid[0, 9, 8] = 2.0  # centres (-0.25, 0.25) and (0.75, 0.25)
    m.refresh(0)
    np.testing.assert_allclose(m.advance(at((0.25, 0.25)), FAR, live), [[0.0, 0.0]], atol=1e-12)
    before = m.grid.sum()
    m.advance(at((50.0, 50.0)), FAR, live)
    assert m.grid.sum() == before


def test_the_push_fades_near_the_goal() -> None:
    m = PastMemory(CFG.model_copy(update={"goal_fade": 2.0}), 1, dt=0.1)
    live = np.ones(1, dtype=np.bool_)
    m.advance(at((0.0, 0.0)), FAR, live)
    m.grid[0] = 0.0
    m.grid[0, 8, 8] = 30.0  # saturated: length 2 away from (0.25, 0.25)
    m.refresh(0)
    robot = at((0.25, -0.75))
    np.testing.assert_allclose(m.advance(robot, FAR, live), [[0.0, -2.0]], atol=1e-12)
    m.grid[0, 8, 8] = 30.0
    m.refresh(0)
    # the goal 0.5 m from the robot: 0.5 / 2 of the push
    np.testing.assert_allclose(m.advance(robot, at((0.25, -1.25)), live), [[0.0, -0.5]], atol=1e-12)
    m.grid[0, 8, 8] = 30.0
    m.refresh(0)
    np.testing.assert_array_equal(m.advance(robot, robot, live), [[0.0, 0.0]])  # at the goal


def test_each_robot_of_a_batch_has_its_own_memory_and_reset_clears_one() -> None:
    rng = np.random.default_rng(4)
    path = np.cumsum(rng.normal(0.0, 0.2, (200, 3, 2)), axis=0)
    live = np.ones(3, dtype=np.bool_)
    batch = memory(3)
    alone = [memory() for _ in range(3)]
    one = np.ones(1, dtype=np.bool_)
    for k in range(200):
        out = batch.advance(path[k], np.repeat(FAR, 3, axis=0), live).copy()
        for i in range(3):
            np.testing.assert_array_equal(out[i], alone[i].advance(path[k, i : i + 1], FAR, one)[0])
    batch.reset(1)
    live[0] = live[2] = False
    batch.advance(path[0], np.repeat(FAR, 3, axis=0), live)
    assert batch.grid[1].sum() == pytest.approx(0.1)
    np.testing.assert_array_equal(batch.grid[0], alone[0].grid[0])


def test_scanning_only_the_visited_columns_gives_the_full_scans_bits() -> None:
    # A wandering path that crosses itself: the kernel scans each row only between its
    # lowest and highest visited column; with every row's span forced to the whole row
    # it scans every cell. The cells it skips hold no time, so the sums are the same bits.
    rng = np.random.default_rng(11)
    path = np.cumsum(rng.normal(0.0, 0.15, (1500, 4, 2)), axis=0)
    live = np.ones(4, dtype=np.bool_)
    spans, full = memory(4), memory(4)
    goal = np.repeat(FAR, 4, axis=0)
    for k in range(len(path)):
        out = spans.advance(path[k], goal, live).copy()
        if k:
            full._span[..., 0], full._span[..., 1] = 0, full.grid.shape[1] - 1
        np.testing.assert_array_equal(out, full.advance(path[k], goal, live))
    np.testing.assert_array_equal(spans.grid, full.grid)
    assert np.abs(out).max() > 0.1  # the memory did push


def test_the_navigator_adds_the_push_and_forgets_it_at_a_new_trial() -> None:
    cfg = NavigatorConfig(avoid_past=CFG)
    nav = Navigator(cfg, v_max=1.0, rng=np.random.default_rng(0), dt=1.0)
    bearings = np.linspace(0.0, 2 * math.pi, 4, endpoint=False)
    params = SchemaParams(0.0, 0.0, 0.0, 1.0)  # only the memory moves the robot

    def step(x: float, y: float) -> np.ndarray:
        percept = Percept(0.0, np.array([x, y, 0.0]), np.full(4, 8.0), bearings, 8.0, 0)
        out = nav.step(percept, np.zeros(2), params)
        np.testing.assert_array_equal(out.past, out.velocity)  # v_max 1, below the clip
        return out.velocity

    np.testing.assert_array_equal(step(0.0, 0.0), [0.0, 0.0])  # one second at cell (8, 8)
    # 1 s at (0.25, 0.25), seen from (1.25, 0.25): 2 × 0.5 / 3 along +x
    np.testing.assert_allclose(step(1.25, 0.25), [1.0 / 3.0, 0.0], atol=1e-12)
    nav.reset(np.random.default_rng(0))
    np.testing.assert_array_equal(step(1.25, 0.25), [0.0, 0.0])


def test_gain_zero_is_the_papers_navigator_and_keeps_no_memory() -> None:
    off = NavigatorConfig(avoid_past={"gain": 0.0})
    nav = Navigator(off, 0.5, np.random.default_rng(1), dt=0.1)
    assert nav._past is None
    paper = load_config("paper")
    assert paper.navigator.avoid_past.gain == 0.0
    assert SinsConfig().navigator.avoid_past.gain > 0.0


def test_the_configuration_and_the_memory_are_bounded() -> None:
    with pytest.raises(ValidationError, match="memory cells"):
        AvoidPastConfig(cell=0.05, extent=1000.0)
    with pytest.raises(ValidationError, match="at least one cell"):
        AvoidPastConfig(cell=2.0, radius=1.0)
    with pytest.raises(ValidationError):
        AvoidPastConfig(gain=float("nan"))
    side = AvoidPastConfig().side
    too_many = MAX_PAST_BYTES // (side * side * 4) + 1
    with pytest.raises(ValueError, match="MiB"):
        PastMemory(AvoidPastConfig(), too_many, 0.1)
    # the largest memory a configuration allows fits for the most robots a fleet takes
    largest = AvoidPastConfig(cell=0.5, extent=90.0)
    assert largest.side**2 == MAX_PAST_CELLS
    assert PastMemory.nbytes(largest, MAX_FLEET) <= MAX_PAST_BYTES
    with pytest.raises(ValidationError, match="memory cells"):
        AvoidPastConfig(cell=0.5, extent=90.5)


def test_a_wrong_avoid_past_key_is_one_line_and_exit_2(tmp_path: Path) -> None:
    config = tmp_path / "c.yaml"
    config.write_text("navigator:\n  avoid_past:\n    gian: 1.0\n")
    out = tmp_path / "out"
    world = str(ROOT / "worlds" / "box-canyon.yaml")
    result = CliRunner().invoke(app, ["run", world, "--config", str(config), "--out", str(out)])
    assert result.exit_code == 2
    assert "gian" in result.stderr and "gain" in result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists()


@pytest.mark.parametrize(("gain", "reached"), [(0.0, False), (2.0, True)])
def test_the_memory_leads_fixed_gains_out_of_the_box_canyon(
    tmp_path: Path, gain: float, reached: bool
) -> None:
    """The clutter-tuned fixed gains (benchmarks/learning.md) stay in the project's box
    canyon for the whole trial with the paper's navigator, and leave it with the memory."""
    config = tmp_path / "c.yaml"
    config.write_text(
        "learner: fixed\n"
        "params: {obstacle_gain: 0.3, goal_gain: 1.5, noise_gain: 0.5, noise_persistence: 10}\n"
        f"navigator: {{avoid_past: {{gain: {gain}}}}}\n"
    )
    world = str(ROOT / "worlds" / "box-canyon.yaml")
    out = tmp_path / "out"
    args = ["run", world, "--learner", "fixed", "--config", str(config), "--out", str(out)]
    result = CliRunner().invoke(app, [*args, "--seed", "3"])
    assert result.exit_code == 0, result.stderr
    rows = (out / "trials.csv").read_text().splitlines()
    header, row = rows[0].split(","), rows[1].split(",")
    assert row[header.index("reached")].strip() == str(reached)
