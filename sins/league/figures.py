"""The league's figures: learning curves per family with their bands, and the league
chart (arms × families, late time relative to the fixed gains)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from sins.league.suite import Suite


def learning_curves(suite: Suite, trials: pd.DataFrame, path: Path) -> Path:
    """Per family, each arm's median time per trial over worlds and learners, with the
    band between the quartiles; written to ``path`` (PNG, atomically)."""
    import matplotlib.pyplot as plt

    from sins.viz.plots import save_figure, text_of

    n = len(suite.families)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.6), squeeze=False)
    for ax, family in zip(axes[0], suite.families, strict=True):
        held = trials[trials["family"] == family.name]
        for arm in family.arms:
            times = held[held["arm"] == arm.label].groupby("trial")["time"]
            q = times.describe()[["25%", "50%", "75%"]]
            x = q.index.to_numpy()
            ax.plot(x, q["50%"].to_numpy(), label=text_of(arm.label), lw=1.5)
            ax.fill_between(x, q["25%"].to_numpy(), q["75%"].to_numpy(), alpha=0.15)
        ax.set_title(text_of(family.name))
        ax.set_xlabel("trial")
        ax.set_ylabel("time (s)")
    axes[0][-1].legend(fontsize="small", loc="upper right")
    fig.tight_layout()
    save_figure(fig, path)
    return path


def league_chart(suite: Suite, table: pd.DataFrame, path: Path) -> Path:
    """Arms × families: each arm's late median over the fixed gains' (a ``tuned`` arm,
    else a ``fixed`` one; over the reference's without either), as a coloured grid with
    the numbers (green faster, red slower; an arm none of whose late trials reached the
    goal says so)."""
    import matplotlib.pyplot as plt

    from sins.viz.plots import save_figure, text_of

    families = [f.name for f in suite.families]
    arms = list(dict.fromkeys(a.label for f in suite.families for a in f.arms))
    column = "vs_fixed" if table["vs_fixed"].notna().any() else "ratio"
    grid = np.full((len(arms), len(families)), math.nan)
    success = np.full_like(grid, math.nan)
    for j, family in enumerate(families):
        for i, arm in enumerate(arms):
            row = table[(table["family"] == family) & (table["arm"] == arm)]
            value = float(row[column].iloc[0]) if len(row) else math.nan
            grid[i, j] = 1.0 if column == "ratio" and arm == suite.reference else value
            success[i, j] = float(row["late_success"].iloc[0]) if len(row) else math.nan
    fig, ax = plt.subplots(figsize=(2.4 + 1.3 * len(families), 1.2 + 0.45 * len(arms)))
    from matplotlib.colors import TwoSlopeNorm

    finite = grid[np.isfinite(grid)]
    low = min(0.9, float(finite.min())) if finite.size else 0.9
    high = max(1.1, float(finite.max())) if finite.size else 1.1
    norm = TwoSlopeNorm(vcenter=1.0, vmin=low, vmax=high)  # green faster, red slower
    image = ax.imshow(grid, cmap="RdYlGn_r", norm=norm, aspect="auto")
    for (i, j), v in np.ndenumerate(grid):
        label = "" if not math.isfinite(v) else f"{v:.2f}"
        if success[i, j] == 0.0:
            label = "none reach\nthe goal"
        ax.text(j, i, label, ha="center", va="center", fontsize="small")
    ax.set_xticks(range(len(families)), [text_of(f) for f in families], rotation=30, ha="right")
    ax.set_yticks(range(len(arms)), [text_of(a) for a in arms])
    what = "the fixed gains" if column == "vs_fixed" else text_of(suite.reference)
    ax.set_title(f"late median time relative to {what}")
    fig.colorbar(image, ax=ax, shrink=0.8)
    fig.tight_layout()
    save_figure(fig, path)
    return path
