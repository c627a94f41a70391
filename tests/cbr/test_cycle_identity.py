"""The interval learners' cycle computes the same numbers it did before it was optimised.

``cycle_identity.json`` holds SHA-256 digests of every number short runs of many learner
configurations produce (trial records, paths, the final case library, and with tracing
every ``CycleRecord``), written by ``python -m benchmarks.bench_cycle
--write-reference`` from the code before the cycle was made cheaper. A change that
alters any number — a reduction summed in another order, a different rounding, one
random draw more or less — changes a digest and fails here.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from benchmarks import bench_cycle

REFERENCE = json.loads(bench_cycle.REFERENCE.read_text())


def test_reference_matches_the_benchmark_settings() -> None:
    meta = REFERENCE["meta"]
    assert (meta["trials"], meta["time_limit"], meta["seed"]) == (
        bench_cycle.TRIALS,
        bench_cycle.TIME_LIMIT,
        bench_cycle.SEED,
    )
    expected = {f"{c}/{w}" for c in bench_cycle.CASES for w in bench_cycle.WORLDS}
    expected |= {f"{c}/{bench_cycle.WORLDS[0]}/trace" for c in bench_cycle.CASES}
    assert set(REFERENCE["digests"]) == expected


@pytest.mark.parametrize("key", sorted(REFERENCE["digests"]))
def test_cycle_numbers_are_bit_identical(key: str) -> None:
    name, world, *trace = key.split("/")
    digest = bench_cycle.run_digest(name, world, trace=bool(trace))
    assert digest == REFERENCE["digests"][key], f"{key}: some number changed"


def test_a_changed_number_changes_the_digest(monkeypatch: pytest.MonkeyPatch) -> None:
    """The digest sees one learning rate one ulp away from the default's."""
    rate = float(np.nextafter(0.3, 1.0))
    monkeypatch.setitem(bench_cycle.CASES, "nudged", (None, {"learner": {"reward_rate": rate}}))
    world = bench_cycle.WORLDS[0]
    assert bench_cycle.run_digest("nudged", world) != REFERENCE["digests"][f"default/{world}"]


@pytest.mark.parametrize("world", bench_cycle.WORLDS)
def test_the_batched_engine_gives_the_same_numbers(world: str) -> None:
    """Every case at once in the lockstep engine (perceivers adopted into its rows)."""
    got = bench_cycle.lockstep_digests(world)
    want = {key: REFERENCE["digests"][key] for key in got}
    assert got == want
