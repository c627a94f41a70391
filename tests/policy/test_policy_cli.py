"""``sins policy train|show`` and ``sins run --policy``: the file made, shown and deployed
from the command line; bad input one line, exit 2, nothing written."""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from sins.cli import app
from sins.policy.file import POLICY_VERSION, load_policy

pytest.importorskip("gymnasium")
runner = CliRunner()
TINY = ["--generations", "1", "--population", "2", "--episodes", "1", "--time-limit", "30"]


def _train(world: Path, out: Path, *args: str) -> Any:
    return runner.invoke(app, ["policy", "train", str(world), "-o", str(out), *TINY, *args])


def test_train_show_and_run_a_policy(tiny_world_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "p.npz"
    trained = _train(tiny_world_file, out, "--seed", "3")
    assert trained.exit_code == 0, trained.output
    assert f"wrote {out}" in trained.stdout and "--learner policy --policy" in trained.stdout
    assert load_policy(out).training["seed"] == 3
    shown = runner.invoke(app, ["policy", "show", str(out)])
    assert shown.exit_code == 0, shown.output
    assert "a situation-dependent policy" in shown.stdout and "Obstacle-Density" in shown.stdout
    run_out = tmp_path / "run"
    ran = runner.invoke(app, ["run", str(tiny_world_file), "--learner", "policy", "--policy",
                              str(out), "--time-limit", "30", "--out", str(run_out)])
    assert ran.exit_code == 0, ran.output
    with (run_out / "trials.csv").open(encoding="utf-8") as fh:
        assert [row["mode"] for row in csv.DictReader(fh)] == ["policy"]
    assert f"policy: {out}" in (run_out / "config.yaml").read_text(encoding="utf-8")


def test_fixed_gains_are_run_by_the_tuned_learner(tiny_world_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "tuned.npz"
    assert _train(tiny_world_file, out, "--kind", "fixed").exit_code == 0
    wrong = runner.invoke(app, ["run", str(tiny_world_file), "--learner", "policy", "--policy",
                                str(out), "--out", str(tmp_path / "run")])
    assert wrong.exit_code == 2
    assert "holds fixed gains, not a situation-dependent policy" in wrong.stderr
    assert not (tmp_path / "run").exists()
    right = runner.invoke(app, ["run", str(tiny_world_file), "--learner", "tuned", "--policy",
                                str(out), "--time-limit", "5", "--out", str(tmp_path / "run")])
    assert right.exit_code == 0, right.output


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--generations", "0"], "--generations must be an integer in [1, 10000], got 0"),
        (["--population", "1"], "--population must be an integer in [2, 1024], got 1"),
        (["--episodes", "5000"], "--episodes must be an integer in [1, 1024], got 5000"),
        (["--sigma", "nan"], "--sigma must be a finite number in (0, 10], got nan"),
        (["--kind", "tree"], "--kind: unknown policy kind 'tree' (the kinds: linear, fixed)"),
        (["--time-limit", "-1"], "--time-limit must be a finite number in (0, 86400] s"),
        (["--seed", "-1"], "--seed must be an integer"),
    ],
)
def test_a_bad_training_request_is_one_line_and_writes_nothing(
    tiny_world_file: Path, tmp_path: Path, args: list[str], message: str
) -> None:
    out = tmp_path / "p.npz"
    result = runner.invoke(app, ["policy", "train", str(tiny_world_file), "-o", str(out), *args])
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert result.stderr.strip().splitlines()[-1].startswith("error:")
    assert not out.exists()


def test_bad_files_are_one_line(tiny_world_file: Path, tmp_path: Path) -> None:
    missing = runner.invoke(app, ["policy", "train", str(tmp_path / "none.yaml"), "-o",
                                  str(tmp_path / "p.npz")])
    assert missing.exit_code == 2 and "no such" in missing.stderr
    suffix = _train(tiny_world_file, tmp_path / "p.pol")
    assert suffix.exit_code == 2 and "a policy file must end in .npz" in suffix.stderr


def test_a_policy_file_of_another_shape_or_version(
    policy_file: Callable[..., Path], tiny_world_file: Path, tmp_path: Path
) -> None:
    path = policy_file()
    with np.load(path, allow_pickle=False) as held:
        arrays = {name: held[name] for name in held.files}
    for name, value, message in (
        ("version", np.array(POLICY_VERSION + 1), "policy file version 2 is newer than this"),
        ("weights", np.zeros((4, 5)), "'weights' has shape (4, 5), expected (4, 4)"),
    ):
        bad = tmp_path / f"bad-{name}.npz"
        np.savez(bad, **{**arrays, name: value})
        for command in (["policy", "show", str(bad)],
                        ["run", str(tiny_world_file), "--learner", "policy", "--policy",
                         str(bad), "--out", str(tmp_path / "run")]):
            result = runner.invoke(app, command)
            assert result.exit_code == 2, result.output
            assert message in result.stderr
            assert len(result.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "run").exists()


def test_policy_is_for_the_offline_learners(policy_file: Callable[..., Path],
                                            tiny_world_file: Path, tmp_path: Path) -> None:
    result = runner.invoke(app, ["run", str(tiny_world_file), "--learner", "momentum",
                                 "--policy", str(policy_file()), "--out", str(tmp_path / "r")])
    assert result.exit_code == 2
    assert ("--policy is the file of the policy and tuned learners, not of momentum (choose one "
            "with --learner)") in result.stderr
