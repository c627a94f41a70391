"""The trap benchmark's machinery (``benchmarks/traps.py``): its sets, arms and measures."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks import traps
from sins.config import SinsConfig, resolve_preset


def test_development_and_judging_worlds_are_disjoint() -> None:
    assert not set(traps.TRAP_SETS["dev"]) & set(traps.TRAP_SETS["judge"])


def test_every_arm_is_a_valid_configuration() -> None:
    names = [a.name for a in traps.ARMS]
    assert len(set(names)) == len(names)
    for arm in traps.ARMS:
        base = traps.with_params(arm.config, traps.TUNED_CLUTTER) if arm.dev_tuned else arm.config
        SinsConfig.model_validate(resolve_preset(base, arm.name))


def test_the_three_schema_arms_turn_avoid_past_off_and_the_others_keep_it() -> None:
    for arm in traps.ARMS:
        cfg = SinsConfig.model_validate(resolve_preset(arm.config, arm.name))
        off = arm.name.endswith("-3") or arm.name == "paper"
        assert (cfg.navigator.avoid_past.gain == 0.0) == off, arm.name


def row(gains: tuple[float, ...], reached: bool, time: float) -> dict[str, str]:
    out = {n: str(v) for n, v in zip(traps.PARAM_NAMES, gains, strict=True)}
    return {**out, "reached": str(reached), "time": str(time)}


def test_the_grid_point_with_most_successes_wins_then_the_faster() -> None:
    a, b, c = (0.3, 1.0, 1.0, 100.0), (1.0, 1.0, 1.0, 100.0), (0.3, 2.0, 0.5, 10.0)
    rows = [
        row(a, True, 200.0),
        row(a, False, 300.0),
        row(b, True, 150.0),
        row(b, False, 300.0),  # same rate as a, lower median
        row(c, False, 300.0),
        row(c, False, 300.0),
    ]
    assert traps.best_grid_point(rows) == (b, 0.5, 225.0)


def test_windows_of_trials() -> None:
    a = np.arange(2 * 1 * 10).reshape(2, 1, 10)
    assert traps._window(a, (6, 10))[0, 0].tolist() == [5, 6, 7, 8, 9]
    assert traps._window(a[:, :, :3], (6, 10))[0, 0].tolist() == [2]  # a short run


def test_the_bootstrap_resamples_worlds_and_is_reproducible() -> None:
    values = np.array([[[1.0]], [[0.0]], [[1.0]], [[1.0]]])
    est, lo, hi = traps.bootstrap(values, lambda v: float(np.mean(v)), reps=500)
    assert est == pytest.approx(0.75) and 0.0 <= lo <= est <= hi <= 1.0
    assert traps.bootstrap(values, lambda v: float(np.mean(v)), reps=500) == (est, lo, hi)


def test_the_report_renders_the_tables_and_the_criteria() -> None:
    rng = np.random.default_rng(0)

    def fake(rate: float) -> traps.Outcome:
        reached = rng.random((3, 2, 10)) < rate
        return traps.Outcome(reached, np.where(reached, 120.0, 300.0))

    arms = traps.ARMS
    results = {
        "judge": {a.name: fake(0.3) for a in arms},
        "clutter": {a.name: fake(1.0) for a in arms},
    }
    names = {"judge": ["traps-s501.yaml"], "dev": ["traps-s401.yaml"], "clutter": ["c.yaml"]}
    text = traps.render(
        arms,
        results,
        names,
        {"fixed, tuned": (traps.TUNED_CLUTTER, 0.5, 200.0)},
        learners=2,
        trials=10,
        grid_trials=1,
        minutes=1.5,
        workers=2,
        png="traps.png",
    )
    for arm in arms:
        assert text.count(f"| {arm.label} |") == 2
    assert "| late median time ≤ 0.6 × early |" in text
    assert "fixed, tuned: **obstacle_gain 0.3, goal_gain 2, noise_gain 0.5" in text
    assert "| 15 % clutter: late median ≤ 100 s | 120.0 s | no |" in text  # 120 > 100


def test_the_figure_draws_success_and_median_time_for_every_arm(tmp_path) -> None:
    import matplotlib.image

    rng = np.random.default_rng(1)

    def fake() -> traps.Outcome:
        reached = rng.random((3, 2, 10)) < 0.8
        return traps.Outcome(reached, np.where(reached, rng.uniform(60, 150, reached.shape), 300))

    arms = traps.ARMS
    panels = [(where, {a.name: fake() for a in arms}) for where in ("judge", "clutter")]
    path = tmp_path / "traps.png"
    traps.figure(arms, panels, path)
    image = matplotlib.image.imread(path)
    assert image.shape[0] > 800 and image.shape[1] > 1200  # two rows, two columns
    assert not path.with_suffix(".tmp.png").exists()
