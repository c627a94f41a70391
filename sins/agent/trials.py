"""Trials of one learner: the unit of every experiment (paper 5.2).

A *learner* (:class:`~sins.agent.contract.Learner`: SINS with its case library,
Learning Momentum, fixed gains, …) is carried through trials 1, 2, … in one world.
Each trial gets its own random stream, spawned from the run's seed and the trial's
experience level, so a learner's trials are reproducible and independent of how many
learners run beside it.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import io
import json
import time as wallclock
import typing
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sins.agent.avoid_past import DeadEnds
from sins.agent.body import Body
from sins.agent.contract import Learner
from sins.agent.navigator import Navigator
from sins.agent.trial import StepObserver, TrialResult, run_trial
from sins.config import AvoidPastConfig, SinsConfig, config_digest
from sins.fileio import atomic_write_text
from sins.sim.simbody import SimBody
from sins.sim.world import World, world_digest

NUMERICS = 5
"""The revision of the arithmetic behind a trial's numbers: raised whenever a change makes
the same seed give different numbers, so that caches of results keyed by it are not
reused across such a change (2: the batched engine's compiled kernels, in a fixed order,
without BLAS in the simulator and the retrieval; 3: the learner contract — a learner
sees the trial's first percept instead of sensing again, one fewer sonar noise draw per
trial where ``robot.sonar.noise_sd`` > 0; without sonar noise every number is as it was;
4: the sonar beam model — range noise on echoes only, drawn by a hash of a per-robot key
instead of from the robot's stream — and a learner's odometry drift drawn once for all
its trials; with the ideal ring and no drift every number is as it was; 5: SINS'
exploration weighs the bins by libm's ``exp`` summed left to right, where it took numpy's
``exp`` (its own SIMD code on AVX-512 machines) and numpy's sum — the same bits on any
CPU now; a draw can change only where a uniform falls within a last bit of a bin's edge,
and none of the reference runs of ``tests/`` changed)."""


@dataclass(frozen=True)
class TrialRow:
    """One row of ``trials.csv``: a finished trial and the configuration that shaped it.

    The fields, in order, are the file's columns (:data:`TRIAL_COLUMNS`); a list of rows
    makes the trials table with ``pandas.DataFrame(rows)``. ``time`` is seconds of
    simulated (or robot) time, the time limit when the goal was not reached;
    ``experience`` counts trials of the learner, this one included (for fixed gains it
    still numbers the trials of the run, 1, 2, …, since it keys their random streams);
    ``clutter`` is ``""`` for a world without a clutter level.

    ``seed`` is the run's root seed: the trial's random stream is
    :func:`trial_rng(seed, experience) <trial_rng>`, so ``seed`` and ``experience``
    together, with the configuration and the library as it was, replay the trial (``sins
    run --seed SEED`` writes SEED on every row; a sweep writes each learner's own seed).

    ``obstacle_gain`` … ``noise_persistence`` are the configuration's ``params``: the
    gains of fixed gains, the starting gains of every other learner. ``config_digest`` is
    :func:`config_digest` of the whole configuration: rows with equal digests ran under
    the same configuration (bookkeeping, never a factor). ``wall_time`` is seconds of
    real time the trial took, the only non-deterministic column.
    """

    trial: int
    experience: int
    seed: int
    time: float
    reached: bool
    collisions: int
    virtual_collisions: int
    path_length: float
    steps: int
    n_cases: int
    mean_case_length: float
    mode: str
    max_cases: int | str
    max_case_size: int | str
    representation: str
    adaptation: str
    reward: str
    world: str
    clutter: float | str
    obstacle_gain: float
    goal_gain: float
    noise_gain: float
    noise_persistence: float
    config_digest: str
    wall_time: float

    def as_dict(self) -> dict[str, Any]:
        """The row as a mapping from column name to value, in column order."""
        return {name: getattr(self, name) for name in TRIAL_COLUMNS}  # scalars: no deep copy

    @classmethod
    def from_csv(cls, row: Mapping[str, str]) -> dict[str, Any]:
        """A row of ``trials.csv`` as :func:`csv.DictReader` reads it (strings) with the
        values :meth:`as_dict` had: numbers, ``True``/``False``, ``""`` where a column
        may be blank. A value that does not parse stays a string."""
        out: dict[str, Any] = dict(row)
        for name, kind in _CSV_TYPES.items():
            text = row.get(name)
            if text is None or text == "":
                continue
            try:
                out[name] = text == "True" if kind is bool else kind(text)
            except ValueError:
                pass
        return out


_CSV_TYPES: dict[str, Any] = {
    name: typing.get_args(hint)[0] if typing.get_args(hint) else hint
    for name, hint in typing.get_type_hints(TrialRow).items()
}
"""Each column's first type (``int | str``: ``int``) for :meth:`TrialRow.from_csv`."""

TRIAL_COLUMNS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(TrialRow))
"""Columns of ``trials.csv``, in order. ``wall_time`` is the only non-deterministic one."""

OUTCOME_COLUMNS: tuple[str, ...] = (
    "time",
    "reached",
    "collisions",
    "virtual_collisions",
    "path_length",
    "steps",
    "n_cases",
    "mean_case_length",
)
"""What a trial measured (the library's size after it included)."""

BOOKKEEPING_COLUMNS: tuple[str, ...] = ("trial", "experience", "seed", "config_digest", "wall_time")
"""Which trial a row is and how it ran: never a factor of an analysis (``experience`` is
the learning axis, not a factor)."""

CONFIG_COLUMNS: tuple[str, ...] = tuple(
    c for c in TRIAL_COLUMNS if c not in OUTCOME_COLUMNS and c not in BOOKKEEPING_COLUMNS
)
"""What shaped the trial: the mode, CBR settings, world and starting gains (the candidate
factors of an analysis)."""

GAIN_COLUMNS: tuple[str, ...] = ("obstacle_gain", "goal_gain", "noise_gain", "noise_persistence")
"""The columns that record the configuration's ``params`` (the starting gains), named as
its fields."""


def trial_rng(seed: int, experience: int) -> np.random.Generator:
    """The random stream of the trial at ``experience`` (1-based) of a run seeded ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(experience,)))


@dataclass
class TrialRecord:
    """A finished trial with what shaped it, ready to become a ``trials.csv`` row."""

    trial: int
    experience: int
    seed: int
    result: TrialResult
    n_cases: int
    mean_case_length: float
    wall_time: float

    def trial_row(
        self, config: SinsConfig, world: World | str, mode: str, digest: str | None = None
    ) -> TrialRow:
        """The trial as a :class:`TrialRow` of a run with ``config`` in ``world`` (a world,
        or just the name of a place without a map, such as a real robot's room, whose
        ``clutter`` is ``""``); ``mode`` is the learner's kind (``sins``, ``momentum``,
        ``fixed``, …). The columns of SINS' settings (``max_cases`` … ``reward``) hold
        ``config.learner``'s values when that learner has them, else ``""``. ``digest``:
        ``config_digest(config)`` if the caller has it (a run's rows share it)."""
        r = self.result
        name, clutter = (world, None) if isinstance(world, str) else (world.name, world.clutter)
        params = config.params
        settings = config.learner if config.learner.kind == mode else None

        def setting(key: str) -> Any:
            return getattr(settings, key, "")

        return TrialRow(
            trial=self.trial,
            experience=self.experience,
            seed=self.seed,
            time=round(r.time, 6),
            reached=r.reached,
            collisions=r.collisions,
            virtual_collisions=r.virtual_collisions,
            path_length=round(r.path_length, 6),
            steps=r.steps,
            n_cases=self.n_cases,
            mean_case_length=round(self.mean_case_length, 6),
            mode=mode,
            max_cases=setting("max_cases"),
            max_case_size=setting("max_case_size"),
            representation=setting("representation"),
            adaptation=setting("adaptation"),
            reward=setting("reward"),
            world=name,
            clutter="" if clutter is None else clutter,
            obstacle_gain=params.obstacle_gain,
            goal_gain=params.goal_gain,
            noise_gain=params.noise_gain,
            noise_persistence=params.noise_persistence,
            config_digest=config_digest(config) if digest is None else digest,
            wall_time=round(self.wall_time, 4),
        )

    def row(
        self, config: SinsConfig, world: World | str, mode: str, digest: str | None = None
    ) -> dict[str, Any]:
        """:meth:`trial_row` as a ``trials.csv`` mapping (column → value)."""
        return self.trial_row(config, world, mode, digest).as_dict()


def library_profile(learner: Learner) -> tuple[int, float]:
    """Number of cases and mean case length of a learner's case library (0, 0 for a
    learner without one)."""
    library = getattr(learner, "library", None)
    if library is None:
        return 0, 0.0
    return int(library.n_cases), float(library.mean_length)


class BodyFactory(Protocol):
    """Makes the body of one trial, at its start, from the trial's body random stream
    (sonar and odometry noise). The default, :func:`sim_body`, builds a fresh simulated
    robot; a real robot's factory returns the same body each time, made ready for the
    next trial."""

    def __call__(self, rng: np.random.Generator, /) -> Body: ...


def sim_body(world: World, config: SinsConfig, seed: int | None = None) -> BodyFactory:
    """The default body factory: a fresh :class:`~sins.sim.simbody.SimBody` at
    ``world.start`` with ``config.robot``; with a learner's ``seed``, every body it makes
    is that learner's one robot, whose odometry errs the same way every trial
    (:func:`robot_rng`)."""
    if seed is None:
        return functools.partial(SimBody, world, config.robot)
    return lambda rng: SimBody(world, config.robot, rng, robot_rng(seed))


def robot_rng(seed: int) -> np.random.Generator:
    """The stream a learner's robot draws its odometry's systematic errors from (scale
    and heading bias, ``robot.odometry_*_sd``): the same for every trial of the learner,
    as one robot's errors "stay almost constant over prolonged periods of time"
    (Borenstein & Feng 1996) — experience 0 of its seed, which no trial uses."""
    return trial_rng(seed, 0)


def _goal_of(world: World | str, goal: ArrayLike | None) -> NDArray[np.float64]:
    if goal is not None:
        return np.asarray(goal, dtype=np.float64).reshape(2)
    if isinstance(world, str):
        raise ValueError(f"a place without a map ({world!r}) needs a goal")
    return np.asarray(world.goal, dtype=np.float64)


def _body_factory(
    world: World | str, config: SinsConfig, body: BodyFactory | None, seed: int | None = None
) -> BodyFactory:
    if body is not None:
        return body
    if isinstance(world, str):
        raise ValueError(f"a place without a map ({world!r}) needs a body factory")
    return sim_body(world, config, seed)


def drive_trial(
    robot: Body,
    goal: NDArray[np.float64],
    config: SinsConfig,
    learner: Learner,
    agent_rng: np.random.Generator,
    observer: StepObserver | None = None,
    kept: DeadEnds | None = None,
) -> TrialResult:
    """One trial of a ready ``robot`` towards ``goal`` (in the body's frame), with the
    navigator, time limit, goal tolerance and safety margin of ``config``; ``agent_rng``
    is the agent's stream (the second child of the trial's stream). ``kept`` is what the
    learner's avoid-past memory keeps between its trials (:func:`kept_memory`): the trial
    begins with it and updates it."""
    navigator = Navigator(config.navigator, robot.v_max, agent_rng, dt=robot.dt, kept=kept)
    return run_trial(
        robot,
        goal,
        navigator,
        learner,
        agent_rng,
        time_limit=config.trial.time_limit,
        goal_tolerance=config.trial.goal_tolerance,
        safety_margin=config.navigator.safety_margin,
        observer=observer,
    )


def run_one_trial(
    world: World | str,
    config: SinsConfig,
    learner: Learner,
    rng: np.random.Generator,
    observer: StepObserver | None = None,
    body: BodyFactory | None = None,
    goal: ArrayLike | None = None,
    kept: DeadEnds | None = None,
) -> TrialResult:
    """One trial towards ``goal`` (default ``world.goal``): a body from ``body`` (by
    default a fresh simulated robot at the start), the learner carried over, and ``kept``
    (:func:`drive_trial`). ``rng`` is split into the body's stream and the agent's. A
    ``world`` given by name only (no map) needs both ``body`` and ``goal``."""
    body_rng, agent_rng = rng.spawn(2)
    robot = _body_factory(world, config, body)(body_rng)
    return drive_trial(robot, _goal_of(world, goal), config, learner, agent_rng, observer, kept)


def dead_end_place(world: World | str, past: AvoidPastConfig) -> str:
    """Where dead ends kept with ``past`` belong: the world (its digest; a real robot's
    room by name) and the memory's grid (JSON text, as a library stores it)."""
    where = world_digest(world) if isinstance(world, World) else f"room {world}"[:200]
    return json.dumps({"world": where, "cell": past.cell, "side": past.side}, sort_keys=True)


def kept_memory(config: SinsConfig, learner: Learner, world: World | str) -> DeadEnds | None:
    """What the avoid-past memory of ``learner`` keeps between its trials in ``world``
    under ``config``: with ``navigator.avoid_past.keep: dead-ends`` (and the schema on),
    the :class:`~sins.agent.avoid_past.DeadEnds` its trials share, as the learner keeps
    them (:meth:`~sins.agent.contract.Learner.dead_ends`: a SINS library saves them with
    its cases; fixed gains learn nothing, not even these); else ``None``, every trial
    beginning empty."""
    if not keeps_dead_ends(config):
        return None
    return learner.dead_ends(dead_end_place(world, config.navigator.avoid_past))


def keeps_dead_ends(config: SinsConfig) -> bool:
    """Whether ``config``'s navigator keeps dead ends between a learner's trials (whether
    the learner does is its own: :func:`kept_memory`)."""
    past = config.navigator.avoid_past
    return past.gain > 0.0 and past.keep == "dead-ends"


def iter_trials(
    world: World | str,
    config: SinsConfig,
    learner: Learner,
    *,
    trials: int,
    seed: int,
    experience_start: int = 0,
    observers: dict[int, StepObserver] | None = None,
    body: BodyFactory | None = None,
    goal: ArrayLike | None = None,
    kept: DeadEnds | None = None,
) -> Iterator[TrialRecord]:
    """Run ``trials`` trials in order, yielding each as it finishes: the one trial loop of
    ``sins run``, sweeps, the API and the robot.

    ``experience_start`` is how many trials of experience the learner already holds (a
    library loaded from disk); the first trial here has experience
    ``experience_start + 1`` and the random stream :func:`trial_rng(seed, experience)
    <trial_rng>`. ``observers`` maps a trial number (1-based, this run) to a step
    observer (e.g. a trace recorder for an animation). ``body`` makes each trial's body,
    called once per trial in order just before it starts (default: a fresh simulated
    robot, :func:`sim_body`); ``goal`` is where the trials go in the body's frame
    (default ``world.goal``). A ``world`` given by name only (a real robot's room, no
    map) needs both. ``wall_time`` counts from when the body is ready. ``kept`` is what
    the avoid-past memory carries from trial to trial (default: :func:`kept_memory`, so
    the trials of one call share it; pass one to carry it on across calls).
    """
    make_body = _body_factory(world, config, body, seed)
    target = _goal_of(world, goal)
    if kept is None:
        kept = kept_memory(config, learner, world)
    for k in range(1, trials + 1):
        experience = experience_start + k
        body_rng, agent_rng = trial_rng(seed, experience).spawn(2)
        robot = make_body(body_rng)
        t0 = wallclock.perf_counter()
        observer = (observers or {}).get(k)
        result = drive_trial(robot, target, config, learner, agent_rng, observer, kept)
        n_cases, mean_len = library_profile(learner)
        yield TrialRecord(
            trial=k,
            experience=experience,
            seed=seed,
            result=result,
            n_cases=n_cases,
            mean_case_length=mean_len,
            wall_time=wallclock.perf_counter() - t0,
        )


def rows_to_csv(rows: Sequence[dict[str, Any]], columns: Sequence[str] = TRIAL_COLUMNS) -> str:
    """Rows as CSV text with a header (booleans as ``True``/``False``)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow(row)
    return buf.getvalue()


def write_trials_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write ``trials.csv`` atomically."""
    atomic_write_text(path, rows_to_csv(rows))


ProgressCallback = Callable[[TrialRecord], None]


EARLY_LATE_WINDOW = 5
"""Trials at each end of a run that :func:`early_late` compares (the README's and
``benchmarks/learning.md``'s trials 1–5 against 26–30 of a 30-trial run)."""


@dataclass(frozen=True)
class EarlyLate:
    """The median time of a run's first trials against that of its last ones: the
    plainest reading of whether experience paid (paper 5.2's response, at both ends)."""

    first: tuple[int, int]
    """The early trials' experience levels, first and last (``(1, 5)``)."""
    last: tuple[int, int]
    """The late trials' experience levels (``(26, 30)``)."""
    early: float
    """Median time over the early trials (simulated s)."""
    late: float
    n: int
    """Times in each median (trials × learners)."""

    @property
    def ratio(self) -> float:
        """``late / early``: below 1, later trials were faster."""
        return self.late / self.early if self.early > 0 else float("nan")

    def describe(self) -> str:
        """``trials 1–5 87.1 s → trials 26–30 83.9 s (0.96×; medians of 40 trials each)``."""

        def span(levels: tuple[int, int]) -> str:
            a, b = levels
            return f"trial {a}" if a == b else f"trials {a}–{b}"

        each = "" if self.n == 1 else f"; medians of {self.n} trials each"
        return (
            f"{span(self.first)} {self.early:.1f} s → {span(self.last)} {self.late:.1f} s "
            f"({self.ratio:.2f}×{each})"
        )


def early_late(
    trials: Sequence[tuple[int, float]], window: int = EARLY_LATE_WINDOW
) -> EarlyLate | None:
    """Median time over the first ``window`` experience levels of ``trials``
    (``(experience, time)`` pairs, any number of learners) against that over the last
    ``window``; fewer than ``2 · window`` levels: each end is half of them. ``None``
    for fewer than two levels (nothing to compare)."""
    levels = sorted({int(e) for e, _ in trials})
    if len(levels) < 2:
        return None
    k = min(window, len(levels) // 2)
    early_levels, late_levels = set(levels[:k]), set(levels[-k:])
    early = [t for e, t in trials if int(e) in early_levels]
    late = [t for e, t in trials if int(e) in late_levels]
    return EarlyLate(
        first=(levels[0], levels[k - 1]),
        last=(levels[-k], levels[-1]),
        early=float(np.median(early)),
        late=float(np.median(late)),
        n=min(len(early), len(late)),
    )
