"""Learning Momentum's rules, hand-worked: situation → the exact gain change, limits
clamp, the two strategies differ where they should."""

from __future__ import annotations

import numpy as np
import pytest

from sins.config import SinsConfig, load_config
from sins.errors import InputError
from sins.learners import with_learner
from sins.momentum.learner import MomentumLearner
from sins.momentum.rules import (
    BALLOONING,
    SQUEEZING,
    STEADY,
    STRATEGIES,
    adjust,
    delta_table,
    step,
)
from sins.momentum.settings import MomentumSettings
from sins.momentum.situation import Situation, identify

CFG = MomentumSettings()  # movement 0.1, progress 0.1, obstacles > 0


@pytest.mark.parametrize(
    ("movement", "progress", "obstacles", "expected"),
    [
        (0.05, 0.0, 0.0, Situation.NO_MOVEMENT),
        (0.05, 0.5, 0.5, Situation.NO_MOVEMENT),  # no movement is tested first
        (0.10, 0.0, 0.0, Situation.OPEN),  # at the threshold it moved
        (0.8, 0.3, 0.5, Situation.PROGRESS),
        (0.8, 0.1, 0.0, Situation.OPEN),  # progress must exceed the threshold
        (0.8, -0.6, 0.05, Situation.BLOCKED),
        (0.8, 0.0, 0.0, Situation.OPEN),
    ],
)
def test_situations(
    movement: float, progress: float, obstacles: float, expected: Situation
) -> None:
    assert identify(movement, progress, obstacles, CFG) is expected


def test_thresholds_come_from_the_config() -> None:
    strict = MomentumSettings(
        movement_threshold=0.5, progress_threshold=0.4, obstacle_threshold=0.2
    )
    assert identify(0.3, 0.0, 0.0, strict) is Situation.NO_MOVEMENT
    assert identify(0.6, 0.3, 0.0, strict) is Situation.OPEN
    assert identify(0.6, 0.3, 0.1, strict) is Situation.OPEN  # 10 % of echoes: not "near"
    assert identify(0.6, 0.3, 0.3, strict) is Situation.BLOCKED


def test_a_degenerate_row_moves_each_gain_by_exactly_its_delta() -> None:
    row = np.array([[0.1, 0.1], [-0.2, -0.2], [0.3, 0.3], [0.0, 0.0]])
    out = adjust(np.full(4, 0.5), row, np.random.default_rng(0))
    assert out == pytest.approx([0.6, 0.3, 0.8, 0.5])


def test_changes_are_clamped_to_the_limits() -> None:
    row = np.array([[0.1, 0.1], [-0.2, -0.2], [0.3, 0.3], [-0.5, -0.5]])
    out = adjust(np.array([0.95, 0.1, 0.9, 0.2]), row, np.random.default_rng(0))
    assert out == pytest.approx([1.0, 0.0, 1.0, 0.0])


def test_draws_stay_inside_the_row_and_use_the_stream() -> None:
    row = BALLOONING[Situation.NO_MOVEMENT]
    start = np.full(4, 0.5)
    outs = np.array([adjust(start, row, np.random.default_rng(s)) - start for s in range(200)])
    assert np.all(outs >= row[:, 0] - 1e-12) and np.all(outs <= row[:, 1] + 1e-12)
    a = adjust(start, row, np.random.default_rng(3))
    assert np.array_equal(a, adjust(start, row, np.random.default_rng(3)))


def test_the_pattern_of_the_tables() -> None:
    obstacle, goal, noise = 0, 1, 2
    # Stuck: shake loose (noise up); progress: push on (goal up, noise down).
    assert BALLOONING[Situation.NO_MOVEMENT][noise, 0] > 0
    assert BALLOONING[Situation.PROGRESS][goal, 0] > 0
    assert BALLOONING[Situation.PROGRESS][noise, 1] <= 0
    # The strategies differ only where there is no progress among obstacles ...
    for s in (Situation.NO_MOVEMENT, Situation.PROGRESS, Situation.OPEN):
        assert np.array_equal(BALLOONING[s], SQUEEZING[s])
    # ... where ballooning raises the obstacle gain and squeezing lowers it.
    assert BALLOONING[Situation.BLOCKED][obstacle, 0] > 0
    assert SQUEEZING[Situation.BLOCKED][obstacle, 1] < 0


def test_steady_is_ballooning_but_progress_leaves_the_obstacle_gain_and_persistence() -> None:
    obstacle, goal, noise, persistence = 0, 1, 2, 3
    for s in (Situation.NO_MOVEMENT, Situation.BLOCKED, Situation.OPEN):
        assert np.array_equal(STEADY[s], BALLOONING[s])
    progress = STEADY[Situation.PROGRESS]
    assert np.array_equal(progress[[goal, noise]], BALLOONING[Situation.PROGRESS][[goal, noise]])
    assert np.all(progress[[obstacle, persistence]] == 0.0)
    assert np.all(BALLOONING[Situation.PROGRESS][[obstacle, persistence], 0] < 0)


def test_a_step_places_each_uniform_in_its_gains_interval() -> None:
    row = BALLOONING[Situation.PROGRESS]
    np.testing.assert_array_equal(step(row, np.zeros(4)), row[:, 0])
    np.testing.assert_allclose(step(row, np.full(4, 0.5)), row.mean(axis=1), rtol=0, atol=1e-15)
    u = np.random.default_rng(1).random(4)
    np.testing.assert_allclose(step(row, u), row[:, 0] + u * (row[:, 1] - row[:, 0]))


def test_the_config_chooses_the_strategy() -> None:
    assert set(STRATEGIES) == {"ballooning", "squeezing", "steady"}
    blocked = Situation.BLOCKED
    squeezing = delta_table("squeezing")
    assert np.array_equal(squeezing[blocked], SQUEEZING[blocked])
    assert np.array_equal(delta_table("ballooning")[blocked], BALLOONING[blocked])
    squeezing[blocked] = BALLOONING[blocked]  # a copy: the caller's own
    assert np.array_equal(delta_table("squeezing")[blocked], SQUEEZING[blocked])
    config = SinsConfig.model_validate({"learner": {"kind": "momentum", "strategy": "squeezing"}})
    table = MomentumLearner(config).table
    assert all(np.array_equal(table[s], SQUEEZING[s]) for s in Situation)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"learner": {"kind": "lm"}}, "learner.kind"),
        ({"learner": {"kind": "momentum", "strategy": "inflate"}}, "learner.strategy"),
        ({"learner": {"kind": "momentum", "movement_threshold": 2}}, "learner.movement_threshold"),
        (
            {"learner": {"kind": "momentum", "control_interval": float("nan")}},
            "learner.control_interval",
        ),
    ],
)
def test_bad_momentum_config_is_one_line(tmp_path, data, message) -> None:  # type: ignore[no-untyped-def]
    import yaml

    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError) as err:
        load_config(path)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_the_default_config_tunes_with_sins() -> None:
    assert SinsConfig().learner.kind == "sins"
    momentum = with_learner(SinsConfig(), "momentum").learner
    assert isinstance(momentum, MomentumSettings) and momentum.strategy == "ballooning"


def test_adjust_is_bit_for_bit_the_numpy_expression() -> None:
    """``adjust`` computes on floats what ``np.clip(unit + change, 0, 1)`` did."""
    rng = np.random.default_rng(5)
    for row in list(BALLOONING.values()) * 200:
        unit = rng.random(4) * 1.4 - 0.2
        seed = int(rng.integers(2**32))
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        want = np.clip(unit + a.uniform(row[:, 0], row[:, 1]), 0.0, 1.0)
        assert adjust(unit, row, b).tobytes() == want.tobytes()
