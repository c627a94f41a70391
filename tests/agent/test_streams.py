"""Streams built when first drawn from (sins.agent.streams): the numbers numpy's own
streams give, however they are spawned, built, pickled or copied."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from gymnasium.utils import seeding

from sins.agent.streams import Stream, robot_stream, seeded_stream, trial_streams
from sins.agent.trials import robot_rng, trial_rng


def same(a: np.random.Generator, b: np.random.Generator) -> None:
    assert a.random(5).tobytes() == b.random(5).tobytes()
    assert a.normal(size=3).tobytes() == b.normal(size=3).tobytes()
    assert a.integers(0, 2**40, 4).tolist() == b.integers(0, 2**40, 4).tolist()


@pytest.mark.parametrize(("seed", "experience"), [(0, 1), (7, 3), (2**40, 12)])
def test_a_trials_streams_are_trial_rng_spawned(seed: int, experience: int) -> None:
    """Body and agent streams, the agent's navigator and learner streams spawned from it
    before it is built (as the batched engine does), and a second spawn of each."""
    want_body, want_agent = trial_rng(seed, experience).spawn(2)
    got_body, got_agent = trial_streams(seed, experience, 2)
    want_nav, want_learner = want_agent.spawn(2)
    got_nav, got_learner = got_agent.spawn(2)
    assert isinstance(got_agent, Stream) and not got_agent.built
    same(got_learner, want_learner)
    same(got_nav, want_nav)
    same(got_body, want_body)
    # spawned again before it is built, and after: the next children either way
    for w, g in zip(want_agent.spawn(2), got_agent.spawn(2), strict=True):
        same(g, w)
    same(got_agent, want_agent)  # built now, its own numbers
    for w, g in zip(want_agent.spawn(3), got_agent.spawn(3), strict=True):
        same(g, w)
    same(robot_stream(seed), robot_rng(seed))


@pytest.mark.parametrize("seed", [0, 5, 123456789, None])
def test_a_seeded_stream_is_gymnasiums_np_random(seed: int | None) -> None:
    got, got_seed = seeded_stream(seed)
    if seed is None:  # fresh entropy: the stream it names
        want, want_seed = seeding.np_random(got_seed)
    else:
        want, want_seed = seeding.np_random(seed)
    assert got_seed == want_seed
    for w, g in zip(want.spawn(2), got.spawn(2), strict=True):
        for ww, gg in zip(w.spawn(2), g.spawn(2), strict=True):
            same(gg, ww)
        same(g, w)
    same(got, want)


def test_streams_survive_pickle_and_copy() -> None:
    """One stream not yet built and one built and drawn from: a pickled or deep-copied
    clone draws what the original would."""
    want = trial_rng(3, 1).spawn(2)
    got = trial_streams(3, 1, 2)
    assert got[1].random() == want[1].random()
    for clone in (pickle.loads(pickle.dumps(got)), copy.deepcopy(got)):
        for w, g in zip(copy.deepcopy(want), clone, strict=True):
            same(g, w)


def test_only_a_generators_attributes_are_forwarded() -> None:
    stream = Stream(1)
    with pytest.raises(AttributeError):
        stream.__setstate__  # noqa: B018 (the lookup pickle makes)
    with pytest.raises(AttributeError):
        stream.no_such_method  # noqa: B018
    assert stream.built  # the lookup built it, as any use would
