"""The environment history E (paper 4.1): the newest associations, newest first."""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray


class History:
    """The environment history E: the newest ``depth`` associations, newest first.

    A mirrored ring buffer (paper footnote 7: no copying on push): every row is written
    twice, ``depth`` apart, so ``view()`` is always one contiguous slice.
    """

    def __init__(self, depth: int, width: int) -> None:
        self.depth = depth
        self._buf = np.zeros((2 * depth, width))
        self._head = depth  # index of the newest row in the upper copy
        self.length = 0

    def clear(self) -> None:
        self._buf[:] = 0.0
        self._head = self.depth
        self.length = 0

    def push(self, association: NDArray[np.float64]) -> None:
        """Copy ``association`` ``(width,)`` in as the newest row."""
        head = self.advance()
        _write_twice(self._buf, head, head + self.depth, association)

    def advance(self) -> int:
        """Make room for a newest row and return its index in :attr:`buffer`: the caller
        writes it there and ``depth`` rows on (what :meth:`push` does)."""
        self._head = head = (self._head - 1) % self.depth
        self.length = min(self.length + 1, self.depth)
        return head

    @property
    def head(self) -> int:
        """The newest row's index in :attr:`buffer` (its upper copy)."""
        return self._head

    def seek(self, head: int, length: int) -> None:
        """Put the newest row at ``head`` with ``length`` valid rows: where
        :meth:`advance` calls made elsewhere (the batched engine's cycles) left them."""
        if not (0 <= head <= self.depth and 0 <= length <= self.depth):
            raise ValueError(f"no row {head} with {length} rows in a history of {self.depth}")
        self._head, self.length = head, length

    @property
    def buffer(self) -> NDArray[np.float64]:
        """``(2 · depth, width)``: the mirrored ring itself."""
        return self._buf

    def view(self) -> NDArray[np.float64]:
        """``(depth, D)``: row 0 is the newest association; rows past ``length`` are zeros."""
        return self._buf[self._head : self._head + self.depth]


@numba.njit(cache=True, boundscheck=True)
def _write_twice(
    buf: NDArray[np.float64], first: int, second: int, row: NDArray[np.float64]
) -> None:  # pragma: no cover - compiled
    """``buf[first] = buf[second] = row``: two numpy row assignments cost more than this
    call."""
    for d in range(row.shape[0]):
        buf[first, d] = buf[second, d] = row[d]
