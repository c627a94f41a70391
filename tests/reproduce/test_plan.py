"""The plan's structure: every study of section 5, the same stages full and quick, and
grids the sweep accepts."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from sins.errors import InputError
from sins.paper import paper, table2
from sins.reproduce.plan import PlanSize, build_plan, config_base
from sins.sweep import load_grid

CONTEXT = {
    "robustness_config": {"max_cases": 43, "max_case_size": 11},
    "tuned_params": {"obstacle_gain": 0.3, "goal_gain": 2.0, "noise_gain": 0.5,
                     "noise_persistence": 10.0},
}


def test_every_study_of_section_5_is_in_the_plan() -> None:
    plan = build_plan(PlanSize.full())
    sections = " ".join(s.section for s in plan.stages)
    for section in ("5.2", "5.5", "5.7", "5.8", "5.9", "Fig. 2"):
        assert section in sections
    assert [s.name for s in plan.stages][:2] == ["study1", "robustness"]  # 5.5 needs study 1


def test_quick_is_the_same_plan_smaller() -> None:
    full, quick = build_plan(PlanSize.full()), build_plan(PlanSize.quick())
    assert [s.name for s in full.stages] == [s.name for s in quick.stages]
    assert [s.kind for s in full.stages] == [s.kind for s in quick.stages]
    assert quick.total_trials < full.total_trials / 4
    assert full.total_trials == sum(s.trials for s in full.stages)


@pytest.mark.parametrize("size", [PlanSize.full(), PlanSize.quick()], ids=["full", "quick"])
def test_every_sweep_stage_is_a_valid_grid_of_the_stated_size(size: PlanSize,
                                                              tmp_path: Path) -> None:
    plan = build_plan(size)
    for stage in plan.stages:
        if stage.kind != "sweep":
            continue
        assert stage.build is not None
        path = tmp_path / f"{stage.name}.yaml"
        path.write_text(yaml.safe_dump(stage.build(CONTEXT)))
        grid = load_grid(path)
        assert grid.n_learners * grid.trials == stage.trials, stage.name


def test_study1_is_the_papers_design() -> None:
    plan = build_plan(PlanSize.full())
    grid = plan.stage("study1").build(CONTEXT)  # type: ignore[misc]
    assert grid["factors"] == {"learner.max_cases": [10, 20, 40, 80],
                               "learner.max_case_size": [5, 10, 15, 20]}
    assert grid["learners"] == paper()["study1"]["learners"] and grid["trials"] == 30
    assert grid["base"] == {"preset": "paper"}


def test_the_robustness_stage_runs_what_study1_chose() -> None:
    plan = build_plan(PlanSize.full())
    grid = plan.stage("robustness").build(CONTEXT)  # type: ignore[misc]
    assert grid["base"]["learner"] == {"max_cases": 43, "max_case_size": 11}
    assert [w["clutter"] for w in grid["worlds"]] == [[0.15], [0.2]]


def test_fixed_navigators_are_the_fixed_learner() -> None:
    plan = build_plan(PlanSize.full())
    for name in ("tuning", "fixed_default", "fixed_tuned"):
        grid = plan.stage(name).build(CONTEXT)  # type: ignore[misc]
        assert grid["base"]["learner"] == {"kind": "fixed"}
    assert plan.stage("fixed_tuned").build(CONTEXT)["base"]["params"] == CONTEXT["tuned_params"]  # type: ignore[misc]


def test_configurations() -> None:
    assert config_base("paper") == {"preset": "paper"}
    assert config_base("default") == {}
    with pytest.raises(InputError):
        config_base("no-such-configuration")


def test_a_config_file_is_written_out_in_full(tmp_path: Path) -> None:
    path = tmp_path / "mine.yaml"
    path.write_text("version: 4\nlearner: {max_cases: 7}\n")
    base = config_base(str(path))
    assert base["learner"]["max_cases"] == 7 and "navigator" in base


def test_the_reference_file_holds_table2() -> None:
    t2 = table2()
    assert t2["experience"] == -11.92 and t2["max_cases:max_case_size"] == 0.74
    assert len(t2) == 10
    assert paper()["study2"]["best_time"] == 51.73
