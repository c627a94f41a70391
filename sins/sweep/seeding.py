"""Learner seeds: spawned from the root seed and the learner's identity, not its position.

A learner is identified by what determines its trials — its complete configuration, the
content of its world — and by its index within its cell. Its seed is

    SeedSequence(entropy=root, spawn_key=(w0, w1, w2, w3, learner)).generate_state(1, uint64) >> 1

where ``w0..w3`` are the first 128 bits of the SHA-256 of the cell's identity (canonical
JSON of the full configuration and the world digest). So adding a level to a factor,
reordering factors or running a cell in another grid does not reseed any other cell: the
same configuration in the same world with the same root seed always gets the same
learners. The seed is a 63-bit integer (it fits CSV readers' int64) and is what
``sins.agent.trials.iter_trials`` takes: ``sins run WORLD --seed SEED --trials N`` with the
cell's configuration replays one learner exactly.
"""

from __future__ import annotations

import hashlib
import struct

import numpy as np

from sins.config import SinsConfig, canonical_json, identity_dump


def cell_identity(config: SinsConfig, world_digest: str) -> str:
    """SHA-256 (hex) of what a cell's learners depend on: configuration and world."""
    doc = {"config": identity_dump(config), "world": world_digest}
    return hashlib.sha256(canonical_json(doc).encode()).hexdigest()


def learner_seed(root: int, identity: str, learner: int) -> int:
    """The seed (``0 <= seed < 2**63``) of learner ``learner`` of the cell ``identity``."""
    words = struct.unpack("<4I", bytes.fromhex(identity)[:16])
    sequence = np.random.SeedSequence(entropy=root, spawn_key=(*words, learner))
    return int(sequence.generate_state(1, np.uint64)[0]) >> 1
