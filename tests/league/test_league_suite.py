"""Suite files (issue 28): every mistake is one line naming the file and the key, before
any world is generated or anything written."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
from league_helpers import TINY_SUITE, write_suite

from sins.errors import InputError
from sins.league import load_suite


def _with(change: dict[str, Any]) -> dict[str, Any]:
    data = copy.deepcopy(TINY_SUITE)
    for path, value in change.items():
        *head, last = path.split(".")
        node: Any = data
        for key in head:
            node = node[int(key)] if key.isdigit() else node[key]
        node[int(last) if last.isdigit() else last] = value
    return data


def test_a_suite_loads_with_its_worlds_and_the_quick_section(tmp_path: Path) -> None:
    path = write_suite(tmp_path, TINY_SUITE)
    suite = load_suite(path)
    assert [f.name for f in suite.families] == ["small", "file"]
    small = suite.families[0]
    assert [w.name for w in small.judging] == ["small-s21", "small-s22"]
    assert [w.name for w in small.development] == ["small-s1"]
    assert [a.kind for a in suite.arms] == ["sins", "momentum", "fixed"]
    assert suite.n_trials == 3 * 3 * 2 * 4
    quick = load_suite(path, quick=True)
    assert (quick.trials, quick.learners, len(quick.families)) == (2, 1, 1)
    assert len(quick.families[0].judging) == 1 and quick.early == quick.late == 1


@pytest.mark.parametrize("named", [True, False])
def test_an_arms_preset_keeps_its_learner_settings(tmp_path: Path, named: bool) -> None:
    """``{learner: sins, config: {preset: paper}}`` is the paper's learner, not SINS'
    defaults on the paper's navigator (the arm's named learner once replaced the
    preset's settings); a learner of another kind takes its own defaults."""
    from sins.config import SinsConfig, load_config

    arm: dict[str, Any] = {"label": "paper", "config": {"preset": "paper"}}
    if named:
        arm["learner"] = "sins"
    other = {"label": "LM", "learner": "momentum", "config": {"preset": "paper"}}
    suite = load_suite(write_suite(tmp_path, {**TINY_SUITE, "arms": [
        TINY_SUITE["arms"][0], arm, other]}))
    family = suite.families[0]
    paper = SinsConfig.model_validate(suite.config(family, suite.arms[1]))
    assert paper.learner == load_config("paper").learner
    assert paper.navigator.avoid_past.gain == 0.0
    lm = SinsConfig.model_validate(suite.config(family, suite.arms[2]))
    assert lm.learner.kind == "momentum" and lm.navigator.avoid_past.gain == 0.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"families.0.generate": {"kind": "forest"}},
         "families[0].generate.kind: unknown generator 'forest' "
         "(the generators: clutter, traps, mixed)"),
        ({"families.0.generate": {"kind": "clutter", "clutter": 0.1, "widht": 10}},
         "widht"),
        ({"arms.1.learner": "momentom"}, "unknown learner 'momentom' (did you mean 'momentum'?)"),
        ({"arms.1.learner": {"kind": "momentum", "max_cases": 10}},
         "learner.max_cases: a setting of sins, not of momentum"),
        ({"families.0.development": [1, 21]},
         "judging seeds overlap development seeds (21)"),
        ({"families.1.worlds": ["missing.yaml"]}, "missing.yaml"),
        ({"reference": "SONS"}, "reference: 'SONS' is not an arm"),
        ({"arms.2.label": "LM"}, "arm 'LM' is named twice"),
        ({"version": 2}, "suite version 2 is newer than this sins supports (1)"),
        ({"quick": {"families": ["nope"]}}, "quick.families: 'nope' is not in the suite"),
        ({"early": 3, "late": 3}, "early + late (3 + 3) trials exceed the 4 trials"),
        ({"families.0.judging": []}, "judging: give the seeds"),
        ({"arms.0.label": "a/b"}, "label"),
    ],
)
def test_a_bad_suite_is_one_line(tmp_path: Path, change: dict[str, Any], message: str) -> None:
    path = write_suite(tmp_path, _with(change))
    with pytest.raises(InputError) as err:
        load_suite(path)
    line = str(err.value)
    assert message in line, line
    assert "\n" not in line and line.startswith(str(path))
