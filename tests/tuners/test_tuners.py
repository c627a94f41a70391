"""The black-box tuners (issue 28): one setting of the four gains per trial, proposed by
Optuna's TPE or CMA-ES from the history of settings and times; the history is the
learner's file, so a saved tuner continues exactly as an uninterrupted one, and a file of
another tuner, shape or version is refused with one line."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

import sins
from sins.agent.contract import PersistentLearner, ScoredLearner, end_trial
from sins.errors import InputError
from sins.learners import entry, make_learner
from sins.tuners.evaluations import TunerHistory, read_history
from sins.tuners.learner import CmaesTuner, TpeTuner, load_for

ROOT = Path(__file__).resolve().parents[2]
WORLD = ROOT / "worlds" / "clutter15.yaml"
BAD_START = {"obstacle_gain": 0.95, "goal_gain": 0.55, "noise_gain": 1.0, "noise_persistence": 2}


def _config(kind: str, **learner: object) -> sins.Config:
    return sins.Config(learner={"kind": kind, **learner}, params=BAD_START,
                       trial={"time_limit": 150})


def _times(rows: list[sins.TrialRow]) -> list[tuple[float, float]]:
    return [(r.time, r.path_length) for r in rows]


@pytest.mark.parametrize("kind", ["tpe", "cmaes"])
def test_a_tuner_is_a_persistent_scored_learner_that_starts_at_params(kind: str) -> None:
    tuner = make_learner(_config(kind))
    assert isinstance(tuner, PersistentLearner) and isinstance(tuner, ScoredLearner)
    assert tuner.experience == 0 and tuner.intervals is None
    rng = np.random.default_rng(3)
    first = tuner.begin_trial(np.zeros(2), None, 1.0, rng)  # type: ignore[arg-type]
    assert first == tuner.config.params.to_params()
    end_trial(tuner, False, 60.0)
    assert tuner.experience == 1 and tuner.history.times == [60.0]
    second = tuner.begin_trial(np.zeros(2), None, 1.0, rng)  # type: ignore[arg-type]
    assert second != first  # the optimiser's first proposal
    lo, hi = tuner.ranges[:, 0], tuner.ranges[:, 1]
    assert np.all((second.as_array() >= lo) & (second.as_array() <= hi))


@pytest.mark.parametrize("kind", ["tpe", "cmaes"])
def test_the_same_seed_gives_the_same_settings_and_a_saved_tuner_continues_exactly(
    kind: str, tmp_path: Path
) -> None:
    config = _config(kind, **({"population": 3} if kind == "cmaes" else {"startup_trials": 2}))
    whole = sins.run_trials(WORLD, make_learner(config), trials=7, seed=5)
    again = sins.run_trials(WORLD, make_learner(config), trials=7, seed=5)
    assert _times(whole) == _times(again)
    assert len(set(_times(whole))) == 7  # the settings differ from trial to trial
    first = make_learner(config)
    part = sins.run_trials(WORLD, first, trials=3, seed=5)
    path = tmp_path / "tuner.npz"
    first.save(path)
    continued = make_learner(config, entry(kind).load_state(path, config))
    assert continued.experience == 3
    rest = sins.run_trials(WORLD, continued, trials=4, seed=5)
    assert _times(part) + _times(rest) == _times(whole)
    assert [r.experience for r in rest] == [4, 5, 6, 7]


def test_cmaes_replays_the_candidates_it_ran_and_leaves_numpys_global_state_alone() -> None:
    config = _config("cmaes", population=3)
    tuner = make_learner(config)
    before = np.random.get_state()[1].copy()  # noqa: NPY002 - the legacy global state itself
    sins.run_trials(WORLD, tuner, trials=8, seed=2)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    assert isinstance(tuner, CmaesTuner)
    # generation 1 (trials 2-4) replayed on a fresh strategy gives the same candidates
    history = tuner.history
    replay = CmaesTuner(config, TunerHistory(**{**history.__dict__, "tried": history.tried[:1],
                                                 "times": history.times[:1]}))
    assert np.array_equal(replay.propose(), history.tried[1])


def test_the_history_file_is_byte_stable_and_read_back_whole(tmp_path: Path) -> None:
    tuner = make_learner(_config("tpe"))
    sins.run_trials(WORLD, tuner, trials=3, seed=1)
    assert isinstance(tuner, TpeTuner)
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    tuner.save(a)
    read = read_history(a)
    read.save(b)
    assert a.read_bytes() == b.read_bytes() == tuner.snapshot()
    assert read.times == tuner.history.times and read.seed == tuner.history.seed
    best = tuner.best
    assert best is not None and best[1] == min(tuner.history.times)


def _saved(tmp_path: Path, kind: str = "tpe", **learner: object) -> Path:
    tuner = make_learner(_config(kind, **learner))
    sins.run_trials(WORLD, tuner, trials=2, seed=1)
    path = tmp_path / f"{kind}.npz"
    tuner.save(path)
    return path


@pytest.mark.parametrize(
    ("config", "message"),
    [
        (_config("cmaes"), "a tpe tuner's file, not a cmaes tuner's"),
        (_config("tpe", startup_trials=9), "made with learner.startup_trials: 5, not 9"),
        (sins.Config(learner={"kind": "tpe"}, trial={"time_limit": 150}),
         "made with other starting params"),
    ],
)
def test_a_file_of_another_tuner_is_refused_naming_what_differs(
    tmp_path: Path, config: sins.Config, message: str
) -> None:
    path = _saved(tmp_path)
    with pytest.raises(InputError, match="^" + str(path)) as err:
        load_for(path, config)
    assert message in str(err.value) and "\n" not in str(err.value)


def _rewrite(path: Path, **members: np.ndarray) -> None:
    with np.load(path, allow_pickle=False) as held:
        arrays = {name: held[name] for name in held.files}
    arrays.update(members)
    with zipfile.ZipFile(path, "w") as zf:
        for name, value in arrays.items():
            with zf.open(f"{name}.npy", "w") as fh:
                np.lib.format.write_array(fh, value, allow_pickle=name == "evil")


@pytest.mark.parametrize(
    ("members", "message"),
    [
        ({"version": np.array(2)}, "a version-2 tuner file; this sins reads up to 1"),
        ({"format": np.array("sins-policy")}, "not a tuner file"),
        ({"times": np.array([np.nan, 1.0])}, "not finite"),
        ({"tried": np.full((2, 4), 1.5)}, "outside [0, 1]"),
        ({"tried": np.zeros((3, 4))}, "'tried' and 'times' disagree"),
        ({"evil": np.array([object()], dtype=object)}, "pickled objects"),
    ],
)
def test_a_corrupt_or_foreign_file_is_one_line(
    tmp_path: Path, members: dict[str, np.ndarray], message: str
) -> None:
    path = _saved(tmp_path)
    _rewrite(path, **members)
    with pytest.raises(InputError) as err:
        read_history(path)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_case_library_or_garbage_is_not_a_tuner_file(tmp_path: Path) -> None:
    library = tmp_path / "lib.npz"
    sins.CaseLibrary.empty(sins.Config()).save(library)
    with pytest.raises(InputError, match="not a tuner file"):
        read_history(library)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"PK\x03\x04 nothing")
    with pytest.raises(InputError, match=r"junk\.npz: not a tuner file"):
        read_history(junk)
    with pytest.raises(InputError, match="no such file"):
        read_history(tmp_path / "missing.npz")


def test_a_gym_policy_of_a_tuner_needs_the_episodes_time() -> None:
    from sins.gym.env import SinsPolicy

    policy = SinsPolicy(make_learner(_config("tpe")))
    with pytest.raises(ValueError, match="needs the episode's time"):
        policy.end(True)
