"""A batched rollout of ``sins/Navigation-v0``: many envs stepped at once on the batched engine.

``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` gives the native
vector env (:class:`sins.gym.vector.NavigationVectorEnv`): every env's robot in one
simulated world, stepped together. Envs whose episode ends are reset on their next step
(Gymnasium's next-step autoreset), so the loop never calls ``reset`` after the first::

    python examples/vector_rollout.py --envs 64 --steps 100 --policy random

prints the env steps per CPU second and the episodes finished. Requires
``pip install sins[gym]``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import gymnasium
import numpy as np

import sins
import sins.errors
import sins.gym
from sins.agent.params import normalise
from sins.config import MAX_TIME_LIMIT
from sins.sim.fleet import MAX_FLEET

MAX_STEPS = 100_000
"""Most vector steps one rollout takes."""


@dataclass(frozen=True)
class Rollout:
    """What a rollout did: env steps (``num_envs`` per vector step), the CPU seconds
    they took, episodes finished (and how many of them reached the goal), mean reward."""

    env_steps: int
    cpu_seconds: float
    episodes: int
    reached: int
    mean_reward: float

    @property
    def steps_per_cpu_second(self) -> float:
        return self.env_steps / max(self.cpu_seconds, 1e-9)


def rollout(
    world: str | Path,
    num_envs: int = 64,
    steps: int = 100,
    policy: str = "fixed",
    seed: int = 0,
    config: sins.Config | None = None,
) -> Rollout:
    """``steps`` vector steps of ``num_envs`` envs from ``reset(seed=seed)`` (env ``i``
    seeded ``seed + i``) with ``policy``: ``"fixed"`` (``config.params`` every interval)
    or ``"random"`` (uniform gains, from a stream seeded by ``seed``)."""
    if policy not in ("fixed", "random"):
        raise ValueError(f"policy must be 'fixed' or 'random', not {policy!r}")
    config = config if config is not None else sins.Config()
    env = gymnasium.make_vec(
        sins.gym.ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point",
        world=world, config=config,
    )
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
    fixed = normalise(config.params.to_params().as_array(), config.ranges.as_array())
    actions = np.tile(fixed, (num_envs, 1))
    env.reset(seed=seed)
    episodes = reached = 0
    total = 0.0
    start = time.process_time()
    for _ in range(steps):
        if policy == "random":
            actions = rng.random((num_envs, 4))
        _, reward, terminated, truncated, _ = env.step(actions)
        total += float(reward.sum())
        episodes += int((terminated | truncated).sum())
        reached += int(terminated.sum())
    cpu = time.process_time() - start
    env.close()
    return Rollout(num_envs * steps, cpu, episodes, reached, total / (num_envs * steps))


def _whole(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: a whole number in ``low..high``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value} is not in {low}..{high}")
        return value

    return parse


def _seconds(text: str) -> float:
    """An argparse type: a time limit in (0, MAX_TIME_LIMIT] seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (math.isfinite(value) and 0.0 < value <= MAX_TIME_LIMIT):
        raise argparse.ArgumentTypeError(f"{value} is not in (0, {MAX_TIME_LIMIT:g}] s")
    return value


def parser() -> argparse.ArgumentParser:
    """The command line: ``--world``, ``--envs``, ``--steps``, ``--policy``,
    ``--time-limit``, ``--seed``, each with its help."""
    p = argparse.ArgumentParser(
        description="Step many sins/Navigation-v0 envs at once through Gymnasium's native "
        "vector env (make_vec with vectorization_mode='vector_entry_point') and print the "
        "env steps per CPU second and the episodes finished. Requires pip install sins[gym].",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--world", default="worlds/clutter15.yaml", metavar="WORLD.yaml",
                   help="world file every env navigates")
    p.add_argument("--envs", type=_whole(1, MAX_FLEET), default=64, metavar="N",
                   help="envs stepped together (num_envs)")
    p.add_argument("--steps", type=_whole(1, MAX_STEPS), default=100, metavar="K",
                   help="vector steps (each one control interval of every env)")
    p.add_argument("--policy", choices=("fixed", "random"), default="fixed",
                   help="gains every interval: the configuration's, or uniform at random")
    p.add_argument("--time-limit", type=_seconds, default=30.0, metavar="S",
                   help="episode length limit in simulated seconds (trial.time_limit)")
    p.add_argument("--seed", type=_whole(0, 2**63 - 1), default=0, metavar="S",
                   help="env i is seeded S + i; the random policy's stream comes from S too")
    return p


def main() -> None:
    args = parser().parse_args()
    config = sins.Config(trial={"time_limit": args.time_limit})
    try:
        result = rollout(args.world, args.envs, args.steps, args.policy, args.seed, config)
    except sins.errors.SinsError as err:  # a missing or malformed world: one line, exit 2
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(err.exit_code) from None
    print(
        f"{args.envs} envs × {args.steps} steps: {result.env_steps} env steps in "
        f"{result.cpu_seconds:.2f} CPU s = {result.steps_per_cpu_second:,.0f} env steps "
        f"per CPU second; {result.episodes} episodes finished ({result.reached} at the "
        f"goal), mean reward {result.mean_reward:.3f}"
    )


if __name__ == "__main__":
    main()
