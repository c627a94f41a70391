"""SINS' fixed gains and SINS' learned gains through the same Gymnasium environment.

Both policies drive ``sins/Navigation-v0`` on the same episodes (the same seeds): the
fixed gains of ``config.params``, and a SINS learner that is handed each control interval
the env perceived and sets the gains for the next, learning across the episodes. A policy
of your own (an RL agent) can be compared with them by running it through the same
``episodes``::

    python examples/gym_fixed_vs_learned.py --world worlds/clutter15.yaml --episodes 10

Requires ``pip install sins[gym]``.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import gymnasium
import numpy as np

import sins
import sins.errors
import sins.gym


@dataclass(frozen=True)
class Episode:
    """One episode: its return (sum of 1 − ρ), simulated time (s) and outcome."""

    ret: float
    time: float
    reached: bool


class Policy(Protocol):
    """What :func:`run_episode` drives: :class:`sins.gym.SinsPolicy`, or your own."""

    def begin(self, env: sins.gym.NavigationEnv, rng: np.random.Generator) -> np.ndarray:
        """The first action of an episode ``env`` was just reset for."""
        ...

    def act(self, env: sins.gym.NavigationEnv) -> np.ndarray:
        """The next action (``env`` has just stepped)."""
        ...

    def end(self, reached: bool) -> None:
        """The episode is over."""
        ...


def run_episode(env: sins.gym.NavigationEnv, policy: Policy, seed: int) -> Episode:
    """One episode of ``policy`` on ``env`` reset with ``seed`` (the policy's own
    random stream is spawned from the seed too)."""
    env.reset(seed=seed)
    action = policy.begin(env, np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,))))
    total = 0.0
    while True:
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            policy.end(terminated)
            return Episode(total, info["time"], terminated)
        action = policy.act(env)


def compare(
    world: str | Path, episodes: int = 10, seed: int = 1, config: sins.Config | None = None
) -> dict[str, list[Episode]]:
    """``episodes`` episodes each of SINS' fixed gains (``"fixed"``) and of a SINS learner
    (``"learned"``) on the same seeds ``seed, seed + 1, …``."""
    config = config if config is not None else sins.Config()
    env = gymnasium.make(sins.gym.ENV_ID, world=world, config=config).unwrapped
    assert isinstance(env, sins.gym.NavigationEnv)
    policies: dict[str, Policy] = {
        "fixed": sins.gym.SinsPolicy(sins.FixedGains(config)),
        "learned": sins.gym.SinsPolicy(sins.SinsLearner(config)),
    }
    results = {
        name: [run_episode(env, policy, seed + k) for k in range(episodes)]
        for name, policy in policies.items()
    }
    env.close()
    return results


def _count(text: str) -> int:
    """An argparse type: a whole number from 1 to 10,000."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= value <= 10_000:
        raise argparse.ArgumentTypeError(f"{value} is not in 1..10000")
    return value


def _seed(text: str) -> int:
    """An argparse type: a root seed, 0 or more."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is negative")
    return value


def parser() -> argparse.ArgumentParser:
    """The command line: ``--world``, ``--episodes``, ``--seed``, each with its help."""
    p = argparse.ArgumentParser(
        description="Run SINS' fixed gains and a SINS learner through the Gymnasium "
        "environment sins/Navigation-v0 on the same episodes, and print each one's mean "
        "return (sum of 1 − ρ per control interval), mean simulated time and how many "
        "episodes reached the goal. Requires pip install sins[gym].",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--world", default="worlds/clutter15.yaml", metavar="WORLD.yaml",
                   help="world file both policies navigate")
    p.add_argument("--episodes", type=_count, default=10, metavar="N",
                   help="episodes per policy; the learner carries its case library across "
                   "them")
    p.add_argument("--seed", type=_seed, default=1, metavar="S",
                   help="seed of the first episode (episode k uses S + k, for both policies)")
    return p


def main() -> None:
    args = parser().parse_args()
    try:
        results = compare(args.world, args.episodes, args.seed)
    except sins.errors.SinsError as err:  # a missing or malformed world: one line, exit 2
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(err.exit_code) from None
    for name, runs in results.items():
        print(
            f"{name:8s} mean return {np.mean([r.ret for r in runs]):7.2f}   "
            f"mean time {np.mean([r.time for r in runs]):6.1f} s   "
            f"reached {sum(r.reached for r in runs)}/{len(runs)}"
        )


if __name__ == "__main__":
    main()
