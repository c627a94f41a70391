"""Human-readable views of a case library (``sins library show`` / ``plot``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from sins.agent.params import PARAM_LABELS, PARAM_NAMES
from sins.agent.perception import INPUT_LABELS, INPUT_NAMES
from sins.cbr.library import CaseLibrary
from sins.errors import InputError, param

#: What the columns of :func:`library_summary`'s rows mean (shown under the table).
COLUMNS_CAPTION = (
    "used: times retrieved as the best case. match mean/sd: its match score then (paper 4.2: "
    "mean squared difference from the recent inputs; 0 is perfect, lower is better); a match "
    "worse than mean + sd is poor. pred mean: mean error of its predictions of the next "
    "inputs (lower is better); one within mean + sd lets the case grow."
)


def library_summary(lib: CaseLibrary, limit: int = 20) -> tuple[list[str], list[dict[str, Any]]]:
    """Header lines and one row per case (the ``limit`` most used); the columns are
    explained by :data:`COLUMNS_CAPTION`."""
    s = lib.shape
    n = lib.n_cases
    head = [
        f"cases: {n} of {s.max_cases} (max case size {s.max_case_size})",
        f"representation: {s.representation} "
        f"({', '.join(INPUT_LABELS[i] for i in INPUT_NAMES[s.representation])})",
        f"experience: {lib.experience} trials",
        f"mean case length: {lib.mean_length:.2f}",
        "ranges: "
        + ", ".join(f"{k} {list(v)}" for k, v in zip(PARAM_NAMES, s.ranges, strict=True)),
    ]
    head.append(_dead_ends_line(lib))
    if n:
        used = lib.match_used[:n]
        head.append(f"retrievals: {int(used.sum())} (most used case: {int(used.max())})")
    order = np.argsort(-lib.match_used[:n], kind="stable")[:limit]
    rows = [
        {
            "case": int(i),
            "length": int(lib.lengths[i]),
            "used": int(lib.match_used[i]),
            "match mean": f"{lib.match_mean[i]:.4f}",
            "match sd": f"{np.sqrt(max(lib.match_var[i], 0.0)):.4f}",
            "pred mean": f"{lib.pred_mean[i]:.4f}",
        }
        for i in order
    ]
    return head, rows


def _dead_ends_line(lib: CaseLibrary) -> str:
    """What the library keeps of a world's dead ends (``navigator.avoid_past.keep``)."""
    kept, place = lib.dead_ends, lib.dead_ends_place
    if not place or kept.origin is None:
        return "dead ends: none kept"
    where = json.loads(place)
    world = str(where.get("world", "?"))
    shown = world[:12] + "…" if len(world) == 64 else world  # a digest, or a robot's room
    return (
        f"dead ends: {kept.cells.shape[0]} cells of {where.get('cell', '?')} m holding "
        f"{float(kept.time.sum()):.1f} s (world {shown})"
    )


def plot_library_case(lib: CaseLibrary, path: Path, case: int | None = None) -> int:
    """Draw case ``case`` (default: the most used) as Fig. 3; returns its index."""
    from sins.viz.plots import plot_case

    if lib.n_cases == 0:
        raise InputError("the library holds no cases yet")
    if case is None:
        case = int(np.argmax(lib.match_used[: lib.n_cases]))
    if not 0 <= case < lib.n_cases:
        raise InputError(f"{param('case')} {case}: the library has cases 0..{lib.n_cases - 1}")
    rep = lib.shape.representation
    plot_case(
        lib.cases[case, : lib.lengths[case]],
        [INPUT_LABELS[i] for i in INPUT_NAMES[rep]],
        [PARAM_LABELS[p] for p in PARAM_NAMES],
        path,
        title=f"case {case}: {lib.lengths[case]} associations, used {lib.match_used[case]} times",
    )
    return case
