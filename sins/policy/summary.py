"""What ``sins policy show`` prints of a policy file: a few lines and the table of its
numbers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sins.agent.params import PARAM_LABELS, PARAM_NAMES
from sins.agent.perception import INPUT_LABELS, INPUT_NAMES
from sins.policy.file import load_policy


def policy_summary(path: Path) -> tuple[list[str], list[list[str]]]:
    """The policy file at ``path`` (validated) as lines — its kind, task, the gains at the
    centre of the inputs and how it was found — and a table (header row first): per gain
    its range, b, and W's column of each input."""
    policy = load_policy(path)
    task = policy.task
    inputs = INPUT_NAMES[task.representation]
    centre = policy.gains(np.full(len(inputs), 0.5))
    kind = "fixed gains" if policy.kind == "fixed" else "a situation-dependent policy σ(W·x + b)"
    gains = ", ".join(
        f"{PARAM_LABELS[n]} {v:.3g}" for n, v in zip(PARAM_NAMES, centre.tolist(), strict=True)
    )
    lines = [f"{path}: {kind}; deploy it with learner.kind: {policy.learner}"]
    if policy.kind == "fixed":
        lines.append(f"gains: {gains}")
    else:
        lines.append(f"inputs x: {', '.join(INPUT_LABELS[n] for n in inputs)} over "
                     f"{task.seconds:g} s intervals (Obstacle-Density within "
                     f"{task.obstacle_radius:g} m)")
        lines.append(f"gains at x = 0.5: {gains}")
    training = policy.training
    worlds = [str(w.get("name", "?")) for w in training.get("worlds", []) if isinstance(w, dict)]
    if worlds:
        lines.append(
            f"found by {training.get('search', '?')}: {training.get('generations', '?')} "
            f"generations × {training.get('population', '?')} candidates × "
            f"{training.get('episodes', '?')} episodes in {len(worlds)} world(s) "
            f"({', '.join(worlds[:8])}{', …' if len(worlds) > 8 else ''}), seed "
            f"{training.get('seed', '?')}"
        )
    evaluation = training.get("evaluation")
    if isinstance(evaluation, dict):
        lines.append(
            f"on fresh episodes of those worlds: the starting params "
            f"{_seconds(evaluation.get('start_time'))}, this policy "
            f"{_seconds(evaluation.get('policy_time'))} (mean time)"
        )
    header = ["gain", "range", "b", *(INPUT_LABELS[n] for n in inputs)]
    rows = [header]
    for k, name in enumerate(PARAM_NAMES):
        low, high = policy.ranges[k].tolist()
        weights = [f"{w:+.3f}" for w in policy.weights[k].tolist()]
        rows.append([PARAM_LABELS[name], f"[{low:g}, {high:g}]", f"{policy.bias[k]:+.3f}",
                     *weights])
    return lines, rows


def _seconds(value: object) -> str:
    return f"{value:.1f} s" if isinstance(value, int | float) else "?"
