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
from sins.agent.navigator import Navigator
from sins.agent.params import SchemaParams, denormalise, normalise
from sins.agent.perception import Perceiver
from sins.agent.trial import StaticTuner, TrialResult, TrialRun
from sins.api import Agent
from sins.cbr.outcome import Outcome, outcome_rule
from sins.config import CBRConfig, SinsConfig, load_config
from sins.sim.simbody import SimBody
from sins.sim.world import World, load_world

__all__ = ["NavigationEnv", "SinsPolicy", "interval_rho"]


def interval_rho(perceiver: Perceiver, v_max: float, cbr: CBRConfig) -> float:
    """ρ of the interval ``perceiver`` holds (at least one step), in [0, 1], by the
    outcome rule ``cbr`` chooses (:func:`sins.cbr.outcome.outcome_rule`) for one interval
    judged alone. Rules that remember the trial (``motion: best``, ``stuck_window``) need
    the episode's rule: the environment keeps one and judges every step with it."""
    return outcome_rule(cbr).rho(perceiver, v_max)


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
        ``ranges`` the gains an action maps to, ``cbr`` the interval, the perception and ρ.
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
        self.interval_steps = max(1, round(self.config.cbr.control_interval / self.config.robot.dt))
        """Body steps per environment step (the tuner's interval, in steps)."""
        self._ranges = self.config.ranges.as_array()
        self._diagonal = math.hypot(self.world.width, self.world.height)
        self.action_space = spaces.Box(0.0, 1.0, (4,), np.float64)
        self.observation_space = spaces.Box(
            np.array([0.0, 0.0, 0.0, 0.0, -math.pi, 0.0]),
            np.array([1.0, 1.0, 1.0, 1.0, math.pi, self._diagonal]),
            dtype=np.float64,
        )
        self._gains = StaticTuner(self.config.params.to_params())
        self.body: Body | None = None
        self.interval_percepts: tuple[Percept, ...] = ()
        self.result: TrialResult | None = None
        self._trial: TrialRun | None = None
        self._perceiver: Perceiver | None = None
        self._contacts = 0
        self._contacts0 = 0
        self._outcome: Outcome = outcome_rule(self.config.cbr)

    @property
    def gains(self) -> SchemaParams:
        """The gains the last action set (``config.params`` before the first step)."""
        return self._gains.params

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
            self._gains,
            time_limit=cfg.trial.time_limit,
            goal_tolerance=cfg.trial.goal_tolerance,
            safety_margin=cfg.navigator.safety_margin,
        )
        percept = self._trial.begin(agent_rng)
        self._perceiver = Perceiver(
            cfg.cbr.representation, body.v_max, body.dt, cfg.cbr.obstacle_density_radius
        )
        self._perceiver.reset(percept.pose[:2], self.goal)
        self._perceiver.add(percept, 0)
        observation = self._observation(self._perceiver, percept)
        self._perceiver.reset(percept.pose[:2], self.goal)
        self._contacts = self._contacts0 = percept.contacts
        self._outcome = outcome_rule(cfg.cbr)  # the tuner's rule, with its trial memory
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
        self._gains.params = SchemaParams.from_array(denormalise(unit, self._ranges))
        percepts: list[Percept] = []
        while len(percepts) < self.interval_steps and not trial.done:
            percept = trial.step()
            perceiver.add(percept, percept.contacts - self._contacts)
            self._contacts = percept.contacts
            percepts.append(percept)
        reward = 1.0 - self._outcome.rho(perceiver, trial.body.v_max)
        observation = self._observation(perceiver, percept)
        perceiver.reset(percept.pose[:2], self.goal)
        self.interval_percepts = tuple(percepts)
        terminated = trial.reached
        truncated = trial.done and not trial.reached
        if trial.done:
            self.result = trial.finish()
        return observation, reward, terminated, truncated, self._info(percept)

    def _observation(self, perceiver: Perceiver, percept: Percept) -> NDArray[np.float64]:
        dx, dy = self.goal[0] - percept.pose[0], self.goal[1] - percept.pose[1]
        obs = np.empty(6)
        obs[:4] = perceiver.inputs()
        obs[4] = math.atan2(dy, dx)
        obs[5] = min(math.hypot(dx, dy), self._diagonal)  # odometry may drift outside
        return obs

    def _info(self, percept: Percept) -> dict[str, Any]:
        return {"time": float(percept.time), "collisions": int(percept.contacts - self._contacts0)}


class SinsPolicy:
    """A SINS navigator as the policy of a :class:`NavigationEnv`.

    The agent's tuner sees every body step's percept (:attr:`NavigationEnv.interval_percepts`)
    exactly as in :func:`sins.run_trials` and supplies the gains of each interval; a
    :class:`sins.Learner` keeps learning across episodes. Call :meth:`begin` after each
    ``reset``, :meth:`act` after each ``step`` that did not end the episode, and
    :meth:`end` when it ends.

    Parameters
    ----------
    agent : Learner, FixedGains or Momentum
        Its ``config.ranges`` should be the environment's.
    """

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self._ranges = agent.config.ranges.as_array()

    def begin(self, env: NavigationEnv, rng: np.random.Generator) -> NDArray[np.float64]:
        """Start the agent's trial on ``env``'s new episode; returns the first action.
        ``rng`` is the tuner's random stream (SINS' exploration)."""
        if env.body is None:
            raise RuntimeError("reset the environment first")
        self.agent.tuner.begin_trial(env.goal, env.body, rng)
        return self.act(env)

    def act(self, env: NavigationEnv) -> NDArray[np.float64]:
        """The action for the next interval, after the tuner has seen the last one."""
        params = self.agent.tuner.observe(env.interval_percepts[0])
        for percept in env.interval_percepts[1:]:
            params = self.agent.tuner.observe(percept)
        return normalise(params.as_array(), self._ranges)

    def end(self, reached: bool) -> None:
        """The episode is over (the learner counts a trial of experience)."""
        self.agent.tuner.end_trial(reached)

