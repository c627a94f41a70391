"""What the paper reports: its numbers (``paper.yaml`` beside this module), read once.

Everything compared against the paper — the reproduction report (``sins reproduce``), the
synthetic truth of the analysis tests, the benchmarks — reads this one file, each entry
with the section, table, equation or figure it comes from; nothing in the code restates
a number of the paper.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import yaml

PAPER_FILE = Path(__file__).with_name("paper.yaml")


@functools.cache
def paper() -> dict[str, Any]:
    """The reference numbers as a nested mapping (a fresh copy is not made: don't mutate)."""
    with PAPER_FILE.open(encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    if not isinstance(data, dict) or data.get("version") != 1:
        raise ValueError(f"{PAPER_FILE}: not a version-1 reference file")
    return data


def table2() -> dict[str, float]:
    """Table 2's coefficient values by term name (``experience``, ``max_cases^2``, …)."""
    return {term: float(row["value"]) for term, row in paper()["study1"]["table2"].items()}
