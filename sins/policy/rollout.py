"""Episodes of candidate policies in ``sins/Navigation-v0``'s native vector env: the
search's only contact with the simulator.

One :class:`~sins.gym.vector.NavigationVectorEnv` per world holds every episode of a
generation in that world — candidate ``c``'s episode ``e`` is env ``c · E + e`` — so a
generation is one batched rollout per world, in this process. Every candidate runs the
same episode seeds (common random numbers: candidates are ranked on the same episodes),
and each env's numbers do not depend on the others in its batch (the vector env's
promise), so a candidate's times do not depend on the population beside it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.config import SinsConfig
from sins.errors import InputError
from sins.policy.linear import J, linear_units
from sins.sim.world import World


@dataclass(frozen=True)
class Episodes:
    """What the episodes of ``C`` candidates in ``W`` worlds, ``E`` each, measured."""

    times: NDArray[np.float64]
    """``(C, W, E)`` seconds of simulated time to the goal; the time limit when not reached."""
    reached: NDArray[np.bool_]
    """``(C, W, E)`` whether the goal was reached."""

    @property
    def mean_times(self) -> NDArray[np.float64]:
        """``(C,)`` each candidate's mean time over its episodes (the search's objective)."""
        return self.times.reshape(self.times.shape[0], -1).mean(axis=1)


def vector_env_class() -> Any:
    """:class:`sins.gym.vector.NavigationVectorEnv` (Gymnasium is an optional dependency:
    without it, one line saying how to install it)."""
    try:
        from sins.gym.vector import NavigationVectorEnv
    except ImportError as err:
        raise InputError(
            f"the policy search runs on sins/Navigation-v0's vector env, which needs "
            f"Gymnasium ({err}): pip install 'sins[gym]'"
        ) from None
    return NavigationVectorEnv


class Rollouts:
    """The vector envs of ``worlds`` under ``config`` (its robot, navigator, trial and
    ranges; the task is SINS' interval and inputs, :func:`sins.gym.env.task_settings`),
    made on first use for each batch size and kept: call :meth:`close` when done."""

    def __init__(self, worlds: Sequence[World], config: SinsConfig) -> None:
        self.worlds = list(worlds)
        self.config = config
        self._envs: dict[tuple[int, int], Any] = {}

    def run(
        self,
        weights: NDArray[np.float64],
        bias: NDArray[np.float64],
        seeds: NDArray[np.uint64],
    ) -> Episodes:
        """The episodes of ``C`` candidates ``weights`` ``(C, K, J)``, ``bias`` ``(C, K)``:
        in world ``w``, episode ``e`` of every candidate is reset with ``seeds[w, e]``
        (``seeds`` ``(W, E)``)."""
        n_candidates, n_episodes = weights.shape[0], seeds.shape[1]
        times = np.zeros((n_candidates, len(self.worlds), n_episodes))
        reached = np.zeros(times.shape, dtype=np.bool_)
        rows_w = np.repeat(weights, n_episodes, axis=0)
        rows_b = np.repeat(bias, n_episodes, axis=0)
        for w in range(len(self.worlds)):
            env = self._env(w, n_candidates * n_episodes)
            row_seeds = [int(s) for s in np.tile(seeds[w], n_candidates)]
            t, r = _episodes(env, rows_w, rows_b, row_seeds)
            times[:, w] = t.reshape(n_candidates, n_episodes)
            reached[:, w] = r.reshape(n_candidates, n_episodes)
        return Episodes(times, reached)

    def _env(self, world: int, size: int) -> Any:
        key = (world, size)
        if key not in self._envs:
            self._envs[key] = vector_env_class()(size, self.worlds[world], self.config)
        return self._envs[key]

    def close(self) -> None:
        """Close every env."""
        for env in self._envs.values():
            env.close()
        self._envs.clear()

    def __enter__(self) -> Rollouts:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _episodes(
    env: Any, weights: NDArray[np.float64], bias: NDArray[np.float64], seeds: list[int]
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """One episode of each env of ``env``, row ``i`` σ(W_i·x + b_i) on its observations'
    perception inputs and reset with ``seeds[i]``: the times and whether each reached
    the goal. An env whose episode is over runs on (the vector env resets it) until
    every one is, its next episodes ignored."""
    n = len(seeds)
    obs, _ = env.reset(seed=seeds)
    done = np.zeros(n, dtype=np.bool_)
    times = np.zeros(n)
    reached = np.zeros(n, dtype=np.bool_)
    while not done.all():
        obs, _, terminated, truncated, _ = env.step(linear_units(weights, bias, obs[:, :J]))
        ended = (terminated | truncated) & ~done
        for i in np.flatnonzero(ended).tolist():
            times[i] = env.results[i].time
        reached[ended] = terminated[ended]
        done |= ended
    return times, reached
