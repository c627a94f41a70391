"""The four schema parameters SINS tunes, their ranges, and normalisation to [0, 1].

Declared once here; the navigator, the CBR module, libraries and reports all use it.
Ranges are deliberately narrow (docs/design.md, *Parameter ranges*: wide ranges waste
exploration). They are configurable (``ParamRanges`` in ``sins.config``) and stored in
every case library.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

PARAM_NAMES: tuple[str, ...] = ("obstacle_gain", "goal_gain", "noise_gain", "noise_persistence")
"""Order of the K = 4 outputs everywhere (cases, traces, libraries)."""

PARAM_LABELS: dict[str, str] = {
    "obstacle_gain": "Obstacle-Gain",
    "goal_gain": "Goal-Gain",
    "noise_gain": "Noise-Gain",
    "noise_persistence": "Noise-Persistence",
}

DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "obstacle_gain": (0.0, 1.0),
    "goal_gain": (0.5, 2.0),
    "noise_gain": (0.0, 1.0),
    "noise_persistence": (1.0, 20.0),
}


@dataclass(frozen=True)
class SchemaParams:
    """One setting of the four schema parameters, in physical units.

    ``noise_persistence`` is in robot steps (the noise direction is redrawn every
    ``round(noise_persistence)`` steps, at least 1).
    """

    obstacle_gain: float = 0.5
    goal_gain: float = 1.25
    noise_gain: float = 0.5
    noise_persistence: float = 10.5

    def as_array(self) -> NDArray[np.float64]:
        """The parameters as a ``(4,)`` array in ``PARAM_NAMES`` order."""
        return np.array([getattr(self, n) for n in PARAM_NAMES], dtype=np.float64)

    @classmethod
    def from_array(cls, values: NDArray[np.float64]) -> SchemaParams:
        """Inverse of :meth:`as_array`."""
        return cls(*(float(v) for v in values))


def ranges_array(ranges: dict[str, tuple[float, float]]) -> NDArray[np.float64]:
    """``(4, 2)`` array of ``[low, high]`` per parameter in ``PARAM_NAMES`` order."""
    return np.array([ranges[n] for n in PARAM_NAMES], dtype=np.float64)


def normalise(values: NDArray[np.float64], ranges: NDArray[np.float64]) -> NDArray[np.float64]:
    """Map physical parameter values ``(..., 4)`` to [0, 1] by ``ranges`` ``(4, 2)``; clipped."""
    low, high = ranges[:, 0], ranges[:, 1]
    return np.clip((values - low) / (high - low), 0.0, 1.0)


def clip_unit(values: list[float]) -> list[float]:
    """``np.clip(values, 0.0, 1.0).tolist()`` on floats, bit for bit: NaN and -0.0 come
    back as they went in (numpy keeps ``x`` unless it is below 0 or above 1)."""
    return [0.0 if x < 0.0 else 1.0 if x > 1.0 else x for x in values]


class Scale:
    """:func:`denormalise` of one setting, on Python floats: what the learners' cycle calls
    every control interval, where numpy's per-call cost is most of the work. The same
    IEEE operations as :func:`denormalise` (``low + clip(u) · (high − low)``), so the
    same bits."""

    def __init__(self, ranges: NDArray[np.float64]) -> None:
        self.low: tuple[float, ...] = tuple(ranges[:, 0].tolist())
        self.span: tuple[float, ...] = tuple((ranges[:, 1] - ranges[:, 0]).tolist())

    def params(self, unit: list[float]) -> SchemaParams:
        """``SchemaParams.from_array(denormalise(np.array(unit), ranges))``, bit for bit:
        ``unit`` ``(4,)`` normalised values, clipped here to [0, 1] (:func:`clip_unit`)."""
        a, b, c, d = clip_unit(unit)
        la, lb, lc, ld = self.low
        sa, sb, sc, sd = self.span
        return SchemaParams(la + a * sa, lb + b * sb, lc + c * sc, ld + d * sd)


def denormalise(unit: NDArray[np.float64], ranges: NDArray[np.float64]) -> NDArray[np.float64]:
    """Map normalised values ``(..., 4)`` in [0, 1] back to physical units."""
    low, high = ranges[:, 0], ranges[:, 1]
    return low + np.clip(unit, 0.0, 1.0) * (high - low)
