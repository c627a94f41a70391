"""Random streams made when first drawn from: the streams numpy's ``spawn`` makes, bit
for bit, without building the ones a trial never draws from.

A trial spawns its streams from its seed (:func:`sins.agent.trials.trial_rng`): the body's
(sonar and odometry noise), the agent's, and from the agent's the navigator's (noise
directions) and the learner's. With an ideal sensor the body's stream is never drawn
from, the agent's only spawns, and fixed gains draw nothing — yet building a stream
(a ``SeedSequence``, a PCG64, a ``Generator``) costs more than the rest of a trial's start
in the batched engine and the vector Gym env. A :class:`Stream` holds what its seed
sequence would hold (entropy, spawn key, pool size, children spawned so far) and builds
the ``Generator`` the first time it is used for anything but ``spawn``.

``Generator.spawn(n)`` gives ``Generator(PCG64(s))`` for each ``s`` of
``seed_seq.spawn(n)``, and ``SeedSequence.spawn`` makes child ``i`` from its entropy,
its spawn key extended by ``i`` and its pool size: a stream's children are made from the
same four values, so every number drawn is the one the built stream would draw.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

__all__ = ["Stream", "robot_stream", "seeded_stream", "trial_streams"]


class Stream:
    """A ``np.random.Generator`` on PCG64 over the seed sequence ``(entropy, spawn_key,
    pool_size)`` that has spawned ``spawned`` children, built when first drawn from.
    Use it where a Generator is expected (attributes are the built Generator's)."""

    __slots__ = ("_entropy", "_key", "_pool", "_rng", "_spawned")

    def __init__(
        self,
        entropy: int | tuple[int, ...],
        spawn_key: tuple[int, ...] = (),
        pool_size: int = 4,
        spawned: int = 0,
    ) -> None:
        self._entropy, self._key, self._pool, self._spawned = entropy, spawn_key, pool_size, spawned
        self._rng: np.random.Generator | None = None

    def spawn(self, n_children: int) -> list[np.random.Generator]:
        """``Generator.spawn``: ``n_children`` independent streams, themselves built when
        first drawn from."""
        if self._rng is not None:
            return self._rng.spawn(n_children)
        first, self._spawned = self._spawned, self._spawned + n_children
        return [
            cast(np.random.Generator, Stream(self._entropy, (*self._key, i), self._pool))
            for i in range(first, first + n_children)
        ]

    @property
    def built(self) -> bool:
        """Whether the Generator has been made (something drew from the stream)."""
        return self._rng is not None

    def __getattr__(self, name: str) -> Any:
        # Only what a Generator has: not the stream's own slots (unset while pickle or
        # copy makes one), nor the special names those protocols look up.
        if name in Stream.__slots__ or name.startswith("__"):
            raise AttributeError(name)
        rng = self._rng
        if rng is None:
            seq = np.random.SeedSequence(
                self._entropy,
                spawn_key=self._key,
                pool_size=self._pool,
                n_children_spawned=self._spawned,
            )
            rng = self._rng = np.random.Generator(np.random.PCG64(seq))
        return getattr(rng, name)


def trial_streams(seed: int, experience: int, n: int) -> list[np.random.Generator]:
    """``trial_rng(seed, experience).spawn(n)`` (:func:`sins.agent.trials.trial_rng`), each
    stream built when first drawn from."""
    return Stream(seed, (experience,)).spawn(n)


def robot_stream(seed: int) -> np.random.Generator:
    """:func:`sins.agent.trials.robot_rng` (``trial_rng(seed, 0)``), built when first drawn
    from (a robot without odometry drift never draws from it)."""
    return cast(np.random.Generator, Stream(seed, (0,)))


def seeded_stream(seed: int | None) -> tuple[np.random.Generator, int]:
    """What ``gymnasium.utils.seeding.np_random(seed)`` returns — the stream and its seed
    (the entropy drawn from the system for ``None``) — with the stream built when first
    drawn from. ``seed``: ``None`` or a whole number ≥ 0 (checked by the caller)."""
    entropy = np.random.SeedSequence(seed).entropy
    assert isinstance(entropy, int)  # a seed of one whole number, or the system's draw
    return cast(np.random.Generator, Stream(entropy)), entropy
