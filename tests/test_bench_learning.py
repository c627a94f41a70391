"""``benchmarks/learning.py``'s story table: each learner's share of the league's
headroom per family, read from the league's ``league.csv``."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from benchmarks import learning as bench


def test_the_story_reads_the_shares_and_late_medians(tmp_path: Path) -> None:
    rows = [
        {"family": f, "arm": a, "late_median": 80.0 + k,
         "headroom_share": math.nan if f == "mixed" else 0.25 * k}
        for f in (*bench.STORY_FAMILIES, "barn") for k, a in enumerate(bench.STORY_ARMS)
    ]
    pd.DataFrame(rows).to_csv(tmp_path / "league.csv", index=False)
    lines, shares = bench.headroom_story(tmp_path)
    assert lines[0] == "| learner | clutter15 | narrow | mixed | traps |"
    by_arm = {line.split(" | ")[0].lstrip("| "): line for line in lines[2:-1]}
    assert list(by_arm) == list(bench.STORY_ARMS)
    assert by_arm["SINS (directed)"].endswith(
        "| 50% (82.0 s) | 50% (82.0 s) | 82.0 s | 50% (82.0 s) |")
    assert set(shares) == set(bench.STORY_FAMILIES)  # barn has no share column
    assert shares["clutter15"]["fixed"] == 0.25 * bench.STORY_ARMS.index("fixed")
    bench._plot_story(shares, tmp_path / "story.png")
    assert (tmp_path / "story.png").read_bytes()[:4] == b"\x89PNG"


def test_without_a_league_it_says_how_to_make_one(tmp_path: Path) -> None:
    lines, shares = bench.headroom_story(tmp_path / "nothing")
    assert "make bench-league" in lines[0] and shares == {}
