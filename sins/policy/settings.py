"""The ``learner:`` sections of the two offline learners: ``kind: policy`` and ``kind: tuned``."""

from __future__ import annotations

import functools
import hashlib
import os
from typing import Any, Literal

from pydantic import Field

from sins.config.base import LearnerSettings

MAX_PATH_CHARS = 4096
"""Longest policy file name a configuration may hold."""


class _FileSetting(LearnerSettings):
    """Settings whose ``policy`` names a file: its identity holds the file's digest."""

    policy: str | None = None

    def identity(self) -> dict[str, Any]:
        """Every field, ``policy`` as ``sha256:…`` of the file's bytes when it can be read:
        the same file anywhere gives the same identity (seeds, ``config_digest``)."""
        data = super().identity()
        if self.policy is not None:
            data["policy"] = file_identity(self.policy)
        return data


def file_identity(path: str) -> str:
    """``sha256:HEX`` of the regular file at ``path`` (at most 1 MiB; cached while its
    size and modification time stay), or ``path`` itself when it cannot be read (the
    learner's loader then says why)."""
    try:
        info = os.stat(path)
    except OSError:
        return path
    return _digest(os.path.abspath(path), info.st_size, info.st_mtime_ns) or path


@functools.lru_cache(maxsize=256)
def _digest(path: str, size: int, mtime: int) -> str | None:
    if size > 1 << 20:
        return None
    try:
        with open(path, "rb") as fh:
            return "sha256:" + hashlib.sha256(fh.read(size + 1)).hexdigest()
    except OSError:
        return None


class PolicySettings(_FileSetting):
    """A situation-dependent policy found offline: gains = σ(W·x + b) every control
    interval on the SINS inputs x (docs/policy.md)."""

    kind: Literal["policy"] = "policy"
    policy: str | None = Field(None, min_length=1, max_length=MAX_PATH_CHARS)
    """The policy file (.npz) ``sins policy train`` wrote (a path from the current directory;
    ``sins run --policy FILE`` sets it); none: the gains stay at ``params``."""


class TunedSettings(_FileSetting):
    """Fixed gains found offline: σ(b) every step of every trial (``sins policy train
    --kind fixed``; docs/policy.md)."""

    kind: Literal["tuned"] = "tuned"
    policy: str | None = Field(None, min_length=1, max_length=MAX_PATH_CHARS)
    """The file of fixed gains (.npz) ``sins policy train --kind fixed`` wrote (``sins run
    --policy FILE`` sets it); none: the gains stay at ``params``."""
