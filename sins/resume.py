"""Continuing a case library and its ``trials.csv`` across runs, after any crash.

Used by ``sins run`` and ``sins robot``; see docs/reliability.md.

* **Locks.** A run holds an exclusive lock (:func:`sins.fileio.file_lock`) on its
  library and on its ``OUT/trials.csv`` for as long as it runs; each lock file is the
  hidden sibling ``.NAME.lock`` of what it guards (:func:`sins.fileio.lock_file_for`).
  Locks are taken library first, then results, always in that order.
* **One source of truth: the library's ``experience``.** After every trial the rows are
  first written to a journal (``OUT/.trials.csv.pending``), then the library is saved,
  then the journal is renamed over ``trials.csv`` (:func:`commit_trial`). Each step is an
  atomic rename, so a crash anywhere leaves one of three states, all repaired by the next
  run (:func:`continue_results`): the journal is one trial ahead of the library (it is
  dropped: the library never learnt that trial), the journal matches the library (the
  crash came between the two renames: it becomes ``trials.csv``), or there is no journal
  and ``trials.csv`` matches the library.
* A ``trials.csv`` **ahead** of the library (rows beyond its experience: written by an
  older sins, which saved ``trials.csv`` first) loses those rows. A ``trials.csv``
  **behind** it (rows missing) cannot come from a crash — the library is never saved
  before the journal holding its rows — so it is refused rather than continued with a
  gap in the experience column.

* **The run's plan.** Before its first trial a run records what it was asked in
  ``OUT/run.json`` (:class:`RunPlan`): ``trials`` from the library's experience at its
  start. The same command after an interruption finishes that plan (``trials`` counts from
  there), so the rows of ``trials.csv`` read as one run; after a finished plan it runs
  ``trials`` more.

Every repair is reported as a one-line message; nothing here prints.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sins.agent.trials import TRIAL_COLUMNS, rows_to_csv
from sins.errors import InputError
from sins.fileio import atomic_write_text, remove_stale_temps, write_target

Row = dict[str, Any]


def pending_path(csv_path: Path) -> Path:
    """The journal of ``csv_path``: the rows of a trial whose library save may not have
    happened yet (``.trials.csv.pending`` beside the file ``trials.csv`` resolves to)."""
    target = write_target(csv_path)
    return target.parent / f".{target.name}.pending"


def commit_trial(csv_path: Path, rows: Sequence[Row], save_library: Callable[[], None]) -> None:
    """Write ``rows`` (every row, the new trial's last) and the library, crash-safely:
    journal, then library, then journal renamed over ``trials.csv``."""
    pending = pending_path(csv_path)
    atomic_write_text(pending, rows_to_csv(rows))
    try:
        save_library()
    except BaseException:
        with contextlib.suppress(OSError):
            pending.unlink()
        raise
    os.replace(pending, write_target(csv_path))


def discard_pending(csv_path: Path) -> None:
    """Drop a journal that no library continues (a new learner, or ``fresh``)."""
    with contextlib.suppress(FileNotFoundError):
        pending_path(csv_path).unlink()


def remove_temps(paths: Sequence[Path | None]) -> list[str]:
    """Delete temp files interrupted writes left for ``paths`` (files, or directories: every
    file in them); call under their locks. Returns one message per place cleaned."""
    messages = []
    for path in paths:
        if path is None:
            continue
        n = remove_stale_temps(path)
        if n:
            where = path if path.is_dir() else write_target(path).parent
            what = f"of {path.name} " if not path.is_dir() else ""
            messages.append(
                f"removed {n} temporary file(s) {what}left in {where} by an interrupted write"
            )
    return messages


def read_trials(path: Path) -> list[Row]:
    """The rows of a ``trials.csv`` (strings), refusing a file that is not one."""
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            columns = tuple(reader.fieldnames or ())
            rows = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise InputError(f"{path}: unreadable ({err})") from None
    if "experience" not in columns or not set(columns) <= set(TRIAL_COLUMNS):
        raise InputError(f"{path}: not a trials.csv of this sins (its columns differ)")
    for row in rows:
        try:
            int(row["experience"])
        except (TypeError, ValueError):
            raise InputError(f"{path}: experience {row['experience']!r} is not a number") from None
    return rows


def _experience(row: Row) -> int:
    return int(row["experience"])


def continue_results(csv_path: Path, experience: int) -> tuple[list[Row], list[str]]:
    """The rows of ``csv_path`` a library at ``experience`` continues, after repairing what
    a crash left (see the module docstring), and a message for each repair. Call while
    holding the locks of the library and of ``csv_path``.

    Raises:
        InputError: ``trials.csv`` is not one, or is behind the library.
    """
    messages: list[str] = []
    pending = pending_path(csv_path)
    if pending.exists():
        try:
            journal = read_trials(pending)
        except InputError:
            journal = []
        if journal and _experience(journal[-1]) == experience:
            os.replace(pending, write_target(csv_path))
            messages.append(
                f"{csv_path}: added the row of experience {experience}, which the last run "
                "saved in the library but was stopped before writing here"
            )
        else:
            pending.unlink()
    if not csv_path.exists():
        return [], messages
    rows = read_trials(csv_path)
    if experience > 0 and rows and _experience(rows[-1]) > experience:
        kept = [r for r in rows if _experience(r) <= experience]
        if (_experience(kept[-1]) if kept else 0) == experience:
            atomic_write_text(csv_path, rows_to_csv(kept))
            messages.append(
                f"{csv_path}: dropped {len(rows) - len(kept)} row(s) beyond the library's "
                f"experience {experience} (a run stopped before saving the library after "
                "those trials)"
            )
            rows = kept
    last = _experience(rows[-1]) if rows else 0
    if last == experience:
        return rows, messages
    if last < experience:
        problem = f"ends at experience {last} but the case library is at {experience}"
        problem += ": rows are missing"
    else:
        problem = f"holds trials up to experience {last}, not this case library's ({experience})"
    raise InputError(
        f"{csv_path}: {problem}, so its trials cannot continue there; move it away or "
        "choose another output directory to continue the library, or start afresh"
    )


PLAN_FILE = "run.json"
"""What the run writing an output directory was asked (``OUT/run.json``), so that the same
command after an interruption finishes it rather than starting another."""

MAX_PLAN_BYTES = 64 * 2**10
"""A ``run.json`` larger than this is not one of ours (it is ignored)."""


@dataclass(frozen=True)
class RunPlan:
    """A run's promise, recorded in ``OUT/run.json`` before its first trial: ``trials``
    trials from experience ``start_experience``; ``command`` is what else makes a rerun
    "the same command" (world, seed, mode, library, configuration digest); ``finished``
    once its last trial is written."""

    start_experience: int
    trials: int
    command: dict[str, Any]
    finished: bool = False

    @property
    def target(self) -> int:
        """The experience the run ends at."""
        return self.start_experience + self.trials


def read_plan(out: Path) -> RunPlan | None:
    """The plan recorded in ``out`` (``None``: none, or not a readable one — an unreadable
    plan only means an interrupted run is not recognised as one, never a wrong row)."""
    path = out / PLAN_FILE
    try:
        if not path.is_file() or path.stat().st_size > MAX_PLAN_BYTES:
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
        plan = RunPlan(
            int(data["start_experience"]),
            int(data["trials"]),
            dict(data["command"]),
            bool(data["finished"]),
        )
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None
    return plan if plan.start_experience >= 0 and plan.trials >= 1 else None


def write_plan(out: Path, plan: RunPlan) -> None:
    """Record ``plan`` in ``out`` (atomically)."""
    data = {
        "start_experience": plan.start_experience,
        "trials": plan.trials,
        "finished": plan.finished,
        "command": plan.command,
    }
    atomic_write_text(out / PLAN_FILE, json.dumps(data, indent=2, sort_keys=True) + "\n")
