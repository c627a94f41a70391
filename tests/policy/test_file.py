"""The policy file (``sins.policy.file``): a round trip byte for byte, and a one-line
refusal of every file that is not a policy this sins can deploy."""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sins.cbr.library import CaseLibrary
from sins.config import SinsConfig
from sins.errors import InputError
from sins.policy.file import (
    POLICY_VERSION,
    check_ranges,
    load_policy,
    policy_bytes,
    save_policy,
)
from tests.policy.conftest import make_policy


def _rewrite(path: Path, **changes: Any) -> Path:
    """The policy at ``path`` written again with some members changed (``None``: left out)
    by ``np.savez`` (which pickles an object array)."""
    with np.load(path, allow_pickle=False) as held:
        arrays = {name: held[name] for name in held.files}
    for name, value in changes.items():
        if value is None:
            del arrays[name]
        else:
            arrays[name] = value
    out = path.with_name("changed.npz")
    np.savez(out, **arrays)
    return out


def test_save_load_save_is_byte_stable(tmp_path: Path) -> None:
    policy = make_policy()
    path = tmp_path / "p.npz"
    save_policy(policy, path)
    again = load_policy(path)
    assert policy_bytes(again) == path.read_bytes()
    assert again.kind == "linear" and again.learner == "policy"
    np.testing.assert_array_equal(again.weights, policy.weights)
    np.testing.assert_array_equal(again.bias, policy.bias)
    assert again.task == policy.task
    with np.load(path, allow_pickle=False) as plain:  # an ordinary .npz, no pickles
        assert str(plain["format"]) == "sins-policy" and int(plain["version"]) == 1


def test_fixed_gains_are_the_tuned_learners_file(policy_file: Callable[..., Path]) -> None:
    fixed = load_policy(policy_file("fixed"))
    assert fixed.kind == "fixed" and fixed.learner == "tuned"
    assert not fixed.weights.any()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"version": np.array(POLICY_VERSION + 1)}, "policy file version 2 is newer than this "
         "sins supports (1); upgrade sins"),
        ({"version": np.array(0)}, "invalid policy file version 0"),
        ({"format": np.array("sins-world")}, "not a sins policy file (format 'sins-world')"),
        ({"kind": np.array("tree")}, "unknown policy kind 'tree'"),
        ({"weights": np.zeros((4, 6))}, "'weights' has shape (4, 6), expected (4, 4) "
         "(gains × inputs)"),
        ({"bias": np.zeros(3)}, "'bias' has shape (3,), expected (4,) (one per gain)"),
        ({"bias": np.array([0.0, np.nan, 0.0, 0.0])}, "'bias' holds non-finite values"),
        ({"weights": np.full((4, 4), 1e9)}, "'weights' holds values beyond ±1000"),
        ({"ranges": np.array([[0, 1], [2, 1], [0, 1], [1, 20]], dtype=float)},
         "'ranges': range of goal_gain must have high > low"),
        ({"bias": None}, "policy file is missing the 'bias' array"),
        ({"extra": np.zeros(2)}, "not a policy file (unexpected member 'extra.npy')"),
        ({"weights": np.array([object()] * 16, dtype=object).reshape(4, 4)},
         "refused: the file holds pickled objects"),
        ({"task": np.array('{"representation": "high"}')}, "task: inputs None"),
        ({"task": np.array("{")}, "'task' is unreadable JSON"),
    ],
)
def test_a_bad_policy_file_is_refused_in_one_line(
    policy_file: Callable[..., Path], changes: dict[str, Any], message: str
) -> None:
    bad = _rewrite(policy_file(), **changes)
    with pytest.raises(InputError) as err:
        load_policy(bad)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_a_fixed_file_with_weights_is_refused(policy_file: Callable[..., Path]) -> None:
    bad = _rewrite(policy_file("fixed"), weights=np.ones((4, 4)))
    with pytest.raises(InputError, match="a policy of fixed gains with weights other than 0"):
        load_policy(bad)


def test_a_task_outside_the_limits_is_refused(policy_file: Callable[..., Path]) -> None:
    task = ('{"control_interval": -1.0, "inputs": ["obstacle_density", "absolute_motion", '
            '"relative_motion", "motion_towards_goal"], "obstacle_radius": 2.0, "params": '
            '["obstacle_gain", "goal_gain", "noise_gain", "noise_persistence"], '
            '"representation": "high"}')
    with pytest.raises(InputError, match=r"task: control_interval must be a finite number in "
                       r"\(0, 3600\]"):
        load_policy(_rewrite(policy_file(), task=np.array(task)))


def test_foreign_files_are_named(tmp_path: Path, policy_file: Callable[..., Path]) -> None:
    library = tmp_path / "lib.npz"
    CaseLibrary.empty(SinsConfig()).save(library)
    with pytest.raises(InputError, match="is a case library, not a policy file"):
        load_policy(library)
    text = tmp_path / "world.yaml"
    text.write_text("arena: {width: 8, height: 8}\n")
    with pytest.raises(InputError, match=r"not a policy file \(not an \.npz file\)"):
        load_policy(text)
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(policy_file().read_bytes()[:300])
    with pytest.raises(InputError, match="corrupt policy file"):
        load_policy(truncated)
    with pytest.raises(InputError, match="no such file"):
        load_policy(tmp_path / "missing.npz")
    with pytest.raises(InputError, match="is a directory"):
        load_policy(tmp_path)


def test_a_member_larger_than_a_policy_is_refused(policy_file: Callable[..., Path]) -> None:
    bad = _rewrite(policy_file(), training=np.array("x" * 40_000))
    with pytest.raises(InputError, match=r"'training' holds .* bytes, more than a policy file's"):
        load_policy(bad)
    assert zipfile.is_zipfile(bad)


def test_a_file_of_the_other_kind_names_its_learner(policy_file: Callable[..., Path]) -> None:
    with pytest.raises(InputError, match=r"holds fixed gains, not a situation-dependent policy "
                       r"\(linear\); the tuned learner deploys it"):
        load_policy(policy_file("fixed"), "linear")
    with pytest.raises(InputError, match="the policy learner deploys it"):
        load_policy(policy_file("linear"), "fixed")


def test_other_ranges_are_refused(policy_file: Callable[..., Path]) -> None:
    policy = load_policy(policy_file())
    config = SinsConfig(ranges={"goal_gain": (0.5, 3.0)})
    with pytest.raises(InputError, match=r"the policy was found with ranges .* but the config "
                       r"has ranges"):
        check_ranges(policy, config, "p.npz")
    check_ranges(policy, SinsConfig(), "p.npz")
