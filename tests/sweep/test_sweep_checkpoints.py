"""An interrupted sweep keeps every finished trial (issue 31): each learner's rows and
what it carries (its case library; the dead ends of a learner without one) are
checkpointed after every trial, and the same command continues each learner from there
with the rows an uninterrupted run gives — whatever the batch size before and after."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from sweep_helpers import assert_same_results, numeric_rows, write_grid

from sins.sweep import SweepProgress, run_sweep

GRID: dict[str, Any] = {
    "version": 2,
    "worlds": ["tiny10.yaml"],
    "factors": {"learner.kind": ["sins", "momentum", "fixed"]},
    "learners": 2,
    "trials": 4,
    "seed": 11,
    "time_limit": 40,
}
"""3 cells (every learner) × 2 learners × 4 trials."""


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("checkpoint-reference")
    grid = write_grid(root, GRID)
    run_sweep(grid, root / "out", workers=1, batch=6)
    return grid, root / "out"


class StopAfter:
    """A progress callback that interrupts the sweep after ``n`` trials (Ctrl-C)."""

    def __init__(self, n: int) -> None:
        self.n, self.trials = n, 0

    def __call__(self, p: SweepProgress) -> None:
        if p.event == "trial":
            self.trials += 1
            if self.trials == self.n:
                raise KeyboardInterrupt


def _checkpoints(out: Path) -> dict[str, tuple[int, bool]]:
    """Each learner's newest checkpoint slot: its experience and whether it holds dead
    ends (its header line)."""
    found: dict[str, tuple[int, bool]] = {}
    for path in sorted((out / "partial").glob("*.ckpt")):
        header = json.loads(path.read_bytes().split(b"\n", 1)[0])
        name = path.name.split(".")[0]
        held = (header["experience"], header["origin"] is not None)
        found[name] = max(found.get(name, held), held)
    return found


@pytest.mark.parametrize(
    ("stop_after", "batch_before", "batch_after"),
    [
        (6, 6, 6),  # mid-batch: one batch of every learner, stopped inside it
        (9, 6, 1),  # a continuation in batches of one
        (4, 1, 3),  # at a trial boundary between learners run one at a time
        (7, 2, 6),
    ],
)
def test_an_interrupted_sweep_continues_from_each_learners_last_trial(
    reference: tuple[Path, Path], tmp_path: Path, serial_sweeps: None,
    stop_after: int, batch_before: int, batch_after: int,
) -> None:
    grid, ref_out = reference
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid, out, batch=batch_before, progress=StopAfter(stop_after))
    held = _checkpoints(out)
    finished = len(list((out / "learners").glob("*.csv")))
    assert sum(e for e, _ in held.values()) + 4 * finished == stop_after
    seen: list[SweepProgress] = []
    summary = run_sweep(grid, out, batch=batch_after, progress=seen.append)
    assert seen[0].trials_done == stop_after  # nothing finished is run again
    trial_events = [p for p in seen if p.event == "trial"]
    assert len(trial_events) == 24 - stop_after
    assert summary.learners_resumed + summary.learners_run == 6
    assert not list((out / "partial").glob("*.ckpt"))
    assert_same_results(ref_out, out)


def test_a_learner_without_a_library_keeps_its_dead_ends(
    reference: tuple[Path, Path], tmp_path: Path, serial_sweeps: None
) -> None:
    """Learning Momentum carries only the avoid-past memory's dead ends from trial to
    trial: its checkpoint holds them, so its continued trials are pushed as before."""
    grid, ref_out = reference
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid, out, batch=6, progress=StopAfter(12))
    held = _checkpoints(out)
    momentum = {k: v for k, v in held.items() if k.startswith("0001-")}  # cell 1: momentum
    assert momentum and all(e >= 1 for e, _ in momentum.values())
    assert any(kept for _, kept in momentum.values()), "expected dead ends to keep"
    assert not any(kept for k, (_, kept) in held.items() if k.startswith("0002-"))  # fixed
    run_sweep(grid, out, batch=3)
    assert_same_results(ref_out, out)


def test_a_checkpoint_of_every_trial_is_written_out_as_finished(
    reference: tuple[Path, Path], tmp_path: Path, serial_sweeps: None
) -> None:
    """Killed after a learner's last trial but before its learner file: it is not run
    again."""
    grid, ref_out = reference
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid, out, batch=1, progress=StopAfter(4))  # learner 0's fourth trial
    assert _checkpoints(out) == {"0000-000": (4, False)}
    seen: list[SweepProgress] = []
    summary = run_sweep(grid, out, batch=1, progress=seen.append)
    assert summary.learners_resumed == 1 and summary.learners_run == 5
    assert_same_results(ref_out, out)


def test_a_finished_checkpoint_writes_the_library_an_uninterrupted_run_writes(
    reference: tuple[Path, Path], tmp_path: Path, serial_sweeps: None
) -> None:
    """With ``save_libraries``, a learner written out from its last checkpoint keeps the
    very ``.npz`` its uninterrupted run would have written."""
    grid, _ = reference
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    run_sweep(grid, whole, batch=1, save_libraries=True)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid, cut, batch=1, save_libraries=True, progress=StopAfter(4))
    assert not (cut / "libraries" / "0000-000.npz").exists()
    run_sweep(grid, cut, batch=1, save_libraries=True)
    assert (cut / "libraries" / "0000-000.npz").read_bytes() == (
        whole / "libraries" / "0000-000.npz"
    ).read_bytes()
    assert_same_results(whole, cut)


def test_a_torn_slot_falls_back_to_the_other_and_a_foreign_one_restarts_its_learner(
    reference: tuple[Path, Path], tmp_path: Path, serial_sweeps: None
) -> None:
    """Each learner's checkpoint has two slots written in turn: a write cut short (kill
    -9 mid-write, a power cut) leaves the other, one trial older; with no whole slot the
    learner starts again, with a note. Either way the rows are those of an
    uninterrupted run."""
    grid, ref_out = reference
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid, out, batch=1, progress=StopAfter(3))  # learner 0000-000, trial 3
    slots = sorted((out / "partial").glob("0000-000.*.ckpt"))
    assert [p.name for p in slots] == ["0000-000.a.ckpt", "0000-000.b.ckpt"]
    newest = out / "partial" / "0000-000.b.ckpt"  # trial 3: the odd slot
    newest.write_bytes(newest.read_bytes()[:-7])  # cut short
    assert _checkpoints(out)["0000-000"][0] == 3
    seen: list[SweepProgress] = []
    summary = run_sweep(grid, out, batch=6, progress=seen.append)
    assert seen[0].trials_done == 2 and not summary.notes  # the even slot: trial 2
    assert_same_results(ref_out, out)
    fresh = tmp_path / "fresh"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(grid, fresh, batch=1, progress=StopAfter(3))
    for slot in (fresh / "partial").glob("0000-000.*.ckpt"):
        slot.write_bytes(b"PK\x03\x04 not a checkpoint")
    summary = run_sweep(grid, fresh, batch=6)
    assert len(summary.notes) == 1 and "not a sweep checkpoint" in summary.notes[0]
    assert "learner 0000-000 starts again" in summary.notes[0]
    assert_same_results(ref_out, fresh)
    assert len(numeric_rows(fresh / "trials.csv")) == 24
