"""The policy's arithmetic: normalised gains σ(W·x + b), a pure function over arrays.

``K = 4`` gains (``sins.agent.params.PARAM_NAMES`` order), ``J = 4`` inputs (the
interval's perception inputs, ``sins.agent.perception.INPUT_NAMES``). A gain's unit value
``u`` in (0, 1) is its physical value ``low + u · (high − low)`` over its range. Every
operation is elementwise, in a fixed order, so a row's gains are the same bits alone and in
a batch of any size (the search evaluates hundreds of rows at once; a deployed learner one).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from sins.agent.params import normalise
from sins.agent.perception import J

K = 4
"""The gains a policy sets."""

MAX_LOGIT = 50.0
"""W·x + b is clipped to ±this before σ: σ(±50) is 0 or 1 to 1e-21, and exp never overflows."""

START_MARGIN = 0.02
"""The search's starting gains are kept this far inside their ranges (normalised): σ
reaches neither end, so a ``params`` gain at its range's end starts 2 % inside it."""


def linear_units(
    weights: NDArray[np.float64], bias: NDArray[np.float64], inputs: NDArray[np.float64]
) -> NDArray[np.float64]:
    """σ(W·x + b) of each row: ``weights`` ``(n, K, J)``, ``bias`` ``(n, K)``, ``inputs``
    ``(n, J)`` (each in [0, 1]) → normalised gains ``(n, K)`` in [0, 1]. The sum over the
    inputs runs j = 0, 1, …, J − 1 for every row (no BLAS: no batch-dependent order)."""
    z = np.array(bias, dtype=np.float64, copy=True)
    for j in range(weights.shape[-1]):
        z += weights[..., j] * inputs[..., None, j]
    np.clip(z, -MAX_LOGIT, MAX_LOGIT, out=z)
    return 1.0 / (1.0 + np.exp(-z))


def start_bias(params: NDArray[np.float64], ranges: NDArray[np.float64]) -> NDArray[np.float64]:
    """The bias ``(K,)`` whose σ are the gains ``params`` ``(K,)`` (physical units) over
    ``ranges`` ``(K, 2)``: logit of their normalised values, kept :data:`START_MARGIN`
    inside (0, 1). The centre of every range is 0."""
    unit = np.clip(normalise(params, ranges), START_MARGIN, 1.0 - START_MARGIN)
    return np.log(unit) - np.log1p(-unit)


__all__ = ["MAX_LOGIT", "START_MARGIN", "J", "K", "linear_units", "start_bias"]
