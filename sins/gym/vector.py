"""``sins/Navigation-v0`` as a native Gymnasium vector environment on the batched engine.

``gymnasium.make_vec("sins/Navigation-v0", num_envs=N, vectorization_mode="vector_entry_point",
world=..., config=...)`` returns a :class:`NavigationVectorEnv`: ``N`` copies of
:class:`sins.gym.NavigationEnv` (same spaces, steps, rewards, observations, infos)
whose robots advance together, one lane each of one :class:`~sins.engine.lanes.Lanes`
(one pymunk space, one sonar call, one schema kernel call per body step for all of them).
Their perception inputs are rows of one
:class:`~sins.agent.perception.PerceptionBatch`, a body step of every running env one
compiled call (high-level representation; the low-level one adds per env). It is also
what ``make_vec`` gives without a ``vectorization_mode``; ``"sync"`` still gives
Gymnasium's ``SyncVectorEnv`` of single envs.

The intervals that end at one body step are judged in one call of the envs' outcome
rule (each env's episode memory a row of it, :mod:`sins.cbr.outcome`), their inputs
read in one call of the perception batch, and their next intervals begun in one more:
the single env's code, which is the same calls for a batch of one, not a copy of it.

Env ``i`` reset with seed ``s`` gives the numbers a single ``NavigationEnv`` reset with
``s`` gives for the same actions, bit for bit, whatever the other envs do: the engine's
lanes are independent and run the scalar path's kernels. ``reset(seed=s)`` seeds env
``i`` with ``s + i``, as Gymnasium's ``SyncVectorEnv`` does.

Autoreset is Gymnasium's default, ``AutoresetMode.NEXT_STEP``: the step after an env's
episode ends (terminated or truncated) resets that env — unseeded, its own random
stream going on, as ``env.reset()`` — ignores its action and returns its first
observation with reward 0 and both flags false.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from sins.agent.intervals import IntervalBook
from sins.agent.params import denormalise
from sins.agent.streams import seeded_stream
from sins.agent.trial import TrialResult
from sins.cbr.outcome import outcome_rule
from sins.config import SinsConfig, load_config
from sins.engine.lanes import Lanes
from sins.gym.env import goal_bearing_distance, task_intervals, task_settings
from sins.learners.fixed import FixedGains
from sins.sim.fleet import MAX_FLEET
from sins.sim.world import World, load_world

__all__ = ["NavigationVectorEnv"]

Obs = NDArray[np.float64]


def _is_seed(value: object) -> bool:
    """A seed Gymnasium's ``seeding.np_random`` takes: a whole number ≥ 0 (not a bool)."""
    return isinstance(value, int | np.integer) and not isinstance(value, bool) and bool(value >= 0)


class NavigationVectorEnv(gymnasium.vector.VectorEnv[Obs, Obs, NDArray[Any]]):
    """``num_envs`` :class:`sins.gym.NavigationEnv` episodes at once in ``world``.

    Parameters
    ----------
    num_envs : int
        How many envs, 1..:data:`sins.sim.fleet.MAX_FLEET`.
    world, config, render_mode
        As :class:`sins.gym.NavigationEnv` (one world and configuration for all envs).

    Spaces: ``single_action_space`` ``Box(0, 1, (4,))`` and ``single_observation_space``
    ``(6,)`` are the single env's; ``action_space`` and ``observation_space`` batch them
    to ``(num_envs, 4)`` and ``(num_envs, 6)``. ``step`` returns rewards ``(num_envs,)``
    float64, terminated and truncated ``(num_envs,)`` bool, and infos in Gymnasium's
    vector form: ``time`` (float64) and ``collisions`` (int64) arrays with their
    ``_time`` and ``_collisions`` masks.

    Attributes
    ----------
    results : list of TrialResult or None
        Each env's last finished episode as a trial (``None`` until one has ended).
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 (gymnasium's convention)
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int,
        world: World | str | Path,
        config: SinsConfig | str | Path | None = None,
        render_mode: str | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise ValueError(f"num_envs must be an integer, not {num_envs!r}")
        if not 1 <= num_envs <= MAX_FLEET:
            raise ValueError(f"num_envs must be in 1..{MAX_FLEET} (sins.sim.fleet.MAX_FLEET), "
                             f"not {num_envs}")
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: sins/Navigation-v0 does not render")
        self.num_envs = n = int(num_envs)
        self.render_mode = render_mode
        self.world = world if isinstance(world, World) else load_world(Path(world))
        self.config = cfg = config if isinstance(config, SinsConfig) else load_config(config)
        self.goal = np.asarray(self.world.goal, dtype=np.float64)
        self.task = task_settings(cfg)
        """The SINS settings that define the task (:func:`sins.gym.env.task_settings`)."""
        self._spec = task_intervals(self.task)
        self.interval_steps = self._spec.steps(cfg.robot.dt)
        """Body steps per environment step (SINS' control interval, in steps)."""
        self._ranges = cfg.ranges.as_array()
        self._diagonal = math.hypot(self.world.width, self.world.height)
        self.single_action_space = spaces.Box(0.0, 1.0, (4,), np.float64)
        self.single_observation_space = spaces.Box(
            np.array([0.0, 0.0, 0.0, 0.0, -math.pi, 0.0]),
            np.array([1.0, 1.0, 1.0, 1.0, math.pi, self._diagonal]),
            dtype=np.float64,
        )
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)

        self._lanes: Lanes | None = Lanes(self.world, cfg.robot, cfg.navigator, n)
        self._book = IntervalBook(n)
        """Every env's control interval: the trial loop's bookkeeping, one row per env."""
        self._fixed = FixedGains(cfg)
        """Every lane's learner: its gains stay where :meth:`step` sets them."""
        self._outcome = outcome_rule(self.task, n)
        """Every env's outcome rule (the learner's), its episode's memory in the env's row."""
        self._rho = np.zeros(n)
        self._inputs = np.zeros((n, 4))
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._seeds: list[int | None] = [None] * n
        self._contacts0 = np.zeros(n, dtype=np.int64)
        self._started = np.zeros(n, dtype=np.bool_)
        self._autoreset = np.zeros(n, dtype=np.bool_)
        self._obs = np.zeros((n, 6))
        self.results: list[TrialResult | None] = [None] * n

    # ---------------------------------------------------------------- reset

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Obs, dict[str, Any]]:
        """New episodes. ``seed``: ``None`` (each env keeps its stream, or draws a fresh
        one), an int ``s`` (env ``i`` gets ``s + i``) or a list of ``num_envs`` ints or
        ``None``. ``options["reset_mask"]`` (bool ``(num_envs,)``, as ``SyncVectorEnv``)
        resets only those envs; the others keep their state and last observation and
        get no info. Returns the observations ``(num_envs, 6)`` and the infos."""
        n = self.num_envs
        seeds = self._seed_list(seed)
        mask = np.ones(n, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            mask = self._reset_mask(options["reset_mask"])
        lanes = self._live_lanes()
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask).tolist():
            if lanes.live[i]:
                lanes.finish(i)  # an episode cut short: its result is not kept
            self._begin(i, seeds[i], infos)
        self._autoreset[mask] = False
        return self._obs.copy(), infos

    def _seed_list(self, seed: int | list[int | None] | None) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if _is_seed(seed):
            return [int(seed) + i for i in range(n)]  # type: ignore[arg-type]
        if isinstance(seed, list | tuple):
            if len(seed) != n:
                raise ValueError(f"seed: a list of {n} seeds (num_envs), not {len(seed)}")
            bad = [s for s in seed if s is not None and not _is_seed(s)]
            if bad:
                raise ValueError(f"seed: {bad[0]!r} is not a whole number ≥ 0 or None")
            return [None if s is None else int(s) for s in seed]
        raise ValueError(f"seed must be None, a whole number ≥ 0 or a list of {n}, not {seed!r}")

    def _reset_mask(self, mask: object) -> NDArray[np.bool_]:
        n = self.num_envs
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
        if not mask.any():
            raise ValueError("options['reset_mask'] resets no env")
        return mask

    def _begin(self, i: int, seed: int | None, infos: dict[str, Any]) -> None:
        """What ``NavigationEnv.reset(seed=seed)`` does, in lane ``i``."""
        if seed is not None or self._rngs[i] is None:
            # seeding.np_random(seed)'s stream, built when first drawn from: an episode
            # spawns four and, with fixed gains and an ideal robot, draws from one
            self._rngs[i], self._seeds[i] = seeded_stream(seed)
        rng = self._rngs[i]
        assert rng is not None
        lanes = self._live_lanes()
        cfg = self.config
        body_rng, agent_rng = rng.spawn(2)
        percept = lanes.begin(
            i,
            self._fixed,
            body_rng,
            agent_rng,
            time_limit=cfg.trial.time_limit,
            goal_tolerance=cfg.trial.goal_tolerance,
            safety_margin=cfg.navigator.safety_margin,
        )
        book = self._book
        perceiver = book.begin(
            i, self._spec, cfg.robot.v_max, cfg.robot.dt, percept, self.goal, counted=True
        )
        perceiver.add(percept, 0)
        perceiver.inputs(self._obs[i, :4])
        self._obs[i, 4:] = goal_bearing_distance(self.goal, percept.pose[None], self._diagonal)[0]
        perceiver.reset(percept.pose[:2], self.goal)
        self._contacts0[i] = percept.contacts
        self._outcome.begin_trial(percept.pose[:2].copy(), self.goal, i)
        self._started[i] = True
        self._add_infos(infos, np.array([i]))

    # ---------------------------------------------------------------- step

    def step(
        self, actions: NDArray[np.float64]
    ) -> tuple[Obs, NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        """Hold each env's gains ``actions[i]`` (normalised, clipped to [0, 1]) for one
        control interval, fewer body steps for an env whose episode ends inside it; an
        env whose episode ended at the last step is reset instead (its action ignored).
        Returns observations ``(num_envs, 6)``, rewards 1 − ρ, terminated, truncated
        and infos."""
        n = self.num_envs
        lanes = self._live_lanes()
        if not self._started.all():
            raise RuntimeError("call reset() before step()")
        units = self._check_actions(actions)
        stepping = ~self._autoreset
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=np.bool_)
        truncated = np.zeros(n, dtype=np.bool_)
        infos: dict[str, Any] = {}
        # Lanes.set_gains for every stepping lane at once (the same float64 values).
        gains = denormalise(units[stepping], self._ranges)
        lanes.gains[stepping] = gains[:, :3]
        lanes.persistence[stepping] = gains[:, 3]
        pending = stepping & lanes.live
        """The envs whose interval is still open (the lanes ``Lanes.step`` advances)."""
        still_open = int(np.count_nonzero(pending))
        fleet = lanes.fleet
        while still_open:
            ended = lanes.step()
            due = self._book.step(lanes.live, fleet.odometry, lanes.ranges, fleet.contacts,
                                  lanes.percept)
            closing = np.union1d(due, ended).astype(np.intp) if ended.size else due
            if closing.size:
                self._end_intervals(closing, rewards, infos)
                still_open -= int(np.count_nonzero(pending[closing]))
                pending[closing] = False
            if ended.size:
                terminated[ended] = lanes.reached[ended]
                truncated[ended] = ~lanes.reached[ended]
                for i in ended.tolist():
                    self.results[i] = lanes.finish(i)
                    self._book.end(i)
        for i in np.flatnonzero(self._autoreset).tolist():
            self._begin(i, None, infos)
        self._autoreset = terminated | truncated
        return self._obs.copy(), rewards, terminated, truncated, infos

    def _check_actions(self, actions: NDArray[np.float64]) -> NDArray[np.float64]:
        shape = (self.num_envs, 4)
        try:
            units = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"actions must be a float array of shape {shape}: {exc}") from None
        if units.shape != shape:
            raise ValueError(f"actions have shape {units.shape}, expected {shape} "
                             "(num_envs, 4 gains)")
        bad = ~np.isfinite(units).all(axis=1)
        if bad.any():
            raise ValueError(f"actions of envs {np.flatnonzero(bad).tolist()[:10]} are not finite")
        return np.clip(units, 0.0, 1.0)

    def _end_intervals(
        self, rows: NDArray[np.intp], rewards: NDArray[np.float64], infos: dict[str, Any]
    ) -> None:
        """The interval of each env in ``rows`` is over (its last step taken): its
        reward, observation and info, and a new interval begins where it stands. The
        envs' rule and inputs, each a batched call over the rows (the single env's code
        for a batch of one)."""
        lanes = self._live_lanes()
        book = self._book
        robot = lanes.robot
        rho = self._rho[: rows.size]
        self._outcome.judge(book.perception, rows, rows, robot.v_max, robot.dt, rho)
        rewards[rows] = 1.0 - rho
        self._obs[rows, :4] = book.perception.inputs(rows, self._inputs[: rows.size])
        pose = lanes.fleet.odometry[rows]
        self._obs[rows, 4:] = goal_bearing_distance(self.goal, pose, self._diagonal)
        book.close_rows(rows, pose)
        self._add_infos(infos, rows)

    def _add_infos(self, infos: dict[str, Any], rows: NDArray[np.intp]) -> None:
        """The infos of the envs ``rows`` (``NavigationEnv``'s ``time`` and
        ``collisions``) into ``infos`` in Gymnasium's vector form (the arrays and masks
        ``VectorEnv._add_info`` makes of them)."""
        if "time" not in infos:
            n = self.num_envs
            infos["time"] = np.zeros(n, dtype=np.float64)
            infos["_time"] = np.zeros(n, dtype=np.bool_)
            infos["collisions"] = np.zeros(n, dtype=np.int64)
            infos["_collisions"] = np.zeros(n, dtype=np.bool_)
        fleet = self._live_lanes().fleet
        infos["time"][rows] = fleet.steps[rows].astype(np.float64) * self.config.robot.dt
        infos["collisions"][rows] = fleet.contacts[rows] - self._contacts0[rows]
        infos["_time"][rows] = infos["_collisions"][rows] = True

    # ---------------------------------------------------------------- misc

    @property
    def seeds(self) -> tuple[int | None, ...]:
        """Each env's seed (``None`` before its first reset)."""
        return tuple(self._seeds)

    def _live_lanes(self) -> Lanes:
        if self._lanes is None:
            raise RuntimeError("the environment is closed")
        return self._lanes

    def close_extras(self, **kwargs: Any) -> None:
        """Take every robot out of the world and drop the engine."""
        lanes = self._lanes
        if lanes is not None:
            for i in range(self.num_envs):
                lanes.clear(i)
        self._lanes = None
