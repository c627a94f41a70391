"""The learner's stream taken ahead (``sins.cbr.stream.Uniforms``) is the stream itself."""

from __future__ import annotations

import numpy as np
import pytest

from sins.cbr.stream import Uniforms


def test_draws_taken_ahead_are_the_streams_in_order() -> None:
    sizes = [3, 1, 7, 8, 2, 5, 8, 4] * 5
    draws = Uniforms(np.random.default_rng(11), 8)
    got = np.concatenate([draws.take(n) for n in sizes])
    want = np.random.default_rng(11).random(sum(sizes))
    np.testing.assert_array_equal(got, want)


def test_reserve_keeps_what_is_left_in_front() -> None:
    draws = Uniforms(np.random.default_rng(3), 6)
    first = draws.take(4)
    draws.reserve(5)  # two left: they move to the front, four new ones behind them
    assert draws.at == 0
    np.testing.assert_array_equal(
        np.concatenate([first, draws.buffer]), np.random.default_rng(3).random(10)
    )
    draws.reserve(6)  # enough already: nothing drawn
    assert draws.at == 0


def test_more_than_a_block_is_refused() -> None:
    draws = Uniforms(np.random.default_rng(0), 4)
    with pytest.raises(ValueError, match="5 draws do not fit a block of 4"):
        draws.take(5)
    with pytest.raises(ValueError, match="at least one"):
        Uniforms(np.random.default_rng(0), 0)
