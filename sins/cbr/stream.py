"""The learner's random stream, drawn ahead: what its exploration and its new cases take.

SINS draws from its trial's stream in two places only, both uniform doubles — the
exploration's choice of values (:func:`sins.cbr.learning.choose_values`) and a new case's
random outputs; with ``learner.momentum`` a third, the step of each interval, in the
Python cycle — so the draws can be taken ahead in blocks: ``Generator.random(n)`` gives
``n`` consecutive doubles of the stream, and any split of a run of them gives the same
numbers in the same order. A block is what lets the compiled cycle
(:mod:`sins.cbr.cycle`) draw without calling back into Python: it reads the buffer and
says how far it got. What is left of a block at the end of a trial is dropped, as the
trial's stream is (each trial has its own).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


class Uniforms:
    """Uniform doubles of ``rng``, ``size`` at a time: :attr:`buffer` from :attr:`at` on
    are the stream's next draws, in order."""

    def __init__(self, rng: np.random.Generator, size: int) -> None:
        if size < 1:
            raise ValueError(f"a block holds at least one draw, not {size}")
        self.rng = rng
        self.buffer = np.empty(size)
        self.at = size
        """Index of the next draw in :attr:`buffer` (``size``: none drawn yet)."""

    def reserve(self, n: int) -> None:
        """Make sure the buffer holds at least ``n`` draws from :attr:`at` on (what is
        left moves to the front, the stream's next draws fill the rest)."""
        size = self.buffer.shape[0]
        if n > size:
            raise ValueError(f"{n} draws do not fit a block of {size}")
        left = size - self.at
        if left >= n:
            return
        buf = self.buffer
        buf[:left] = buf[self.at :].copy()
        self.rng.random(out=buf[left:])
        self.at = 0

    def take(self, n: int) -> NDArray[np.float64]:
        """The stream's next ``n`` draws (a copy)."""
        self.reserve(n)
        out = self.buffer[self.at : self.at + n].copy()
        self.at += n
        return out
