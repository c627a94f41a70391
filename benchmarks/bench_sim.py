"""Simulator speed: one robot in the 15 % world, sonar and schemas included.

Reports simulated seconds per wall second (median of repeated runs) and where the
time goes (per-step cost of each stage, measured alone on recorded states).
"""

from __future__ import annotations

import statistics
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

from sins.cbr.tuner import SinsTuner
from sins.config import CBRConfig, SinsConfig
from sins.navigator import Navigator
from sins.params import SchemaParams
from sins.sim.body import SimBody
from sins.sim.world import load_world
from sins.trial import StaticTuner, Tuner
from sins.trials import run_one_trial, trial_rng

WORLD = Path(__file__).resolve().parent.parent / "worlds" / "clutter15.yaml"


def realtime_factor(
    config: SinsConfig, tuner_factory: Callable[[], Tuner], repeats: int = 5
) -> tuple[list[float], list[float]]:
    """Simulated seconds per wall second and per CPU second of ``repeats`` trials.

    CPU time (of this thread) excludes time spent waiting for a core while other
    processes run on this shared machine; wall time includes it.
    """
    world = load_world(WORLD)
    wall_f, cpu_f = [], []
    for k in range(repeats):
        tuner = tuner_factory()
        t0, c0 = time.perf_counter(), time.thread_time()
        result = run_one_trial(world, config, tuner, trial_rng(1, k + 1))
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        wall_f.append(result.time / wall)
        cpu_f.append(result.time / cpu)
    return wall_f, cpu_f


def stage_costs(config: SinsConfig) -> dict[str, float]:
    """Microseconds per step of each stage, measured alone."""
    world = load_world(WORLD)
    rng = np.random.default_rng(0)
    body = SimBody(world, config.robot, rng)
    nav = Navigator(config.navigator, body.v_max, rng)
    params = SchemaParams()
    percept = body.sense()
    n = 5000
    out = {
        "sonar ray cast (sense)": timeit.timeit(body.sense, number=n) / n * 1e6,
        "motor schemas": timeit.timeit(lambda: nav.step(percept, world.goal, params), number=n)
        / n
        * 1e6,
    }
    v = np.array([0.01, 0.0])
    out["pymunk step + odometry (act)"] = timeit.timeit(lambda: body.act(v), number=n) / n * 1e6
    return out


def run(rounds: int = 3) -> str:
    config = SinsConfig()
    learn_cfg = config.model_copy(update={"cbr": CBRConfig(max_cases=50)})

    def warm() -> SinsTuner:
        # A learner holding 50 cases: learn for a few trials first.
        tuner = SinsTuner(learn_cfg)
        world = load_world(WORLD)
        k = 0
        while tuner.library.n_cases < 50 and k < 40:
            k += 1
            run_one_trial(world, learn_cfg, tuner, trial_rng(99, k))
        return tuner

    warmed = warm()
    arms: dict[str, tuple[list[float], list[float]]] = {"static": ([], []), "sins": ([], [])}
    for _ in range(rounds):  # interleaved, so both arms see the same machine noise
        for name, cfg, factory in (
            ("static", config, lambda: StaticTuner(config.params.to_params())),
            ("sins", learn_cfg, lambda: warmed),
        ):
            wall, cpu = realtime_factor(cfg, factory)
            arms[name][0].extend(wall)
            arms[name][1].extend(cpu)
    stages = stage_costs(config)
    steps_per_s = 1.0 / config.robot.dt
    med = {k: (statistics.median(w), statistics.median(c)) for k, (w, c) in arms.items()}
    n = len(arms["static"][0])
    lines = [
        "## Simulator speed",
        "",
        f"World `worlds/clutter15.yaml`, dt = {config.robot.dt} s, "
        f"{config.robot.sonar.count} sonars, one core; {rounds} interleaved rounds of the same "
        f"5 trials per agent ({n} trials each). Real-time factor = simulated seconds per "
        "wall second, and per CPU second of the simulating thread (which leaves out time "
        "spent waiting for a core on this shared machine).",
        "",
        "| agent | median (wall) | median (CPU) | range (wall) | target |",
        "|---|---|---|---|---|",
    ]
    for name, label, target in (
        ("static", "static navigator", "≥ 2,000×"),
        ("sins", f"SINS learner, {warmed.library.n_cases} cases", "≥ 1,000×"),
    ):
        w = arms[name][0]
        lines.append(
            f"| {label} | **{med[name][0]:,.0f}×** | {med[name][1]:,.0f}× | "
            f"{min(w):,.0f}–{max(w):,.0f}× | {target} |"
        )
    lines += [
        "",
        "Where the time goes (µs per step, each stage timed alone):",
        "",
        "| stage | µs / step |",
        "|---|---|",
    ]
    for name, us in stages.items():
        lines.append(f"| {name} | {us:.1f} |")
    total = sum(stages.values())
    static_step = 1e6 / (med["static"][0] * steps_per_s)
    sins_step = 1e6 / (med["sins"][0] * steps_per_s)
    lines += [
        f"| sum of these stages | {total:.1f} |",
        f"| a whole static step (from the median) | {static_step:.1f} |",
        f"| a whole SINS step (retrieval and learning every 10th step) | {sins_step:.1f} |",
        "",
        "The rest of a static step is the agent loop's Python bookkeeping; SINS adds "
        "per-step perception and, once per control interval, retrieval (about 0.1 ms for "
        "50 cases, mostly fixed per-call cost) and learning.",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(run())
