"""Sonar speed: CPU µs per robot-step of ``RayCaster.cast_many`` for one robot and for a
batch of 64, in the 15 % world and in an imported map, optionally against another
implementation of ``RayCaster`` (e.g. an earlier ``sins/sim/sonar.py``, one ``cast`` per
robot).

    python -m benchmarks.bench_sonar [--baseline path/to/old_sonar.py]

Origins are random free points (the robot fits there), a fresh set for every step, so
consecutive steps share no cell (no locality to help); the caster's tables are built by
a first pass over every origin before any timing (steady state). Times are
``thread_time`` (CPU of this thread, not the waits for a core on a shared machine),
medians of ``--rounds`` runs.
"""

from __future__ import annotations

import argparse
import importlib.util
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

from sins.config import SinsConfig
from sins.sim.sonar import RayCaster, ring_directions
from sins.sim.world import World, load_world

WORLDS = Path(__file__).resolve().parent.parent / "worlds"
BATCH = 64
STEPS = 64
"""Robot-steps per timed run: ``STEPS`` steps of ``BATCH`` robots."""


def free_points(
    world: World, rng: np.random.Generator, n: int, clearance: float
) -> NDArray[np.float64]:
    """``n`` random points at least ``clearance`` from every disc, wall and the edge."""
    probe = RayCaster(
        world.width, world.height, world.circles, world.segments()[4:],
        ring_directions(72)[1], clearance + 1e-3,
    )  # fmt: skip
    found: list[NDArray[np.float64]] = []
    while sum(len(f) for f in found) < n:
        points = rng.uniform(clearance, [world.width - clearance, world.height - clearance], (n, 2))
        found.append(points[probe.cast_many(points).min(axis=1) > clearance])
    return np.vstack(found)[:n]


def caster_for(module: ModuleType, world: World, max_range: float) -> object:
    """The module's ``RayCaster`` for ``world`` and the 24-sonar ring."""
    _, dirs = ring_directions(24)
    return module.RayCaster(
        world.width, world.height, np.ascontiguousarray(world.circles),
        np.ascontiguousarray(world.segments()[4:]), dirs, max_range,
    )  # fmt: skip


def per_robot_step(run: Callable[[], None], robot_steps: int, rounds: int) -> float:
    """Median CPU µs per robot-step of ``rounds`` calls of ``run``."""
    run()  # warm: every cell built, the kernel compiled
    times = []
    for _ in range(rounds):
        t0 = time.thread_time()
        run()
        times.append((time.thread_time() - t0) / robot_steps * 1e6)
    return statistics.median(times)


def measure(module: ModuleType, path: Path, rounds: int, batched: bool) -> dict[str, float]:
    """µs per robot-step at B = 1 and (if ``batched``) B = 64 in the world at ``path``."""
    world = load_world(path)
    robot = SinsConfig().robot
    max_range = robot.sonar.max_range + robot.radius
    points = free_points(world, np.random.default_rng(0), BATCH * STEPS, robot.radius)
    steps = points.reshape(STEPS, BATCH, 2)
    caster = caster_for(module, world, max_range)

    def one_at_a_time() -> None:
        cast = caster.cast  # type: ignore[attr-defined]
        for origin in points:
            cast(origin)

    result = {"B=1": per_robot_step(one_at_a_time, len(points), rounds)}
    if batched:
        out = np.empty((BATCH, 24))

        def batches() -> None:
            cast_many = caster.cast_many  # type: ignore[attr-defined]
            for origins in steps:
                cast_many(origins, out=out)

        result[f"B={BATCH}"] = per_robot_step(batches, len(points), rounds)
    return result


def load_module(path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location("baseline_sonar", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, help="a sonar.py whose RayCaster.cast to time too")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args()
    import sins.sim.sonar as current

    print(f"CPU: {cpu_name()} ({platform.machine()})")
    runs = f"{BATCH * STEPS} robot-steps per run, median of {args.rounds} runs"
    print(f"{runs}, CPU µs per robot-step\n")
    print("| world | implementation | B = 1 | B = 64 |")
    print("|---|---|---:|---:|")
    for name in ("clutter15", "turtlebot3"):
        path = WORLDS / f"{name}.yaml"
        now = measure(current, path, args.rounds, batched=True)
        print(f"| {name} | cast_many (compiled) | {now['B=1']:.2f} | {now[f'B={BATCH}']:.2f} |")
        if args.baseline:
            old = measure(load_module(args.baseline), path, args.rounds, batched=False)
            print(f"| {name} | baseline cast | {old['B=1']:.2f} | — |")


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


if __name__ == "__main__":
    main()
