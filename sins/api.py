"""The public Python API: what ``sins run`` does, in a notebook, in a few lines.

A thin layer over the library (nothing here computes): worlds and configurations are
loaded by :mod:`sins.sim.world` and :mod:`sins.config`, trials run in
:func:`sins.agent.trials.iter_trials`, the learners are :mod:`sins.learners`' (SINS is
:class:`sins.cbr.learner.SinsLearner`), the library file format is
:mod:`sins.cbr.library`, and the analysis is :func:`sins.analysis.pipeline.run_analysis`::

    import sins
    world = sins.load_world("worlds/clutter15.yaml")
    config = sins.Config()
    learner = sins.make_learner(config)          # SINS: config.learner.kind == "sins"
    records = sins.run_trials(world, learner, trials=5, seed=1)
    learner.library.save("lib.npz")

Everything :mod:`sins` exports is re-exported from here (``sins.__all__``); the rest of
the package is private and may change.
"""

from __future__ import annotations

from collections.abc import Sequence
from numbers import Integral
from pathlib import Path
from typing import TYPE_CHECKING

from sins import learners as _learners
from sins.agent.contract import Learner as AnyLearner
from sins.agent.trials import BodyFactory, TrialRow, iter_trials
from sins.cbr import learner as _sins_learner
from sins.cbr import library as _library
from sins.config import SinsConfig, load_config
from sins.errors import InputError, param
from sins.learners import fixed as _fixed
from sins.momentum import learner as _momentum_learner
from sins.sim import world as _world
from sins.sim.world import World

if TYPE_CHECKING:
    import pandas as pd

    from sins.analysis.options import AnalysisOptions
    from sins.analysis.result import Outcome
    from sins.league import LeagueResult

Config = SinsConfig
"""Everything that shapes a run (frozen; unknown keys refused). ``Config()`` gives the
paper's defaults; see :func:`load_config` for YAML files and shipped presets."""

__all__ = [
    "BodyFactory",
    "CaseLibrary",
    "Config",
    "FixedGains",
    "InputError",
    "Momentum",
    "SinsLearner",
    "TrialRow",
    "World",
    "analyze",
    "compare",
    "import_barn",
    "import_map",
    "load_config",
    "load_world",
    "make_learner",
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


def import_barn(
    world_file: str | Path,
    start: tuple[float, float] | None = None,
    goal: tuple[float, float] | None = None,
    *,
    robot_radius: float | None = None,
    output: str | Path | None = None,
) -> World:
    """Import a BARN Challenge world (a Gazebo ``.world`` file of static cylinders) as a
    world, as ``sins world import FILE.world`` does (see docs/worlds.md, *BARN worlds*).

    Parameters
    ----------
    world_file : str or Path
        The Gazebo world (SDF), e.g. BARN's ``world_1.world``.
    start, goal : (float, float), optional
        In the Gazebo frame (m); default the challenge's, (−2, 3) and (−2, 13).
    robot_radius : float, optional
        The robot the start, goal and path are checked for; defaults to ``Config()``'s
        ``robot.radius``.
    output : str or Path, optional
        A world file to write (atomically); ``meta.generator.source`` is then relative to
        its folder.

    Returns
    -------
    World
        ``kind == "barn"``: one circular obstacle per cylinder; world coordinates are
        Gazebo coordinates less ``world.generator["offset"]``; ``world.generator`` also
        holds the protocol's ``goal_tolerance`` (1 m), ``time_limit`` (100 s) and the
        world's ``optimal_time`` (s; ``None`` off the protocol), for
        ``sins.maps.barn_metric.barn_score``.

    Raises
    ------
    InputError
        A missing, oversized or malformed file (not XML, truncated, a DTD or entity), a
        world without cylinders, a model sins cannot represent, a non-finite or absurd
        pose or radius, too many models, a start or goal without room for the robot, or
        no path between them (one line each; nothing written).
    """
    from sins.maps.barn import import_barn as _import

    radius = SinsConfig().robot.radius if robot_radius is None else robot_radius
    return _import(world_file, start, goal, robot_radius=radius, output=output)


CaseLibrary = _library.CaseLibrary
"""A SINS case library: the cases a :class:`SinsLearner` learns, and their versioned,
byte-stable ``.npz`` file (``CaseLibrary.load(path, config)``, ``library.save(path)``,
``CaseLibrary.empty(config)``). Libraries are mutable: a learner changes the one it is
given, in place, trial by trial."""

SinsLearner = _sins_learner.SinsLearner
"""SINS: the reactive navigator with its four gains tuned on-line by continuous
case-based reasoning (paper Algorithm 1): ``SinsLearner(config, library=None)``, from
``library`` (learnt in place; it must have the shape ``config.learner`` gives) or an
empty one; ``.library``, ``.experience``."""

Momentum = _momentum_learner.MomentumLearner
"""Learning Momentum (Clark, Arkin & Ram 1992; Lee & Arkin 2001): the gains move every
control interval by the situation the robot is in (:mod:`sins.momentum`); it keeps
nothing between trials but the dead ends, and every trial starts from ``config.params``.
``Momentum(config)``."""

FixedGains = _fixed.FixedGains
"""The non-learning navigator: the motor schemas at ``config.params`` every step.
``FixedGains(config=None)``."""


def make_learner(
    config: SinsConfig | None = None, library: CaseLibrary | None = None
) -> AnyLearner:
    """The learner ``config.learner`` names (``kind: sins``, ``momentum``, ``fixed``, or
    any registered learner; :mod:`sins.learners`), new, or from ``library`` (SINS).

    Raises
    ------
    InputError
        A library for a learner that keeps none, or shaped otherwise than ``config``.
    """
    config = config if config is not None else SinsConfig()
    if library is not None and not _learners.entry(config.learner.kind).persists:
        raise InputError(
            f"{_learners.entry(config.learner.kind).label} keeps no case library: drop "
            f"{param('library')}"
        )
    return _learners.make_learner(config, library)


Agent = AnyLearner
"""Whatever :func:`run_trials` and ``sins.gym.SinsPolicy`` drive: any learner
(:class:`sins.learners.Learner`)."""

Learner = SinsLearner
"""SINS' learner under its name before the learner contract (``sins.Learner``: deprecated,
use :data:`SinsLearner`)."""


def _learner_config_agrees(agent: AnyLearner, config: SinsConfig) -> None:
    """The run's ``config`` may differ from the learner's own in its trial, robot and
    navigator, not in what shaped the learner (its gains, their ranges, and its settings
    when ``config`` names the same learner)."""
    mine = getattr(agent, "config", None)
    if not isinstance(mine, SinsConfig):
        return
    parts = ["params", "ranges"] + (["learner"] if config.learner.kind == agent.kind else [])
    for part in parts:
        if getattr(mine, part) != getattr(config, part):
            name = type(agent).__name__
            raise ValueError(
                f"config.{part} differs from the {name}'s own; build the {name} with this "
                "config (the trial, robot and navigator parts may differ)"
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
    agent : Learner
        Any learner (:class:`SinsLearner`, :class:`Momentum`, :class:`FixedGains`,
        :func:`make_learner`), carried through the trials; SINS keeps learning in place.
    trials : int, default 1
        How many trials, at least 1.
    seed : int, default 0
        Root random seed, at least 0.
    config : Config, optional
        The run's configuration; defaults to the agent's. Its ``trial`` (time limit, goal
        tolerance), ``robot`` and ``navigator`` parts may differ from the agent's; its
        ``params``, ``ranges`` and ``learner`` must not.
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
        The world file is bad, or the simulated robot (no ``body``) does not fit at the
        start or cannot pass from the start to the goal.
    ValueError
        ``trials`` or ``seed`` out of range, or ``config`` disagrees with the agent's.
    """
    if isinstance(world, str | Path):
        world = load_world(world)
    for name, value, least in (("trials", trials, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, Integral) or value < least:
            raise ValueError(f"{name} must be an integer >= {least}, got {value!r}")
    if config is None:
        config = getattr(agent, "config", None) or SinsConfig()
    else:
        _learner_config_agrees(agent, config)
    if body is None:
        from sins.sim.generate import check_passable

        check_passable(world, config.robot.radius, config.trial.goal_tolerance)
    return [
        record.trial_row(config, world, agent.kind)
        for record in iter_trials(
            world,
            config,
            agent,
            trials=int(trials),
            seed=int(seed),
            experience_start=agent.experience,
            body=body,
        )
    ]


def compare(
    suite: str | Path,
    out: str | Path,
    *,
    quick: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
) -> LeagueResult:
    """The league of ``sins compare`` (docs/league.md): every arm of the suite file
    ``suite`` on every family's judging worlds (after the family's offline searches, with
    a ``headroom`` section), each against the reference, written to ``out``
    (``league.csv``, ``report.md``, the figures). Resumable: the same call continues an
    interrupted league. ``workers``, ``scheduler`` and ``batch`` change no number.

    Returns
    -------
    sins.league.LeagueResult
        ``table`` (``league.csv`` as a DataFrame), ``trials`` (every trial, with ``family``
        and ``arm``), ``trials_run`` (by this call) and ``files``.

    Raises
    ------
    InputError
        A bad suite file (nothing written), or ``out`` holding another league.
    """
    from sins.league import run_compare

    return run_compare(Path(suite), Path(out), quick=quick, workers=workers,
                       scheduler=scheduler, batch=batch)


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
