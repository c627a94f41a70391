"""Grid files: validation (one-line errors naming file, key and a suggestion), cells,
identity-based seeds."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from sins.errors import InputError
from sins.filekind import FileKind, sniff
from sins.sweep import identity_diff, load_grid
from sins.sweep.factors import column_name, leaf_paths


def _error(path: Path) -> str:
    with pytest.raises(InputError) as info:
        load_grid(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    return message


def test_cells_cross_worlds_and_factors(make_grid: Callable[..., Path]) -> None:
    grid = load_grid(
        make_grid(factors={"learner.max_cases": [5, 10], "learner.representation": ["high", "low"]})
    )
    assert len(grid.cells) == 4
    assert [c.config.learner.max_cases for c in grid.cells] == [5, 5, 10, 10]
    assert [c.config.learner.representation for c in grid.cells] == ["high", "low", "high", "low"]
    assert grid.n_learners == 12 and grid.n_trials == 36
    assert all(c.config.trial.time_limit == 40.0 for c in grid.cells)
    assert grid.extra_columns == ()
    assert grid.label_columns == ("world", "clutter", "max_cases", "representation")


def test_unknown_factor_suggests_the_field(make_grid: Callable[..., Path]) -> None:
    message = _error(make_grid(factors={"learner.max_case": [5, 10]}))
    assert "unknown config field 'learner.max_case'" in message
    assert "did you mean 'learner.max_cases'" in message


def test_section_is_not_a_factor(make_grid: Callable[..., Path]) -> None:
    message = _error(make_grid(factors={"learner": [1]}))
    assert "is a section" in message and "learner.max_cases" in message


def test_empty_factor_list(make_grid: Callable[..., Path]) -> None:
    message = _error(make_grid(factors={"learner.max_cases": []}))
    assert "factors.learner.max_cases: empty list" in message


def test_factor_must_be_a_list(make_grid: Callable[..., Path]) -> None:
    assert "expected a list of levels" in _error(make_grid(factors={"learner.max_cases": 10}))


def test_invalid_and_duplicate_levels(make_grid: Callable[..., Path]) -> None:
    message = _error(make_grid(factors={"learner.max_cases": [10, 0]}))
    assert "factors.learner.max_cases: level 0" in message
    assert "greater than or equal to 1" in message
    assert "listed twice" in _error(make_grid(factors={"learner.max_cases": [10, 10]}))
    message = _error(make_grid(factors={"learner.representation": ["high", "medium"]}))
    assert "level 'medium'" in message


def test_invalid_combination(make_grid: Callable[..., Path]) -> None:
    message = _error(
        make_grid(
            factors={
                "navigator.safety_margin": [0.1, 0.5],
                "navigator.sphere_of_influence": [0.3, 1.5],
            }
        )
    )
    assert "combination navigator.safety_margin=0.5, navigator.sphere_of_influence=0.3" in message


def test_missing_world_file(make_grid: Callable[..., Path]) -> None:
    message = _error(make_grid(worlds=["tiny10.yaml", "nowhere.yaml"]))
    assert "worlds[1]" in message and "nowhere.yaml: no such file" in message


@pytest.mark.parametrize("learners", [0, -1])
def test_learners_below_one(make_grid: Callable[..., Path], learners: int) -> None:
    message = _error(make_grid(learners=learners))
    assert "learners" in message and "greater than or equal to 1" in message


def test_unknown_top_level_and_base_keys(make_grid: Callable[..., Path]) -> None:
    assert "unknown key 'learner' (did you mean 'learners'?)" in _error(make_grid(learner=5))
    message = _error(make_grid(base={"learner": {"max_case": 3}}))
    assert "unknown key 'base.learner.max_case' (did you mean 'max_cases'?)" in message


def test_time_limit_given_twice(make_grid: Callable[..., Path]) -> None:
    assert "given twice" in _error(make_grid(base={"trial": {"time_limit": 9}}))


def test_generator_spec_worlds(make_grid: Callable[..., Path]) -> None:
    spec = {"kind": "clutter", "clutter": [0.1, 0.15], "seeds": [1, 2], "width": 12, "height": 12}
    grid = load_grid(make_grid(worlds=[spec], factors={}))
    assert [w.name for w in grid.worlds] == [
        "clutter10-s1",
        "clutter10-s2",
        "clutter15-s1",
        "clutter15-s2",
    ]
    assert len(grid.cells) == 4
    assert "worlds.0.clutter" in _error(make_grid(worlds=[{**spec, "clutter": []}]))
    assert "worlds.0.seed" in _error(make_grid(worlds=[{**spec, "seed": 3}]))
    assert "already used" in _error(make_grid(worlds=["tiny10.yaml", "tiny10.yaml"]))


def test_extra_factor_columns_are_dotted_paths(make_grid: Callable[..., Path]) -> None:
    grid = load_grid(
        make_grid(factors={"learner.temperature": [0.1, 0.5], "ranges.goal_gain": [[0.5, 2.0]]})
    )
    assert grid.extra_columns == ("learner.temperature", "ranges.goal_gain")
    assert grid.cell_labels(grid.cells[1])["ranges.goal_gain"] == "[0.5,2.0]"
    assert column_name("learner.max_case_size") == "max_case_size"
    assert "version" not in set(leaf_paths()) and "robot.sonar.count" in set(leaf_paths())


def test_seeds_follow_identity_not_position(make_grid: Callable[..., Path]) -> None:
    small = load_grid(make_grid("a.yaml", factors={"learner.max_cases": [5, 10]}))
    large = load_grid(make_grid("b.yaml", factors={"learner.max_cases": [3, 5, 10]}))
    seeds_small = {c.config.learner.max_cases: [c.seed(7, k) for k in range(3)]
                   for c in small.cells}
    seeds_large = {c.config.learner.max_cases: [c.seed(7, k) for k in range(3)]
                   for c in large.cells}
    assert seeds_small[5] == seeds_large[5] and seeds_small[10] == seeds_large[10]
    all_seeds = [s for seeds in seeds_large.values() for s in seeds]
    assert len(set(all_seeds)) == len(all_seeds)
    assert all(0 <= s < 2**63 for s in all_seeds)
    more = load_grid(make_grid("d.yaml", learners=5))
    assert [more.cells[0].seed(7, k) for k in range(3)] == seeds_small[5]
    other_root = load_grid(make_grid("c.yaml", seed=8))
    assert other_root.cells[0].seed(8, 0) != small.cells[0].seed(7, 0)


def test_identity_and_diff(make_grid: Callable[..., Path]) -> None:
    a = load_grid(make_grid("a.yaml"))
    assert load_grid(make_grid("a2.yaml")).sha256 == a.sha256
    b = load_grid(make_grid("b.yaml", learners=4, factors={"learner.max_cases": [5, 20]}))
    assert b.sha256 != a.sha256
    assert identity_diff(a.identity(), b.identity()) == ["factors.learner.max_cases", "learners"]
    c = load_grid(make_grid("c.yaml", time_limit=41))
    assert identity_diff(a.identity(), c.identity()) == ["base.trial.time_limit"]


def test_canonical_dump_reloads_to_the_same_identity(
    make_grid: Callable[..., Path], tmp_path: Path
) -> None:
    grid = load_grid(make_grid())
    folder = tmp_path / "copy"
    (folder / "worlds").mkdir(parents=True)
    for w in grid.worlds:
        (folder / "worlds" / f"{w.name}.yaml").write_text(w.text, encoding="utf-8")
    text = grid.canonical_yaml({w.name: f"worlds/{w.name}.yaml" for w in grid.worlds})
    (folder / "grid.yaml").write_text(text, encoding="utf-8")
    assert load_grid(folder / "grid.yaml").sha256 == grid.sha256


@pytest.mark.parametrize("name", sorted(p.name for p in (
    Path(__file__).resolve().parents[2] / "experiments").glob("*.yaml")
    if sniff(p) is FileKind.GRID))
def test_every_shipped_grid_loads(name: str) -> None:
    grid = load_grid(Path(__file__).resolve().parents[2] / "experiments" / name)
    assert grid.cells and grid.learners >= 1 and grid.trials >= 1


def test_the_learning_demo_is_one_cell_of_several_learners() -> None:
    """``make demo`` / the README's learning command: a curve over learners, not one."""
    grid = load_grid(Path(__file__).resolve().parents[2] / "experiments" / "learn.yaml")
    assert len(grid.cells) == 1 and grid.learners >= 8 and grid.trials == 30
