"""The learner of docs/api.md (examples/clutter_learner.py): one module, one registration,
and every part of sins drives it — the trial loop alone and batched, the API, sweeps and
``sins run --learner`` — with the same numbers alone and in lockstep."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from sins.agent.trials import iter_trials
from sins.config import SinsConfig
from sins.engine import LearnerJob, run_lockstep
from sins.errors import InputError
from sins.learners import LearnerEntry, entries, entry, make_learner, register, unregister
from sins.sim.world import World

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def example() -> Iterator[ModuleType]:
    """The example's module, loaded (so registered) for one test, then forgotten."""
    spec = importlib.util.spec_from_file_location(
        "clutter_learner", ROOT / "examples" / "clutter_learner.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["clutter_learner"] = module
    spec.loader.exec_module(module)
    yield module
    unregister("clutter")
    del sys.modules["clutter_learner"]


def test_the_example_is_about_thirty_lines() -> None:
    text = (ROOT / "examples" / "clutter_learner.py").read_text(encoding="utf-8")
    body = text[text.index("class ClutterSettings") : text.index("register(LearnerEntry")]
    code = [line for line in body.splitlines() if line.strip()]
    assert len(code) <= 32


def test_one_registration_makes_it_a_learner_like_any_other(
    example: ModuleType, tiny_world: World
) -> None:
    assert entry("clutter").label == "clutter gain"
    config = SinsConfig(learner={"kind": "clutter", "interval": 0.5})
    learner = make_learner(config)
    assert learner.kind == "clutter" and learner.intervals.seconds == 0.5
    alone = list(iter_trials(tiny_world, config, make_learner(config), trials=2, seed=3))
    batched = run_lockstep([LearnerJob(tiny_world, config, make_learner(config), 2, 3)])[0]
    for a, b in zip(alone, batched, strict=True):
        assert a.result.time == b.result.time
        assert np.array_equal(a.result.path, b.result.path)
    row = alone[0].trial_row(config, tiny_world, learner.kind)
    assert row.mode == "clutter" and row.max_cases == ""


def test_its_gains_follow_the_clutter(example: ModuleType, tiny_world: World) -> None:
    config = SinsConfig(learner="clutter")
    learner = make_learner(config)
    seen: list[float] = []
    from sins.agent.trials import run_one_trial

    def observe(percept, params, out) -> None:  # type: ignore[no-untyped-def]
        seen.append(params.obstacle_gain)

    run_one_trial(tiny_world, config, learner, np.random.default_rng(1), observer=observe)
    low, high = config.ranges.obstacle_gain
    assert seen[0] == config.params.obstacle_gain  # before the first interval ends
    assert all(low <= g <= high for g in seen[1:]) and len(set(seen)) > 2


def test_its_settings_are_validated_like_any_learners(example: ModuleType) -> None:
    with pytest.raises(ValueError, match=r"learner.interval: Input should be greater than 0"):
        SinsConfig(learner={"kind": "clutter", "interval": 0})
    with pytest.raises(ValueError, match=r"learner.max_cases: a setting of sins, not of clutter"):
        SinsConfig(learner={"kind": "clutter", "max_cases": 3})


def test_a_name_is_registered_once(example: ModuleType) -> None:
    from sins.learners.fixed import FixedSettings

    held = entries()["clutter"]
    register(held)  # the same entry again: nothing happens
    with pytest.raises(ValueError, match="registered already"):
        register(LearnerEntry("clutter", held.settings_model, "elsewhere:Other", "other"))
    with pytest.raises(ValueError, match="defaults to 'fixed'"):
        register(LearnerEntry("fixed2", FixedSettings, "x:Y", "y"))
    with pytest.raises(InputError, match=r"unknown learner 'clutte' \(did you mean 'clutter'\?\)"):
        entry("clutte")
    with pytest.raises(ValueError, match="ships with sins"):
        unregister("fixed")


def test_a_learner_of_another_package_comes_in_by_its_entry_point(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """The registry loads the ``sins.learners`` entry points; a broken one is logged and
    left out."""
    import importlib.metadata

    import sins.config.registry as registry
    from sins.learners.fixed import FixedSettings

    class Point:
        def __init__(self, name: str, value: object) -> None:
            self.name, self.value, self._value = name, f"pkg:{name}", value

        def load(self) -> object:
            if isinstance(self._value, Exception):
                raise self._value
            return self._value

    from typing import Literal

    from pydantic import create_model

    plugged = create_model("Plugged", __base__=FixedSettings, kind=(Literal["plugged"], "plugged"))
    points = [Point("plugged", LearnerEntry("plugged", plugged, "x:Y", "plugged")),
              Point("broken", ImportError("no module named pkg")),
              Point("wrong", 42)]
    monkeypatch.setattr(importlib.metadata, "entry_points", lambda group: points)
    try:
        registry._register_plugins()
        assert "plugged" in entries()
        assert "broken" not in entries() and "wrong" not in entries()
        assert "learner plugin 'broken' left out" in caplog.text
        assert "not a LearnerEntry" in caplog.text
    finally:
        unregister("plugged")
