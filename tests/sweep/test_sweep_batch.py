"""Batches change no number: a sweep's rows and libraries are the same whatever the batch
size (1, 7, 64) and the number of workers (the batched engine, sins.engine)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from sweep_helpers import assert_same_results, write_grid

from sins.errors import InputError
from sins.sim.generate import generate_clutter
from sins.sim.world import save_world
from sins.sweep import LocalPool, run_sweep
from sins.sweep.execute import DEFAULT_BATCH, batch_size


def same_libraries(a: Path, b: Path) -> None:
    names = sorted(p.name for p in (a / "libraries").iterdir())
    assert names and names == sorted(p.name for p in (b / "libraries").iterdir())
    for name in names:
        assert (a / "libraries" / name).read_bytes() == (b / "libraries" / name).read_bytes()


Pools = dict[int, LocalPool]


@pytest.fixture(scope="module")
def pools() -> Iterator[Pools]:
    """A pool of one worker and one of two, each started once for the module's sweeps
    (``persistent``: what a caller running several sweeps in a row does): the workers are
    real processes, but their start-up is paid twice instead of nine times."""
    made = {n: LocalPool(n, persistent=True) for n in (1, 2)}
    yield made
    for pool in made.values():
        pool.close()


def run_three_ways(grid: Path, root: Path, pools: Pools, libraries: bool = True) -> None:
    """Batch 1 on one worker, 7 on two, 64 on one: all identical."""
    outs = []
    for batch, workers in ((1, 1), (7, 2), (64, 1)):
        out = root / f"b{batch}w{workers}"
        run_sweep(grid, out, executor=pools[workers], save_libraries=libraries, batch=batch)
        outs.append(out)
    for out in outs[1:]:
        assert_same_results(outs[0], out)
        if libraries:
            same_libraries(outs[0], out)


def test_a_study1_subset_is_the_same_in_any_batch(grid_dir: Path, tmp_path: Path,
                                                  pools: Pools) -> None:
    grid = write_grid(
        grid_dir,
        {
            "version": 2,
            "worlds": ["tiny10.yaml"],
            "factors": {"learner.max_cases": [5, 20], "learner.max_case_size": [5, 15]},
            "learners": 3,
            "trials": 3,
            "seed": 3,
            "time_limit": 40,
        },
    )
    run_three_ways(grid, tmp_path, pools)


def test_a_static_sweep_is_the_same_in_any_batch(make_grid: Callable[..., Path],
                                                 tmp_path: Path, pools: Pools) -> None:
    grid = make_grid(factors={"learner.kind": ["fixed"], "params.goal_gain": [0.5, 1.0]})
    run_three_ways(grid, tmp_path, pools, libraries=False)


def test_a_mixed_world_sweep_is_the_same_in_any_batch(grid_dir: Path, tmp_path: Path,
                                                      pools: Pools) -> None:
    grid_dir.mkdir(parents=True, exist_ok=True)
    other = generate_clutter(0.2, 5, width=12, height=9, start=(1.5, 1.5), goal=(10.5, 7.5))
    save_world(other, grid_dir / "other.yaml")
    grid = write_grid(
        grid_dir,
        {
            "version": 2,
            "worlds": ["tiny10.yaml", "other.yaml"],
            "factors": {"learner.kind": ["sins", "momentum", "fixed"]},
            "learners": 2,
            "trials": 3,
            "seed": 11,
            "time_limit": 40,
        },
    )
    run_three_ways(grid, tmp_path, pools)


def test_the_batch_is_recorded_and_defaults_to_fill_the_workers(
    make_grid: Callable[..., Path], tmp_path: Path
) -> None:
    import json

    run_sweep(make_grid(), tmp_path / "out", workers=2)
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["runs"][-1]["batch"] == 3  # 6 learners over 2 workers
    for learners, slots in ((1000, 2), (80, 2), (7, 3), (5000, 256)):
        size = batch_size(None, learners, slots)
        tasks = -(-learners // size)
        assert 1 <= size <= DEFAULT_BATCH
        assert tasks % slots == 0 or tasks < slots  # no worker idles through a last round
    assert batch_size(None, 80, 2) == 40
    assert batch_size(None, 1, 2) == 1
    assert batch_size(5, 1000, 2) == 5


@pytest.mark.parametrize("batch", [0, -1, 4097, 2.5])
def test_a_batch_out_of_range_is_refused_before_anything_runs(
    make_grid: Callable[..., Path], tmp_path: Path, batch: object
) -> None:
    with pytest.raises(InputError, match="batch"):
        run_sweep(make_grid(), tmp_path / "out", workers=1, batch=batch)  # type: ignore[arg-type]
    assert not (tmp_path / "out").exists()
