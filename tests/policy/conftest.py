"""Policy files and short episodes for the tests of :mod:`sins.policy`."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from sins.agent.contract import IntervalSpec
from sins.config import SinsConfig, TrialConfig
from sins.policy.file import PolicyFile, save_policy

SHORT = SinsConfig(trial=TrialConfig(time_limit=40.0))
"""Episodes of at most 40 s in the tiny world (most reach its goal in some 20 s)."""

WEIGHTS = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 2.0, 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0],
        [0.0, 0.0, 0.0, 0.5],
    ]
)
BIAS = np.array([0.0, 0.5, -0.5, 1.0])


def make_policy(
    kind: str = "linear", weights: np.ndarray | None = None, bias: np.ndarray | None = None
) -> PolicyFile:
    """A hand-made policy over the default ranges (W = :data:`WEIGHTS`, b = :data:`BIAS`)."""
    if weights is None:
        weights = WEIGHTS if kind == "linear" else np.zeros((4, 4))
    return PolicyFile(
        kind,  # type: ignore[arg-type]
        np.array(weights, dtype=np.float64),
        np.array(BIAS if bias is None else bias, dtype=np.float64),
        SinsConfig().ranges.as_array(),
        IntervalSpec(1.0, "high", 2.0),
        {"worlds": [], "seed": 0},
    )


@pytest.fixture
def policy_file(tmp_path: Path) -> Callable[..., Path]:
    """``policy_file(kind="linear", name="p.npz", **fields)``: a hand-made policy, saved."""

    def write(kind: str = "linear", name: str = "p.npz", **fields: np.ndarray) -> Path:
        path = tmp_path / name
        save_policy(make_policy(kind, **fields), path)
        return path

    return write
