"""One SINS learner in a trap, traced: its path and gains at trial 1 and trial 10.

``python -m benchmarks.trap_trace [--config FILE|NAME] [--set PATH=VALUE …] [--seed N]
[--out PNG]`` runs one
learner for ten trials in ``worlds/box-canyon.yaml`` with every control cycle recorded
(what ``sins run --trace`` records) and draws, for the first and the last trial, the path
(over the time spent per cell, when the avoid-past schema is on) and the four gains
against time, bad intervals shaded. docs/design.md (*Traps*) reads
the figure.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from sins.agent.params import PARAM_LABELS, PARAM_NAMES
from sins.agent.trials import iter_trials
from sins.cbr.learner import SinsLearner
from sins.cbr.trace import TraceRecorder
from sins.config import SinsConfig, load_config, parse_yaml
from sins.sim.world import World, load_world
from sins.sweep.factors import set_path
from sins.viz.plots import draw_world, save_figure

ROOT = Path(__file__).resolve().parent.parent
WORLD = ROOT / "worlds" / "box-canyon.yaml"
TRIALS = 10


def _draw_memory(ax: Any, path: np.ndarray, cell: float, dt: float, world: World) -> None:
    """Shade the seconds the robot spent per avoid-past cell this trial (a path has a row
    per step): what its memory holds at the end, on the world's grid of cells rather than
    the memory's own origin."""
    xs = np.arange(0.0, world.width + cell, cell)
    ys = np.arange(0.0, world.height + cell, cell)
    seconds = np.histogram2d(path[:, 0], path[:, 1], bins=(xs, ys))[0] * dt
    shaded = np.ma.masked_equal(seconds.T, 0.0)
    mesh = ax.pcolormesh(xs, ys, shaded, cmap="Oranges", vmin=0.0, alpha=0.8, zorder=0)
    plt.colorbar(mesh, ax=ax, shrink=0.7, label="seconds per cell (avoid-past memory)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=None, help="configuration file or shipped name")
    parser.add_argument(
        "--set", action="append", default=[], help="a dotted override, learner.stuck_window=10"
    )
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "trap-trace.png")
    args = parser.parse_args()
    config = load_config(args.config)
    if args.set:
        data = config.model_dump()
        for item in args.set:
            path, _, value = item.partition("=")
            set_path(data, path, parse_yaml(value, "--set"))
        config = SinsConfig.model_validate(data)
    world = load_world(WORLD)
    learner = SinsLearner(config)
    recorder = TraceRecorder()
    learner.on_cycle = recorder
    records = list(iter_trials(world, config, learner, trials=TRIALS, seed=args.seed))
    rows = recorder.rows
    shown = (1, TRIALS)
    fig, axes = plt.subplots(
        1 + len(PARAM_NAMES),
        len(shown),
        figsize=(11, 11),
        layout="constrained",
        gridspec_kw={"height_ratios": [2.2, 1, 1, 1, 1]},
    )
    for col, experience in enumerate(shown):
        rec = records[experience - 1]
        ax = axes[0, col]
        draw_world(ax, world)
        past = config.navigator.avoid_past
        if past.gain > 0.0:
            _draw_memory(ax, rec.result.path, past.cell, config.robot.dt, world)
        ax.plot(rec.result.path[:, 0], rec.result.path[:, 1], color="tab:blue", lw=1)
        verdict = f"goal in {rec.result.time:.0f} s" if rec.result.reached else "not reached"
        ax.set_title(f"trial {experience}: {verdict}", fontsize=10)
        cycles = [r for r in rows if r["experience"] == experience]
        time = np.array([r["time"] for r in cycles])
        bad = np.array([not r["good"] for r in cycles])
        for row, name in enumerate(PARAM_NAMES, start=1):
            ax = axes[row, col]
            for x in time[bad]:
                ax.axvspan(x - 1.0, x, color="tab:red", alpha=0.08, lw=0)
            ax.step(time, [r[f"used_{name}"] for r in cycles], where="pre", lw=1)
            low, high = getattr(config.ranges, name)
            ax.set_ylim(low, high)
            ax.set_ylabel(PARAM_LABELS[name], fontsize=8)
            ax.grid(alpha=0.3)
        axes[-1, col].set_xlabel("time in trial (s); red bands: bad intervals")
    name = ", ".join([args.config or "default", *args.set])
    fig.suptitle(f"one SINS learner ({name}, seed {args.seed}) in {world.name}", fontsize=11)
    save_figure(fig, args.out)
    reached = sum(r.result.reached for r in records)
    print(f"wrote {args.out} (reached the goal in {reached} of {TRIALS} trials)")


if __name__ == "__main__":
    main()
