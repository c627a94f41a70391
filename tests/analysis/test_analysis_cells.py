"""One cell numbering in a results folder (issue 31): the analysis keeps the sweep's own
cell numbers (``cells.csv``'s) when they group the trials as the factors do."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from sins.analysis.data import describe_study
from sins.analysis.notes import Notes


def _trials(cells: list[int]) -> pd.DataFrame:
    """Four cells (mode × a numeric factor) × 2 learners × 3 experience levels, numbered
    by ``cells`` in the sweep's order (``mode`` outermost, as a grid lists it)."""
    rows = []
    combos = [("sins", 1.0), ("sins", 2.0), ("momentum", 1.0), ("momentum", 2.0)]
    rng = np.random.default_rng(3)
    for cell, (mode, interval) in zip(cells, combos, strict=True):
        for learner in range(2):
            for experience in (1, 2, 3):
                rows.append({"cell": cell, "learner": learner, "experience": experience,
                             "time": float(80 + rng.random() * 10), "mode": mode,
                             "learner.control_interval": interval})
    return pd.DataFrame(rows)


def test_the_sweeps_cell_numbers_are_kept() -> None:
    frame = _trials([0, 1, 2, 3])  # the sweep's: sins cells first, unlike a sorted order
    study = describe_study(frame, Path("trials.csv"), notes=(notes := Notes()))
    first = study.trials.drop_duplicates("cell").set_index("cell")
    assert first.loc[0, "mode"] == "sins" and first.loc[2, "mode"] == "momentum"
    assert not any("cell" in text for text in notes.lines())


def test_cell_numbers_that_do_not_match_the_factors_are_replaced_with_a_note() -> None:
    frame = _trials([0, 0, 1, 1])  # two combinations under one number
    study = describe_study(frame, Path("trials.csv"), notes=(notes := Notes()))
    assert study.trials["cell"].nunique() == 4
    assert any("does not match the factors' cells" in text for text in notes.lines())
