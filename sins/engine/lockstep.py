"""Learners in lockstep: :func:`sins.agent.trials.iter_trials` for many learners at once.

Learners of one world, robot and navigator share a :class:`~sins.engine.lanes.Lanes`, one
lane each. Each learner's trials run in order in its lane, each with the random streams
``iter_trials`` gives it, so its rows are the same as when it runs alone; a learner whose
trial ends starts its next one at once, while the others go on.
"""

from __future__ import annotations

import contextlib
import hashlib
import time as wallclock
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sins.agent.avoid_past import DeadEnds
from sins.agent.contract import Learner
from sins.agent.streams import robot_stream, trial_streams
from sins.agent.trial import StepObserver
from sins.agent.trials import TrialRecord, kept_memory, library_profile
from sins.config import SinsConfig
from sins.engine.lanes import LaneError, Lanes
from sins.sim.world import World

MAX_BATCH = 4096
"""Most learners one lockstep run takes (each holds a robot, a path buffer and a learner)."""


@dataclass(frozen=True)
class LearnerJob:
    """One learner's job: ``learner`` carried through ``trials`` trials in ``world`` under
    ``config``, seeded ``seed``, after ``experience_start`` trials of experience (a
    library loaded from disk) — the arguments of :func:`sins.agent.trials.iter_trials`.
    ``observers`` maps a trial number (1-based) to a step observer."""

    world: World
    config: SinsConfig
    learner: Learner
    trials: int
    seed: int
    experience_start: int = 0
    observers: Mapping[int, StepObserver] | None = None
    kept: DeadEnds | None = None
    """What the avoid-past memory carries between the learner's trials (default: a new
    :func:`~sins.agent.trials.kept_memory`, as ``iter_trials`` makes)."""


class LearnerError(Exception):
    """LearnerJob ``index`` (of the learners given) raised; ``__cause__`` is its error."""

    def __init__(self, index: int, error: BaseException) -> None:
        super().__init__(f"{type(error).__name__}: {error}")
        self.index = index


class _Group:
    """The learners of one world, robot and navigator, one lane each."""

    def __init__(self, learners: list[tuple[int, LearnerJob]]) -> None:
        first = learners[0][1]
        self.index = [i for i, _ in learners]
        self.learners = [learner for _, learner in learners]
        self.lanes = Lanes(
            first.world, first.config.robot, first.config.navigator, len(learners), pack=True
        )
        self.trial = [0] * len(learners)
        """Trials begun per lane (the current one's number, 1-based)."""
        self.started = [0.0] * len(learners)
        self.kept = [
            kept_memory(x.config, x.learner, x.world) if x.kept is None else x.kept
            for x in self.learners
        ]
        for lane, learner in enumerate(self.learners):
            if learner.trials > 0:
                with self._blame(lane):
                    self._begin(lane)

    @contextlib.contextmanager
    def _blame(self, lane: int) -> Iterator[None]:
        """Errors raised inside are the learner's in ``lane``."""
        try:
            yield
        except LearnerError:
            raise
        except Exception as err:
            raise LearnerError(self.index[lane], err) from err

    @property
    def active(self) -> bool:
        return bool(self.lanes.live.any())

    def _begin(self, lane: int) -> None:
        """The lane's next trial, with the streams ``iter_trials`` gives it."""
        learner = self.learners[lane]
        self.trial[lane] += 1
        k = self.trial[lane]
        # trial_rng(seed, experience).spawn(2), each stream made when first drawn from
        body_rng, agent_rng = trial_streams(learner.seed, learner.experience_start + k, 2)
        self.started[lane] = wallclock.perf_counter()
        trial = learner.config.trial
        self.lanes.begin(
            lane,
            learner.learner,
            body_rng,
            agent_rng,
            time_limit=trial.time_limit,
            goal_tolerance=trial.goal_tolerance,
            safety_margin=learner.config.navigator.safety_margin,
            observer=(learner.observers or {}).get(k),
            kept=self.kept[lane],
            drift=robot_stream(learner.seed),
        )

    def step(self) -> Iterator[tuple[int, TrialRecord]]:
        """One step of every running trial; yields the trials that ended with it."""
        try:
            ended = self.lanes.step().tolist()
        except LaneError as err:
            cause = err.__cause__ or err
            raise LearnerError(self.index[err.lane], cause) from cause
        for lane in ended:
            with self._blame(lane):
                record = self._finish(lane)
            yield self.index[lane], record

    def _finish(self, lane: int) -> TrialRecord:
        """``iter_trials``' record of the lane's trial; then its next trial, if any."""
        learner = self.learners[lane]
        result = self.lanes.finish(lane)
        n_cases, mean_len = library_profile(learner.learner)
        k = self.trial[lane]
        record = TrialRecord(
            trial=k,
            experience=learner.experience_start + k,
            seed=learner.seed,
            result=result,
            n_cases=n_cases,
            mean_case_length=mean_len,
            wall_time=wallclock.perf_counter() - self.started[lane],
        )
        if k < learner.trials:
            self._begin(lane)
        else:
            self.lanes.clear(lane)
        return record


def _group_key(learner: LearnerJob) -> tuple[str, str, str]:
    """Learners with equal keys share a fleet: the same world (by content: copies made
    by pickling a batch of tasks still share), robot and navigator."""
    w, cfg = learner.world, learner.config
    digest = hashlib.sha256()
    for part in (w.circles, w.segments(), w.start, w.goal, np.array([w.width, w.height])):
        digest.update(np.ascontiguousarray(part, dtype=np.float64).tobytes())
    return digest.hexdigest(), cfg.robot.model_dump_json(), cfg.navigator.model_dump_json()


def iter_lockstep(learners: Sequence[LearnerJob]) -> Iterator[tuple[int, TrialRecord]]:
    """Run every learner's trials at once, yielding ``(index, record)`` as each trial
    ends: ``index`` into ``learners``, ``record`` exactly what
    :func:`sins.agent.trials.iter_trials` yields for that learner alone (``wall_time`` aside:
    the real time the trial took among the others). A learner's records come in trial
    order; learners of one world, robot and navigator share a fleet. However it stops
    (an error, or the caller closing the iterator), each learner is left its own state:
    that of its last finished cycle (``sins.engine.cycles``)."""
    if not 0 <= len(learners) <= MAX_BATCH:
        raise ValueError(f"a lockstep run takes 0..{MAX_BATCH} learners, not {len(learners)}")
    for learner in learners:
        if learner.trials < 0:
            raise ValueError(f"trials must be >= 0, not {learner.trials}")
    by_key: dict[tuple[str, str, str], list[tuple[int, LearnerJob]]] = {}
    for i, learner in enumerate(learners):
        by_key.setdefault(_group_key(learner), []).append((i, learner))
    groups: list[_Group] = []
    try:
        for members in by_key.values():
            groups.append(_Group(members))
        while True:
            running = [g for g in groups if g.active]
            if not running:
                return
            for group in running:
                yield from group.step()
    finally:  # stopped with trials under way (an error, a consumer that stops): settled
        for group in groups:
            cycles = group.lanes.cycles
            if cycles is not None:
                cycles.release_all()


def run_lockstep(learners: Sequence[LearnerJob]) -> list[list[TrialRecord]]:
    """:func:`iter_lockstep` to the end: each learner's records, in trial order."""
    records: list[list[TrialRecord]] = [[] for _ in learners]
    for i, record in iter_lockstep(learners):
        records[i].append(record)
    return records
