"""Figures: a world, trial paths (paper Fig. 10), learning curves, an animated trial.

All functions draw with matplotlib's Agg backend and write PNG (or GIF) files
atomically.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.ticker import FixedLocator, MaxNLocator
from numpy.typing import NDArray

from sins.errors import InputError
from sins.fileio import atomic_write_bytes
from sins.sim.world import World

#: Radius (m) of the goal marker drawn in figures.
GOAL_MARKER_RADIUS = 0.5
#: Trials a running median spans; drawn only when there are more trials than this.
RUNNING_MEDIAN = 5
MAX_LABELLED_TRIALS = 12
"""Up to this many trials, a trial axis has a tick at every trial."""


def save_figure(fig: Figure, path: Path, dpi: int = 120) -> None:
    """Render ``fig`` to PNG bytes and write them atomically (``path`` must end in .png)."""
    if Path(path).suffix.lower() != ".png":
        plt.close(fig)
        raise InputError(f"{path}: figures are written as PNG; use a .png file name")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def axis_labels(world: World) -> tuple[str, str]:
    """The x and y labels of a figure of ``world``: metres and, for a world imported from a
    map, how they relate to the map's frame (world = map − offset), so a point of the
    figure can be found on the map (``sins world show`` labels its axes so too)."""
    if world.map is None:
        return "x (m)", "y (m)"
    ox, oy = world.map.offset
    return (f"x (m) = map x {'+' if ox <= 0 else '−'} {abs(ox):g}",
            f"y (m) = map y {'+' if oy <= 0 else '−'} {abs(oy):g}")


def draw_world(ax: Axes, world: World, robot_radius: float | None = None) -> None:
    """Arena, obstacles (black), walls, start (square) and goal (hollow circle); the axes
    labelled by :func:`axis_labels`.

    The start and goal carry legend labels (``start``, ``goal``); call ``ax.legend()``.
    """
    ax.add_patch(plt.Rectangle((0, 0), world.width, world.height, fill=False, lw=1.5, ec="black"))
    for x, y, r in world.circles:
        ax.add_patch(Circle((x, y), r, color="black"))
    for line in world.walls:
        ax.plot(line[:, 0], line[:, 1], color="black", lw=3, solid_capstyle="butt")
    ax.plot(*world.start, marker="s", color="tab:green", ms=8, label="start")
    ax.add_patch(Circle(tuple(world.goal), GOAL_MARKER_RADIUS, fill=False, ec="tab:red", lw=2,
                        label="goal"))
    if robot_radius:
        ax.add_patch(Circle(tuple(world.start), robot_radius, fill=False, ec="tab:green"))
    ax.set_xlim(-0.5, world.width + 0.5)
    ax.set_ylim(-0.5, world.height + 0.5)
    ax.set_aspect("equal")
    xlabel, ylabel = axis_labels(world)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)


def plot_world(world: World, path: Path, robot_radius: float | None = None) -> None:
    """Draw one world to a PNG."""
    fig, ax = plt.subplots(figsize=(6, 6 * world.height / world.width + 0.5))
    draw_world(ax, world, robot_radius)
    kind = "" if world.name == world.kind else f"{world.kind}: "
    ax.set_title(text_of(f"{world.name} ({kind}{world.contents()})"))
    handles, names = ax.get_legend_handles_labels()
    if world.circles.shape[0]:
        handles.append(Line2D([], [], marker="o", color="black", ls="none", ms=7))
        names.append("obstacle")
    if world.walls:
        handles.append(Line2D([], [], color="black", lw=3, solid_capstyle="butt"))
        names.append("wall")
    ax.legend(handles, names, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3,
              fontsize=8, frameon=False)
    save_figure(fig, path)


def text_of(value: object) -> str:
    """Data-derived text (world names) for a figure: one line, ``$`` escaped (no mathtext)."""
    return " ".join(str(value).split()).replace("$", r"\$")


def plot_paths(
    world: World,
    paths: Sequence[NDArray[np.float64]],
    labels: Sequence[str],
    path: Path,
    times: Sequence[float] | None = None,
    title: str | None = None,
) -> None:
    """World with each trial's path (paper Fig. 10); with ``times``, the time of each trial
    beside it (integer trial ticks; a running median only with more than
    :data:`RUNNING_MEDIAN` trials). The right panel is titled "time per trial", which is
    true of a static run too: it is a learning curve only if the run learns."""
    ncols = 2 if times is not None else 1
    fig, axes = plt.subplots(
        1, ncols, figsize=(7.0 * ncols, 6), squeeze=False, layout="constrained"
    )
    ax = axes[0, 0]
    draw_world(ax, world)
    cmap = plt.get_cmap("viridis")
    for i, (p, label) in enumerate(zip(paths, labels, strict=True)):
        colour = cmap(i / max(1, len(paths) - 1))
        ax.plot(p[:, 0], p[:, 1], color=colour, lw=1.2, label=label)
    if len(paths) <= 8:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9)
    elif paths:
        mappable = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(1, len(paths)))
        fig.colorbar(mappable, ax=ax, fraction=0.046, pad=0.02, label="trial")
    ax.set_title(text_of(title or f"{world.name}: paths"))
    if times is not None:
        ax2 = axes[0, 1]
        x = np.arange(1, len(times) + 1)
        ax2.plot(x, times, marker="o", color="tab:blue", label="time of the trial")
        k = RUNNING_MEDIAN
        if len(times) > k:
            window = np.array([np.median(times[max(0, i - k + 1) : i + 1])
                               for i in range(len(times))])
            ax2.plot(x, window, color="tab:red", lw=2, label=f"running median of {k}")
            ax2.legend(fontsize=8)
        ax2.set_xlabel("trial")
        ax2.set_ylabel("time (s; the time limit if the goal was not reached)")
        ax2.set_title("time per trial")
        set_trial_ticks(ax2.xaxis, x)
        ax2.set_xlim(0.5, len(times) + 0.5)
        ax2.grid(alpha=0.3)
    save_figure(fig, path)


def set_trial_ticks(axis: Axis, trials: Sequence[int] | NDArray[np.int64]) -> None:
    """Whole-number ticks on a trial axis: every trial when there are few (``MaxNLocator``
    falls back to fractions when the view holds fewer than two whole numbers), else a
    whole-number locator."""
    if 0 < len(trials) <= MAX_LABELLED_TRIALS:
        axis.set_major_locator(FixedLocator([float(t) for t in trials]))
    else:
        axis.set_major_locator(MaxNLocator(integer=True))


def plot_case(
    case: NDArray[np.float64],
    input_labels: Sequence[str],
    output_labels: Sequence[str],
    path: Path,
    title: str,
) -> None:
    """One case as the paper's Fig. 3: the eight time histories (inputs above, in blue;
    schema parameters, the outputs, below, in red), values normalised to [0, 1] against the
    association index. A legend and the y label say so."""
    d = case.shape[1]
    fig, axes = plt.subplots(d, 1, figsize=(6.5, 1.1 * d + 1.2), sharex=True, squeeze=False,
                             layout="constrained")
    x = np.arange(case.shape[0])
    labels = [*input_labels, *output_labels]
    for i, ax in enumerate(axes[:, 0]):
        colour = "tab:blue" if i < len(input_labels) else "tab:red"
        ax.plot(x, case[:, i], marker="o", ms=3, color=colour)
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel(labels[i], rotation=0, ha="right", va="center", fontsize=8)
        ax.set_yticks([0, 1])
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("association (oldest → newest)")
    axes[-1, 0].xaxis.set_major_locator(MaxNLocator(integer=True))
    fig.supylabel("normalised value (0 = minimum, 1 = maximum of its range)", fontsize=8)
    handles = [Line2D([], [], color="tab:blue", marker="o", ms=3,
                      label="input: what the robot senses"),
               Line2D([], [], color="tab:red", marker="o", ms=3,
                      label="output: schema parameter it sets")]
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(text_of(title), fontsize=10)
    save_figure(fig, path)


MAX_TRACE_TRIALS = 10
"""Trials one trace figure draws side by side; of a longer trace, the last this many."""


def _runs(times: NDArray[np.float64]) -> list[tuple[float, float]]:
    """The control intervals ending at ``times`` (1 s each) as merged ``(start, end)``
    spans: a trial of 300 bad intervals is one band, not 300 patches per panel."""
    spans: list[tuple[float, float]] = []
    for t in np.sort(times):
        if spans and t - 1.0 <= spans[-1][1]:
            spans[-1] = (spans[-1][0], t)
        else:
            spans.append((t - 1.0, t))
    return spans


def _flag(column: Any) -> NDArray[np.bool_]:
    return np.asarray(column.astype(str).isin(["True", "true", "1"]).to_numpy(), dtype=bool)


def plot_trace(frame: Any, path: Path, experience: int | None = None) -> list[int]:
    """A learner's control cycles (``sins trace plot``): the four gains in use, the reward
    1 − ρ with bad intervals shaded and the learning decisions marked, and the case in
    use. ``frame`` is a trace (:func:`sins.cbr.trace.read_trace`).

    Every traced trial is drawn, one after the other on one time axis and labelled by its
    experience, so what a case learned in one trial can be followed into the next (the
    case numbers are the library's, the same across trials); of more than
    :data:`MAX_TRACE_TRIALS`, the last that many. ``experience`` draws that trial alone.
    Returns the experiences drawn."""
    from sins.agent.params import PARAM_LABELS, PARAM_NAMES

    n_params = len(PARAM_NAMES)
    trials = sorted(int(e) for e in frame["experience"].unique())
    if experience is not None and experience not in trials:
        raise InputError(
            f"the trace holds no trial of experience {experience} "
            f"(it holds {trials[0]}–{trials[-1]})"
        )
    drawn = trials[-MAX_TRACE_TRIALS:] if experience is None else [experience]
    fig, axes = plt.subplots(
        n_params + 2, 1, figsize=(10 + 0.6 * (len(drawn) - 1), 9), sharex=True,
        layout="constrained",
    )
    offset, cycles, marked = 0.0, 0, set()
    for number, chosen in enumerate(drawn):
        t = frame[frame["experience"] == chosen]
        cycles += len(t)
        time = offset + t["time"].to_numpy(dtype=float)
        for ax in axes:
            for a, b in _runs(time[~_flag(t["good"])]):
                ax.axvspan(a, b, color="tab:red", alpha=0.08, lw=0)
        for ax, name in zip(axes[:n_params], PARAM_NAMES, strict=True):
            ax.step(time, t[f"used_{name}"], where="pre", color="tab:blue", lw=1.2)
        ax = axes[n_params]
        first = number == 0
        ax.plot(time, t["reward"], color="black", lw=1, label="reward 1 − ρ" if first else None)
        ax.plot(time, t["expected"], color="tab:green", lw=1,
                label="expected reward of the gains" if first else None)
        marks = (
            ("explore", (t["action"] == "explore").to_numpy(), "v", "tab:red"),
            ("reinforce", (t["action"] == "reinforce").to_numpy(), ".", "tab:blue"),
            ("create", _flag(t["created"]), "*", "tab:orange"),
            ("extend", _flag(t["extended"]), "^", "tab:purple"),
        )
        for label, m, marker, colour in marks:
            if m.any():
                ax.scatter(time[m], np.full(m.sum(), 1.05), marker=marker, s=14, c=colour,
                           label=None if label in marked else label)
                marked.add(label)
        axes[n_params + 1].step(time, t["case"], where="pre", color="tab:gray", lw=1)
        end = float(time.max())
        if len(drawn) > 1:
            axes[0].text((offset + end) / 2, 1.02, f"E = {chosen}", ha="center",
                         va="bottom", fontsize=8, transform=axes[0].get_xaxis_transform())
            if not first:
                for a in axes:
                    a.axvline(offset, color="black", lw=0.8, ls="--")
        offset = end
    for ax, name in zip(axes[:n_params], PARAM_NAMES, strict=True):
        ax.set_ylabel(PARAM_LABELS[name], fontsize=8)
        ax.grid(alpha=0.3)
    ax = axes[n_params]
    ax.set_ylim(-0.05, 1.12)
    ax.set_ylabel("reward", fontsize=8)
    ax.legend(fontsize=7, ncol=6, loc="lower left", framealpha=0.9)
    ax.grid(alpha=0.3)
    ax = axes[n_params + 1]
    ax.set_ylabel("case", fontsize=8)
    ax.grid(alpha=0.3)
    if len(drawn) > 1:
        ax.set_xlabel("time (s), the trials one after the other (dashed: a new trial, "
                      "E: its experience); red bands: bad intervals")
        which = f"trials of experience {drawn[0]}–{drawn[-1]}"
    else:
        ax.set_xlabel("time in trial (s); red bands: bad intervals")
        which = f"trial of experience {drawn[0]}"
    fig.suptitle(f"learner trace, {which} ({cycles} control intervals)")
    save_figure(fig, path)
    return drawn
