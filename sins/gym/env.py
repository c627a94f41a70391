"""``sins/Navigation-v0``, one environment: :class:`NavigationEnv` and :class:`SinsPolicy`
(see :mod:`sins.gym`)."""


from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from sins.agent.body import Body, Percept
from sins.agent.contract import IntervalSpec, Learner, ScoredLearner, end_trial
from sins.agent.intervals import IntervalBook
from sins.agent.navigator import Navigator
from sins.agent.params import SchemaParams, denormalise, normalise
from sins.agent.perception import Perceiver
from sins.agent.trial import TrialResult, TrialRun
from sins.cbr.outcome import Outcome, outcome_rule
from sins.cbr.settings import SinsSettings
from sins.config import SinsConfig, load_config
from sins.learners.fixed import FixedGains
from sins.sim.simbody import SimBody
from sins.sim.world import World, load_world

__all__ = ["NavigationEnv", "SinsPolicy", "interval_rho", "task_settings"]


def task_settings(config: SinsConfig) -> SinsSettings:
    """The SINS settings that define the task of ``config`` (the interval, the
    perception inputs and ρ): ``config.learner`` when it is SINS', else SINS' defaults
    (the environment's agent is its policy, not the configuration's learner)."""
    settings = config.learner
    return settings if isinstance(settings, SinsSettings) else SinsSettings()


def task_intervals(settings: SinsSettings) -> IntervalSpec:
    """What one environment step perceives: SINS' control interval and inputs."""
    return IntervalSpec(
        settings.control_interval, settings.representation, settings.obstacle_density_radius
    )


def goal_bearing_distance(
    goal: NDArray[np.float64], pose: NDArray[np.float64], diagonal: float
) -> NDArray[np.float64]:
    """The last two observations ``(B, 2)`` of robots at odometry ``pose`` ``(B, ≥2)``
    (m) towards ``goal`` ``(2,)``: the goal's bearing (rad) and distance (m, at most
    ``diagonal``, the world's). Python's ``math`` on each robot's floats, in the single
    and the vector env alike: numpy's vectorised ``arctan2`` may take a SIMD path with
    other roundings, and ``math.hypot`` is not the C library's ``hypot``."""
    dx = (goal[0] - pose[:, 0]).tolist()
    dy = (goal[1] - pose[:, 1]).tolist()
    out = np.empty((len(dx), 2))
    out[:, 0] = list(map(math.atan2, dy, dx))
    out[:, 1] = list(map(math.hypot, dx, dy))
    np.minimum(out[:, 1], diagonal, out=out[:, 1])  # odometry may drift outside
    return out


def interval_rho(perceiver: Perceiver, v_max: float, settings: SinsSettings) -> float:
    """ρ of the interval ``perceiver`` holds (at least one step), in [0, 1], by the
    outcome rule ``settings`` choose (:func:`sins.cbr.outcome.outcome_rule`) for one
    interval judged alone. A rule that remembers the trial (``stuck_window``) needs the
    episode's rule: the environment keeps one and judges every step with it."""
    return outcome_rule(settings).rho(perceiver, v_max)


class NavigationEnv(gymnasium.Env[NDArray[np.float64], NDArray[np.float64]]):
    """Drive the simulated robot from the world's start to its goal by choosing the four
    schema gains every control interval (see the module docstring for the spaces).

    Parameters
    ----------
    world : World, str or Path
        The world, or its file (``"worlds/clutter15.yaml"``).
    config : Config, str or Path, optional
        The configuration, a YAML file or a shipped preset name (:func:`sins.load_config`);
        defaults to ``Config()``. ``trial`` sets the time limit and goal tolerance,
        ``ranges`` the gains an action maps to, SINS' settings the interval, the
        perception and ρ (:func:`task_settings`).
    render_mode : None
        The only mode: the environment does not render.

    Attributes
    ----------
    body : Body or None
        The episode's robot (after :meth:`reset`).
    goal : ndarray, shape (2,)
        The goal, metres.
    interval_percepts : tuple of Percept
        Every body step's percept of the last interval (the first percept after
        :meth:`reset`): what a policy working at the robot's rate, like SINS, perceives.
    result : TrialResult or None
        The finished episode as a trial (time, collisions, path), once it has ended.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)

    def __init__(
        self,
        world: World | str | Path,
        config: SinsConfig | str | Path | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: sins/Navigation-v0 does not render")
        self.render_mode = render_mode
        self.world = world if isinstance(world, World) else load_world(Path(world))
        self.config = config if isinstance(config, SinsConfig) else load_config(config)
        self.goal = np.asarray(self.world.goal, dtype=np.float64)
        self.task = task_settings(self.config)
        """The SINS settings that define the task (:func:`task_settings`)."""
        self._spec = task_intervals(self.task)
        self.interval_steps = self._spec.steps(self.config.robot.dt)
        """Body steps per environment step (SINS' control interval, in steps)."""
        self._ranges = self.config.ranges.as_array()
        self._diagonal = math.hypot(self.world.width, self.world.height)
        self.action_space = spaces.Box(0.0, 1.0, (4,), np.float64)
        self.observation_space = spaces.Box(
            np.array([0.0, 0.0, 0.0, 0.0, -math.pi, 0.0]),
            np.array([1.0, 1.0, 1.0, 1.0, math.pi, self._diagonal]),
            dtype=np.float64,
        )
        self._fixed = FixedGains(self.config)
        """The trial's learner: the gains stay where :meth:`step` sets them."""
        self._params = self._fixed.params
        self.body: Body | None = None
        self.interval_percepts: tuple[Percept, ...] = ()
        self.result: TrialResult | None = None
        self._trial: TrialRun | None = None
        self._book = IntervalBook(1)
        self._perceiver: Perceiver | None = None
        self._contacts0 = 0
        self._outcome: Outcome = outcome_rule(self.task)
        """The learner's rule, with its episode's memory."""

    @property
    def gains(self) -> SchemaParams:
        """The gains the last action set (``config.params`` before the first step)."""
        return self._params

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """A new episode: the robot at the world's start, the body and navigator streams
        spawned from the seed as :func:`sins.agent.trials.run_one_trial` spawns them from
        its ``rng`` (same seed ⇒ same episode for the same actions). The observation
        holds the first percept's inputs (no motion yet)."""
        super().reset(seed=seed)
        cfg = self.config
        body_rng, agent_rng = self.np_random.spawn(2)
        body = SimBody(self.world, cfg.robot, body_rng)
        self.body = body
        self._trial = TrialRun(
            body,
            self.goal,
            Navigator(cfg.navigator, body.v_max, agent_rng, dt=body.dt),
            self._fixed,
            time_limit=cfg.trial.time_limit,
            goal_tolerance=cfg.trial.goal_tolerance,
            safety_margin=cfg.navigator.safety_margin,
        )
        percept = self._trial.begin(agent_rng)
        self._params = self._fixed.params
        perceiver = self._book.begin(
            0, self._spec, body.v_max, body.dt, percept, self.goal, counted=True
        )
        self._perceiver = perceiver
        perceiver.add(percept, 0)
        observation = self._observation(perceiver, percept)
        perceiver.reset(percept.pose[:2], self.goal)
        self._contacts0 = percept.contacts
        self._outcome.begin_trial(percept.pose[:2].copy(), self.goal)
        self.interval_percepts = (percept,)
        self.result = None
        return observation, self._info(percept)

    def step(
        self, action: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """Hold the gains ``action`` for one control interval (fewer steps when the
        episode ends inside it); return its observation and reward 1 − ρ."""
        trial, perceiver = self._trial, self._perceiver
        if trial is None or perceiver is None or trial.done:
            raise RuntimeError("the episode is over (or has not begun): call reset()")
        unit = np.clip(np.asarray(action, dtype=np.float64).reshape(4), 0.0, 1.0)
        self._params = trial.params = SchemaParams.from_array(denormalise(unit, self._ranges))
        percepts: list[Percept] = []
        while not trial.done:
            percept = trial.step()
            percepts.append(percept)
            if self._book.step_one(percept):  # the interval is over
                break
        reward = 1.0 - self._outcome.rho(perceiver, trial.body.v_max)
        observation = self._observation(perceiver, percept)
        self._book.close(0, percept)
        self.interval_percepts = tuple(percepts)
        terminated = trial.reached
        truncated = trial.done and not trial.reached
        if trial.done:
            self.result = trial.finish()
        return observation, reward, terminated, truncated, self._info(percept)

    def _observation(self, perceiver: Perceiver, percept: Percept) -> NDArray[np.float64]:
        obs = np.empty(6)
        perceiver.inputs(obs[:4])
        obs[4:] = goal_bearing_distance(self.goal, percept.pose[None], self._diagonal)[0]
        return obs

    def _info(self, percept: Percept) -> dict[str, Any]:
        return {"time": float(percept.time), "collisions": int(percept.contacts - self._contacts0)}


class SinsPolicy:
    """A learner as the policy of a :class:`NavigationEnv`.

    The learner gets every body step's percept (:attr:`NavigationEnv.interval_percepts`)
    through the trial loop's own interval bookkeeping
    (:class:`~sins.agent.intervals.IntervalBook`), exactly as in :func:`sins.run_trials`,
    and supplies the gains of each interval; SINS keeps learning across episodes. Call
    :meth:`begin` after each ``reset``, :meth:`act` after each ``step`` that did not end
    the episode, and :meth:`end` when it ends.

    Parameters
    ----------
    agent : Learner
        Any :class:`sins.learners.Learner` (``sins.SinsLearner``, ``sins.Momentum``,
        ``sins.FixedGains``, :func:`sins.make_learner`); its ``config.ranges`` (the
        environment's when it has no ``config``) normalise its gains into actions.
    """

    def __init__(self, agent: Learner) -> None:
        self.agent = agent
        self._book = IntervalBook(1)
        self._interval: Perceiver | None = None
        self._params = SchemaParams()
        self._ranges: NDArray[np.float64] | None = None

    def begin(self, env: NavigationEnv, rng: np.random.Generator) -> NDArray[np.float64]:
        """Start the agent's trial on ``env``'s new episode; returns the first action.
        ``rng`` is the learner's random stream (SINS' exploration)."""
        if env.body is None:
            raise RuntimeError("reset the environment first")
        config = getattr(self.agent, "config", None)
        self._ranges = (config if isinstance(config, SinsConfig) else env.config).ranges.as_array()
        start = env.interval_percepts[0]
        self._params = self.agent.begin_trial(env.goal, start, env.body.v_max, rng)
        spec = self.agent.intervals
        self._interval = (
            None
            if spec is None
            else self._book.begin(0, spec, env.body.v_max, env.body.dt, start, env.goal)
        )
        return self.act(env)

    def act(self, env: NavigationEnv) -> NDArray[np.float64]:
        """The action for the next interval, after the learner has seen the last one."""
        interval = self._interval
        if interval is not None:
            for percept in env.interval_percepts:
                if self._book.step_one(percept):
                    self._params = self.agent.end_interval(interval, percept)
                    self._book.close(0, percept)
        assert self._ranges is not None, "begin() first"
        return normalise(self._params.as_array(), self._ranges)

    def end(self, reached: bool, time: float | None = None) -> None:
        """The episode is over (the learner counts a trial of experience). ``time`` is
        its length (s: the last step's ``info["time"]``), required by a learner that
        learns from it (:class:`~sins.agent.contract.ScoredLearner`: a tuner)."""
        if time is None:
            if isinstance(self.agent, ScoredLearner):
                raise ValueError(f"end(): a {self.agent.kind} learner needs the episode's time")
            self.agent.end_trial(reached)
        else:
            end_trial(self.agent, reached, time)
        self._book.end(0)
        self._interval = None
