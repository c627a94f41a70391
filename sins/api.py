"""The public Python API: what ``sins run`` does, in a notebook, in a few lines.

A thin layer over the library (nothing here computes): worlds and configurations are
loaded by :mod:`sins.sim.world` and :mod:`sins.config`, trials run in
:func:`sins.agent.trials.iter_trials`, learning is :class:`sins.cbr.tuner.SinsTuner`, the
library file format is :mod:`sins.cbr.library`, and the analysis is
:func:`sins.analysis.pipeline.run_analysis`::

    import sins
    world = sins.load_world("worlds/clutter15.yaml")
    config = sins.Config()
    learner = sins.Learner(config)
    records = sins.run_trials(world, learner, trials=5, seed=1, config=config)
    learner.library.save("lib.npz")

Everything :mod:`sins` exports is re-exported from here (``sins.__all__``); the rest of
the package is private and may change.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from numbers import Integral
from pathlib import Path
from typing import TYPE_CHECKING

from sins.agent.trial import StaticTuner, Tuner
from sins.agent.trials import BodyFactory, TrialRow, iter_trials, static_tuner
from sins.cbr import library as _library
from sins.cbr.library import LibraryShape, load_library, save_library
from sins.cbr.tuner import SinsTuner
from sins.config import SinsConfig, load_config
from sins.errors import InputError, param
from sins.momentum.tuner import MomentumTuner
from sins.sim import world as _world
from sins.sim.world import World
from sins.tuners import make_tuner

if TYPE_CHECKING:
    import pandas as pd

    from sins.analysis.options import AnalysisOptions
    from sins.analysis.result import Outcome

Config = SinsConfig
"""Everything that shapes a run (frozen; unknown keys refused). ``Config()`` gives the
paper's defaults; see :func:`load_config` for YAML files and shipped presets."""

__all__ = [
    "BodyFactory",
    "CaseLibrary",
    "Config",
    "FixedGains",
    "InputError",
    "Learner",
    "Momentum",
    "TrialRow",
    "World",
    "analyze",
    "import_map",
    "load_config",
    "load_world",
    "run_trials",
]


def load_world(path: str | Path) -> World:
    """Load and validate a world file (YAML, metres; see :mod:`sins.sim.world`).

    Parameters
    ----------
    path : str or Path
        The world file, e.g. ``"worlds/clutter15.yaml"``.

    Returns
    -------
    World
        The arena, start, goal and obstacles; ``world.name`` is the file's stem.

    Raises
    ------
    InputError
        The file is missing, not YAML or not a valid world (one line saying what).
    """
    return _world.load_world(Path(path))


def import_map(
    map_yaml: str | Path,
    start: tuple[float, float],
    goal: tuple[float, float],
    *,
    unknown: str = "occupied",
    robot_radius: float | None = None,
    output: str | Path | None = None,
) -> World:
    """Import an occupancy-grid map in the ROS ``map_server`` format as a world, as
    ``sins world import`` does (see docs/worlds.md).

    Parameters
    ----------
    map_yaml : str or Path
        The map's YAML file (``image``, ``resolution``, ``origin``, ``negate``,
        ``occupied_thresh``, ``free_thresh``, optional ``mode``); its image (PGM, PNG, …)
        is found relative to it.
    start, goal : (float, float)
        In the map's frame (m), as ROS tools (RViz) show them.
    unknown : {"occupied", "free"}, default "occupied"
        What unknown cells are.
    robot_radius : float, optional
        The robot the start, goal and path are checked for; defaults to ``Config()``'s
        ``robot.radius``.
    output : str or Path, optional
        A world file to write (atomically); the world's ``meta.map.source`` is then
        relative to its folder, so ``sins world show`` finds the image.

    Returns
    -------
    World
        ``kind == "map"``; the walls are the outline of the obstacle cells; world
        coordinates are map coordinates less ``world.map.offset``.

    Raises
    ------
    InputError
        A bad map, a map beyond the world limits, a start or goal outside the map, in an
        obstacle or without room for the robot, or no path between them (one line each;
        nothing written).
    """
    from sins.maps.importer import import_map as _import

    if unknown not in ("occupied", "free"):
        raise InputError(f"{param('unknown')} must be 'occupied' or 'free', got {unknown!r}")
    radius = SinsConfig().robot.radius if robot_radius is None else robot_radius
    return _import(
        map_yaml,
        start,
        goal,
        unknown="free" if unknown == "free" else "occupied",
        robot_radius=radius,
        output=output,
    )


class CaseLibrary(_library.CaseLibrary):
    """A SINS case library: the cases a :class:`Learner` learns, and their file.

    The in-memory library of :class:`sins.cbr.library.CaseLibrary` with its versioned,
    byte-stable ``.npz`` format as methods. Libraries are mutable: a :class:`Learner`
    changes the one it is given, in place, trial by trial.

    Attributes
    ----------
    n_cases : int
        Cases in use.
    experience : int
        Trials of experience the library holds.
    """

    @classmethod
    def empty(cls, config: SinsConfig) -> CaseLibrary:
        """An empty library shaped by ``config.cbr`` and ``config.ranges``."""
        return cls(LibraryShape.from_config(config.cbr, config.ranges), config.cbr.reward_prior)

    @classmethod
    def load(cls, path: str | Path, config: SinsConfig | None = None) -> CaseLibrary:
        """Load and validate a library file, as ``sins run --library`` does.

        Parameters
        ----------
        path : str or Path
            A ``.npz`` file written by :meth:`save` (or by ``sins run --library``).
        config : Config, optional
            The configuration it will be used with: a library shaped differently (another
            ``max_cases``, representation, ranges, …) is refused here rather than when a
            :class:`Learner` is built. Defaults to ``Config()``'s reward prior and no
            shape check.

        Returns
        -------
        CaseLibrary

        Raises
        ------
        InputError
            Missing, foreign, corrupt, newer-versioned or (with ``config``) differently
            shaped file; pickled objects are refused, nothing in the file is executed.
        """
        shape = None if config is None else LibraryShape.from_config(config.cbr, config.ranges)
        prior = (config or SinsConfig()).cbr.reward_prior
        return cls._adopt(load_library(Path(path), shape, prior))

    @classmethod
    def _adopt(cls, library: _library.CaseLibrary) -> CaseLibrary:
        """``library`` (sharing its arrays) as an instance of this class."""
        if isinstance(library, cls):
            return library
        adopted = cls.__new__(cls)
        adopted.__dict__.update(vars(library))
        return adopted

    def save(self, path: str | Path) -> None:
        """Write the library to ``path`` atomically (temp file + rename), byte-stably:
        save → load → save gives identical bytes."""
        save_library(self, Path(path))


def _check_shape(library: _library.CaseLibrary, config: SinsConfig) -> None:
    wanted = LibraryShape.from_config(config.cbr, config.ranges)
    for f in dataclasses.fields(LibraryShape):
        have, want = getattr(library.shape, f.name), getattr(wanted, f.name)
        if have != want:
            raise InputError(
                f"the case library was built with {f.name}={have!r} but the config has "
                f"{f.name}={want!r}"
            )


class Learner:
    """SINS: the reactive navigator with its four gains tuned on-line by continuous
    case-based reasoning (paper Algorithm 1).

    Parameters
    ----------
    config : Config, optional
        What shapes the learner (``cbr``, ``ranges``, and ``params`` as the starting
        gains). Defaults to ``Config()``.
    library : CaseLibrary, optional
        Cases to start from (e.g. :meth:`CaseLibrary.load`); it must have the shape
        ``config`` gives and is learnt in place. New cases take ``config``'s reward
        prior. Defaults to an empty library.

    Raises
    ------
    InputError
        ``library`` was built with another shape than ``config`` gives.
    """

    mode = "learning"
    """The ``mode`` column of this learner's trial rows."""

    def __init__(self, config: SinsConfig | None = None, library: CaseLibrary | None = None):
        self.config = config if config is not None else SinsConfig()
        if library is None:
            library = CaseLibrary.empty(self.config)
        else:
            _check_shape(library, self.config)
            library.reward_prior = self.config.cbr.reward_prior
        self.tuner = SinsTuner(self.config, library)
        """The CBR module, as the agent loop sees it (:class:`sins.cbr.tuner.SinsTuner`)."""

    @property
    def library(self) -> CaseLibrary:
        """The case library as learnt so far (``cbr.memory: reset`` replaces it at
        every trial start)."""
        library = CaseLibrary._adopt(self.tuner.library)
        self.tuner.library = library
        return library

    @property
    def experience(self) -> int:
        """Trials of experience the learner holds."""
        return int(self.tuner.library.experience)


class FixedGains:
    """The non-learning navigator: the motor schemas at ``config.params`` every step.

    Parameters
    ----------
    config : Config, optional
        ``params`` are the gains; defaults to ``Config()``.
    """

    mode = "static"
    """The ``mode`` column of this navigator's trial rows."""

    experience = 0
    """Fixed gains hold no experience: every run of trials starts at experience 1,
    as ``sins run --static`` does."""

    def __init__(self, config: SinsConfig | None = None) -> None:
        self.config = config if config is not None else SinsConfig()
        self.tuner: StaticTuner = static_tuner(self.config)
        """The fixed gains, as the agent loop sees them."""


class Momentum:
    """Learning Momentum (Clark, Arkin & Ram 1992; Lee & Arkin 2001): the gains move
    every control interval by the situation the robot is in (:mod:`sins.momentum`).

    It adapts within a trial and keeps nothing between trials (no case library): every
    trial starts from ``config.params``.

    Parameters
    ----------
    config : Config, optional
        ``momentum`` (strategy, thresholds, deltas), ``ranges`` (the gains' limits) and
        ``params`` (the starting gains); ``tuner`` is set to ``momentum``. Defaults to
        ``Config(tuner="momentum")``.
    """

    mode = "momentum"
    """The ``mode`` column of its trial rows."""

    experience = 0
    """Learning Momentum holds no experience: every run of trials starts at experience 1."""

    def __init__(self, config: SinsConfig | None = None) -> None:
        base = config if config is not None else SinsConfig()
        self.config = base.model_copy(update={"tuner": "momentum"})
        tuner = make_tuner(self.config)
        assert isinstance(tuner, MomentumTuner)
        self.tuner: MomentumTuner = tuner
        """The adjustment rules, as the agent loop sees them."""


Agent = Learner | FixedGains | Momentum
"""Whatever :func:`run_trials` and ``sins.gym.SinsPolicy`` drive."""


def _tuner_config_agrees(agent: Agent, config: SinsConfig) -> None:
    mine = agent.config
    for part in ("params", "ranges", "cbr", "momentum"):
        if getattr(mine, part) != getattr(config, part):
            raise ValueError(
                f"config.{part} differs from the {type(agent).__name__}'s own; build the "
                f"{type(agent).__name__} with this config (the trial, robot and navigator "
                "parts may differ)"
            )


def run_trials(
    world: World | str | Path,
    agent: Agent,
    *,
    trials: int = 1,
    seed: int = 0,
    config: SinsConfig | None = None,
    body: BodyFactory | None = None,
) -> list[TrialRow]:
    """Run trials of one learner (or fixed gains) in one world, learning across them.

    The loop of ``sins run``: trial ``k`` has experience ``agent.experience + k`` and a
    random stream spawned from ``seed`` and that experience, so a learner continued from
    a saved library runs the trial it would have run had it never stopped.

    Parameters
    ----------
    world : World, str or Path
        The world, or its file.
    agent : Learner, FixedGains or Momentum
        Carried through the trials; a :class:`Learner` keeps learning in place.
    trials : int, default 1
        How many trials, at least 1.
    seed : int, default 0
        Root random seed, at least 0.
    config : Config, optional
        The run's configuration; defaults to the agent's. Its ``trial`` (time limit, goal
        tolerance), ``robot`` and ``navigator`` parts may differ from the agent's; its
        ``params``, ``ranges`` and ``cbr`` must not.
    body : callable, optional
        Makes each trial's body from the trial's body random stream
        (:data:`sins.agent.trials.BodyFactory`), for a real robot or a wrapped simulator;
        defaults to a fresh simulated robot at ``world.start``.

    Returns
    -------
    list of TrialRow
        One row per trial, in order: ``time`` (s; the time limit when not reached),
        ``reached``, ``collisions``, ``experience`` and the other ``trials.csv`` columns.
        ``pandas.DataFrame(rows)`` is the trials table :func:`analyze` takes.

    Raises
    ------
    InputError
        The world file is bad, or the robot does not fit at the start.
    ValueError
        ``trials`` or ``seed`` out of range, or ``config`` disagrees with the agent's.
    """
    if isinstance(world, str | Path):
        world = load_world(world)
    for name, value, least in (("trials", trials, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, Integral) or value < least:
            raise ValueError(f"{name} must be an integer >= {least}, got {value!r}")
    if config is None:
        config = agent.config
    else:
        _tuner_config_agrees(agent, config)
    tuner: Tuner = agent.tuner
    return [
        record.trial_row(config, world, agent.mode)
        for record in iter_trials(
            world,
            config,
            tuner,
            trials=int(trials),
            seed=int(seed),
            experience_start=agent.experience,
            body=body,
        )
    ]


def analyze(
    trials: pd.DataFrame | Sequence[TrialRow], options: AnalysisOptions | None = None
) -> Outcome:
    """The analysis of ``sins analyze`` (paper 5.3–5.7), in memory: no files written.

    Parameters
    ----------
    trials : pandas.DataFrame or sequence of TrialRow
        One row per trial with at least ``experience`` and ``time`` (the columns of
        ``trials.csv``; docs/analysis.md), such as :func:`run_trials`' rows or
        ``pandas.read_csv("out/run/trials.csv")``. Several experience levels are needed.
    options : sins.analysis.AnalysisOptions, optional
        The analysis' knobs (significance level, …).

    Returns
    -------
    sins.analysis.Outcome
        ``tables`` (``coefficients``, ``anova_regression``, ``learning_curve``, …, as
        DataFrames), ``info`` (fit statistics), ``ran`` and ``skipped`` (with reasons) and
        ``notes``; ``sins.analysis.report.write_report(outcome, out_dir)`` writes it.

    Raises
    ------
    InputError
        Trials that cannot be analysed (missing columns, one experience level, a
        constant response), with one line saying what to fix.
    """
    import pandas as pd

    from sins.analysis.data import describe_study
    from sins.analysis.notes import Notes
    from sins.analysis.options import AnalysisOptions
    from sins.analysis.pipeline import run_analysis

    options = options or AnalysisOptions()
    frame = trials if isinstance(trials, pd.DataFrame) else pd.DataFrame(list(trials))
    notes = Notes()
    study = describe_study(frame, Path("trials"), options, notes)
    with notes.capture("analysis"):  # as analyze() does: warnings become notes
        return run_analysis(study, options, notes)
