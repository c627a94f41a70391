"""The batched engine's packed cycles (``sins.engine.cycles``) leave every SINS learner
exactly as its own cycles do: the same rows, library, statistics and state, whatever the
settings, with the cycles the kernel leaves to the learner (a library's first case, a
block of draws used up) and a failed retrieval's error as alone."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sins.agent.perception import Perceiver
from sins.agent.trials import iter_trials
from sins.cbr import cycle
from sins.cbr.learner import SinsLearner
from sins.config import SinsConfig, deep_merge, load_config
from sins.engine import lanes as lanes_module
from sins.engine import lockstep
from sins.engine.cycles import LaneCycles
from sins.engine.lockstep import LearnerError, LearnerJob, iter_lockstep, run_lockstep
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parents[2]
CLUTTER = load_world(ROOT / "worlds" / "clutter15.yaml")
CANYON = load_world(ROOT / "worlds" / "box-canyon.yaml")

CONFIGS: list[tuple[str | None, dict[str, Any]]] = [
    (None, {}),
    ("paper", {}),
    ("cautious", {}),
    (None, {"learner": {"commit": "better"}}),
    (None, {"learner": {"exploration": "case"}}),
    (None, {"learner": {"reward": "none", "memory": "reset"}}),
    (None, {"learner": {"memory": "frozen", "freeze_after": 1}}),
    (None, {"learner": {"max_cases": 3, "max_case_size": 3}}),  # a full library
    (None, {"learner": {"adaptation": "select-best", "stuck_window": 0}}),
    (None, {"learner": {"reward_bins": 12, "temperature": 1.0, "explore_after": 2}}),
]


def _config(preset: str | None, over: dict[str, Any]) -> SinsConfig:
    base = load_config(preset).model_dump(mode="python")
    return SinsConfig.model_validate(deep_merge(base, {**over, "trial": {"time_limit": 40.0}}))


def _state(learner: SinsLearner) -> list[Any]:
    """Everything a learner's cycles change, as comparable values."""
    lib, h = learner.library, learner.history
    out: list[Any] = [
        np.ascontiguousarray(getattr(lib, name)).tobytes()
        for name in ("cases", "lengths", "rewards", "match_used", "match_mean", "match_var",
                     "pred_used", "pred_mean", "pred_var")
    ]
    trial = learner._trial
    out += [
        lib.n_cases, lib.experience, learner.stats, h.buffer.tobytes(), h.head, h.length,
        learner._match, None if trial is None else (trial.match, trial.outputs.tolist(),
                                                   trial.bar),
        learner._bad_run, learner._bad_case, learner._draws.at,
        learner._draws.buffer.tobytes(), learner._outputs.tolist(), learner._params,
    ]
    return out


def _records(records: list[Any]) -> list[Any]:
    return [(r.trial, r.n_cases, r.mean_case_length, r.result.time, r.result.reached,
             r.result.collisions, r.result.steps, r.result.path.tobytes()) for r in records]


def _unpacked(monkeypatch: pytest.MonkeyPatch) -> None:
    """Lockstep runs from now on with every learner's own cycles."""

    def lanes(*args: Any, **kwargs: Any) -> lanes_module.Lanes:
        return lanes_module.Lanes(*args, **{**kwargs, "pack": False})

    monkeypatch.setattr(lockstep, "Lanes", lanes)


def _jobs() -> list[LearnerJob]:
    jobs = []
    for i, (preset, over) in enumerate(CONFIGS):
        config = _config(preset, over)
        world = CANYON if i % 3 == 2 else CLUTTER
        jobs.append(LearnerJob(world, config, SinsLearner(config), trials=3, seed=20 + i))
    traced = SinsLearner(_config(None, {}))
    traced.on_cycle = lambda record: None  # a traced learner is not packed
    jobs.append(LearnerJob(CLUTTER, traced.config, traced, trials=2, seed=5))
    return jobs


def test_packed_cycles_leave_every_learner_as_its_own_cycles_do(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    decided: list[int] = []
    ran: list[int] = []
    run, decide = LaneCycles.run, lanes_module.Lanes._decide

    def counted_run(self: LaneCycles, due: Any, *args: Any) -> Any:
        codes = run(self, due, *args)
        ran.append(int(self.packed[due].sum()))
        return codes

    def counted_decide(self: Any, lane: int, percept: Any) -> None:
        decided.append(int(self.cycles is not None and self.cycles.packed[lane]))
        decide(self, lane, percept)

    monkeypatch.setattr(LaneCycles, "run", counted_run)
    monkeypatch.setattr(lanes_module.Lanes, "_decide", counted_decide)
    packed_jobs = _jobs()
    packed = run_lockstep(packed_jobs)
    cycles = sum(job.learner.stats.cycles for job in packed_jobs[:-1])  # type: ignore[attr-defined]
    in_kernel = sum(ran) - sum(decided)
    assert in_kernel > 0.9 * cycles  # nearly every cycle ran packed ...
    assert sum(decided) > len(CONFIGS)  # ... and more than each one's first case was left

    _unpacked(monkeypatch)
    ran.clear()
    own_jobs = _jobs()
    own = run_lockstep(own_jobs)
    assert not ran  # no cycle ran packed
    for a, b, x, y in zip(packed_jobs, own_jobs, packed, own, strict=True):
        assert isinstance(a.learner, SinsLearner) and isinstance(b.learner, SinsLearner)
        assert _records(x) == _records(y)
        assert _state(a.learner) == _state(b.learner)


def test_the_packed_engine_gives_the_rows_a_learner_gets_alone() -> None:
    config = _config(None, {})
    jobs = [LearnerJob(CLUTTER, config, SinsLearner(config), trials=2, seed=s) for s in (3, 4)]
    together = run_lockstep(jobs)
    for job, records in zip(jobs, together, strict=True):
        alone = SinsLearner(config)
        rows = list(iter_trials(CLUTTER, config, alone, trials=2, seed=job.seed))
        assert _records(records) == _records(rows)
        assert isinstance(job.learner, SinsLearner)
        assert _state(job.learner) == _state(alone)


def test_a_failed_retrieval_in_lockstep_raises_the_scans_error_for_its_learner() -> None:
    config = _config(None, {})
    bad = SinsLearner(config)
    list(iter_trials(CLUTTER, config, bad, trials=1, seed=4))
    bad.library.cases[0, 0, 0] = np.inf
    jobs = [LearnerJob(CLUTTER, config, SinsLearner(config), trials=1, seed=1),
            LearnerJob(CLUTTER, config, bad, trials=1, seed=5)]
    with pytest.raises(LearnerError) as caught:
        run_lockstep(jobs)
    assert caught.value.index == 1
    assert isinstance(caught.value.__cause__, ValueError)
    assert "finite" in str(caught.value.__cause__)


def test_packing_and_settling_without_a_cycle_changes_nothing() -> None:
    config = _config(None, {"learner": {"commit": "better"}})
    learner = SinsLearner(config)
    list(iter_trials(CLUTTER, config, learner, trials=2, seed=8))
    perceiver = Perceiver("high", 1.0, 0.1, 1.0)
    before = _state(learner)
    slot = learner.lockstep_slot(perceiver)
    assert slot is not None
    learner.lockstep_settle()
    assert _state(learner) == before
    learner.lockstep_settle()  # a second settle adds nothing
    assert _state(learner) == before


def test_a_learner_the_kernel_cannot_run_is_not_packed() -> None:
    learner = SinsLearner(_config(None, {}))
    perceiver = Perceiver("high", 1.0, 0.1, 1.0)
    learner.on_cycle = lambda record: None
    assert learner.lockstep_slot(perceiver) is None
    cycles = LaneCycles(2)
    assert not cycles.adopt(0, learner, perceiver)
    assert not cycles.packed.any()


def test_the_settled_state_raises_a_cycle_judged_before_its_trial() -> None:
    learner = SinsLearner(_config(None, {}))
    learner.lockstep_slot(Perceiver("high", 1.0, 0.1, 1.0))
    with pytest.raises(RuntimeError, match="before its trial began"):
        learner.lockstep_settle(cycle.NOT_BEGUN)


def test_a_run_stopped_with_trials_under_way_leaves_each_learner_its_own_state() -> None:
    """Closing the run's iterator at its first record settles the learners still in a
    trial: their statistics and library hold every cycle run so far, as alone."""
    config = _config(None, {"trial": {"time_limit": 300.0}})
    quick = _config(None, {"trial": {"time_limit": 5.0}})
    slow = SinsLearner(config)
    jobs = [LearnerJob(CLUTTER, quick, SinsLearner(quick), trials=1, seed=1),
            LearnerJob(CLUTTER, config, slow, trials=1, seed=2)]
    run = iter_lockstep(jobs)
    index, _ = next(run)
    assert index == 0  # the 5 s trial ended; the other is 5 s into its 300 s
    run.close()
    # 5 s of 1 s intervals: the first cycle (the learner's own) and the packed ones since
    assert slow.stats.cycles >= 4
    assert slow.library.n_cases >= 1
    assert slow.stats.good + slow.stats.bad == slow.stats.cycles - 1  # each judged once


def test_a_slots_type_is_looked_up_by_what_numba_types_it_by() -> None:
    """LaneCycles._typeof (a cache by each array's dtype, dimensions, layout and flags)
    gives numba.typeof's answer, and tells apart what numba tells apart."""
    import numba

    cycles = LaneCycles(2)
    base = np.zeros((3, 4))
    readonly = base.copy()
    readonly.flags.writeable = False
    variants = [
        (base, np.zeros(3, dtype=np.int64)),
        (np.zeros((5, 6)), np.zeros(7, dtype=np.int64)),  # other shapes: the same type
        (np.asfortranarray(base), np.zeros(3, dtype=np.int64)),
        (base[:, ::2], np.zeros(3, dtype=np.int64)),
        (readonly, np.zeros(3, dtype=np.int64)),
        (base, np.zeros(3, dtype=np.int32)),
        (base, np.zeros((3, 1), dtype=np.int64)),
        (base, 2**63),  # not an array: typed by value
    ]
    kinds = [cycles._typeof(slot) for slot in variants]
    assert kinds == [numba.typeof(slot) for slot in variants]
    assert kinds[0] == kinds[1] and len(set(kinds)) == len(variants) - 1
