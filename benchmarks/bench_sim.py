"""Simulator speed: one robot in the 15 % world, sonar and schemas included.

Reports simulated seconds per wall second (median of repeated runs) and where the
time goes (per-step cost of each stage, measured alone on recorded states); then the
cost of a step in an imported occupancy-grid map (the TurtleBot3 world, hundreds of
wall segments) against the same step in the 15 % world; then the cost of a simulated
second of whole trials in a warehouse map (thousands of short wall segments) against the
15 % world's.

    python -m benchmarks.bench_sim [--map | --warehouse]
"""

from __future__ import annotations

import statistics
import tempfile
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

from sins.agent.navigator import Navigator
from sins.agent.params import SchemaParams
from sins.agent.trials import run_one_trial, trial_rng
from sins.cbr.learner import SinsLearner
from sins.cbr.settings import SinsSettings
from sins.config import SinsConfig
from sins.learners import Learner
from sins.learners.fixed import FixedGains
from sins.maps.importer import import_map
from sins.maps.warehouse import (
    WAREHOUSE_CORNER,
    WAREHOUSE_RESOLUTION,
    save_map,
    warehouse_grid,
)
from sins.sim.simbody import SimBody
from sins.sim.world import World, load_world

WORLD = Path(__file__).resolve().parent.parent / "worlds" / "clutter15.yaml"
MAP_WORLD = Path(__file__).resolve().parent.parent / "worlds" / "turtlebot3.yaml"
MAP_TARGET = 2.0
"""A step in an imported map may cost at most this many steps of the 15 % world."""
WAREHOUSE_TARGET = 1.5
"""A simulated second in the warehouse map may cost at most this many of the 15 % world's."""


def realtime_factor(
    config: SinsConfig, learner_factory: Callable[[], Learner], repeats: int = 5
) -> tuple[list[float], list[float]]:
    """Simulated seconds per wall second and per CPU second of ``repeats`` trials.

    CPU time (of this thread) excludes time spent waiting for a core while other
    processes run on this shared machine; wall time includes it.
    """
    world = load_world(WORLD)
    wall_f, cpu_f = [], []
    for k in range(repeats):
        learner = learner_factory()
        t0, c0 = time.perf_counter(), time.thread_time()
        result = run_one_trial(world, config, learner, trial_rng(1, k + 1))
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
        wall_f.append(result.time / wall)
        cpu_f.append(result.time / cpu)
    return wall_f, cpu_f


def stage_costs(config: SinsConfig) -> dict[str, float]:
    """Microseconds per step of each stage, measured alone."""
    world = load_world(WORLD)
    rng = np.random.default_rng(0)
    body = SimBody(world, config.robot, rng)
    nav = Navigator(config.navigator, body.v_max, rng, dt=body.dt)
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


def step_profile(path: Path, config: SinsConfig, steps: int = 3000) -> dict[str, float]:
    """CPU µs per step of sonar (``sense``), motor schemas and pymunk (``act``) while the
    static navigator drives from the world's start, each call timed in place (a world
    loaded afresh: its ray caster starts cold)."""
    world = load_world(path)
    rng = np.random.default_rng(0)
    body = SimBody(world, config.robot, rng)
    nav = Navigator(config.navigator, body.v_max, rng, dt=body.dt)
    params = config.params.to_params()
    spent = {"sense": 0.0, "schemas": 0.0, "act": 0.0}
    clock = time.thread_time
    for _ in range(steps):
        t0 = clock()
        percept = body.sense()
        t1 = clock()
        velocity = nav.step(percept, world.goal, params).velocity
        t2 = clock()
        body.act(velocity)
        t3 = clock()
        spent["sense"] += t1 - t0
        spent["schemas"] += t2 - t1
        spent["act"] += t3 - t2
    return {k: v / steps * 1e6 for k, v in spent.items()}


def tour_sonar(path: Path, config: SinsConfig) -> float:
    """CPU µs per ``sense`` along a lawnmower tour of the free space (0.05 m a step, rows
    0.5 m apart, only where the robot fits) by a fresh body: every wall-grid cell it
    enters is built on the way, the worst case for the wall grid."""
    world = load_world(path)
    probe = SimBody(load_world(path), config.robot, np.random.default_rng(0))  # its own caster
    r = config.robot.radius
    xs = np.arange(r, world.width - r, 0.05)
    tour = []
    for k, y in enumerate(np.arange(r, world.height - r, 0.5)):
        for x in xs if k % 2 == 0 else xs[::-1]:
            point = np.array([x, y])
            if probe.fleet.caster.cast(point).min() > r + 0.05:  # room for the robot here
                tour.append(point)
    body = SimBody(world, config.robot, np.random.default_rng(0))
    t0 = time.thread_time()
    for point in tour:
        body.fleet.position[0] = point  # teleported: sonar only
        body.sense()
    return (time.thread_time() - t0) / len(tour) * 1e6


def caster_build(path: Path, config: SinsConfig) -> float:
    """CPU ms to make a world's ray caster (a small map's wall cells are all built then:
    ``sins.sim.sonar.EAGER_WALL_TERMS``), once per world per process."""
    from sins.sim.sonar import RayCaster, ring_directions

    world = load_world(path)
    _, directions = ring_directions(config.robot.sonar.count)
    reach = config.robot.sonar.max_range + config.robot.radius
    t0 = time.thread_time()
    RayCaster(world.width, world.height, world.circles, world.segments()[4:], directions, reach)
    return (time.thread_time() - t0) * 1e3


def map_section(config: SinsConfig, rounds: int = 5) -> str:
    """The imported-map row next to the 15 % world's, with the ratio of their step costs."""
    worlds = {"clutter15": WORLD, "turtlebot3": MAP_WORLD}
    runs: dict[str, list[dict[str, float]]] = {name: [] for name in worlds}
    tours: dict[str, list[float]] = {name: [] for name in worlds}
    builds: dict[str, list[float]] = {name: [] for name in worlds}
    for _ in range(rounds):  # interleaved, so both see the same machine noise
        for name, path in worlds.items():
            runs[name].append(step_profile(path, config))
            tours[name].append(tour_sonar(path, config))
            builds[name].append(caster_build(path, config))
    med = {
        name: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for name, rs in runs.items()
    }
    total = {name: sum(m.values()) for name, m in med.items()}
    physics = {name: m["sense"] + m["act"] for name, m in med.items()}
    tour = {name: statistics.median(t) for name, t in tours.items()}
    worst = {name: tour[name] + med[name]["schemas"] + med[name]["act"] for name in worlds}
    lines = [
        "## A step in an imported map",
        "",
        "`worlds/turtlebot3.yaml` (`sins world import` of the TurtleBot3 map shipped in "
        "`worlds/maps/`) next to `worlds/clutter15.yaml`: CPU µs per step (medians of "
        f"{rounds} interleaved runs of 3,000 steps of the static navigator from the start), "
        "sonar ray casting and pymunk each timed in place. *Tour*: the sonar along a "
        "lawnmower tour of all the free space by a fresh body (each wall-grid cell built as it "
        "is entered: the worst case), and the step with that sonar.",
        "",
        "| world | wall segments | obstacles | sonar | schemas | pymunk | step | "
        "× clutter15 | sonar, tour | step, tour | × clutter15 | target | caster built (ms) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, path in worlds.items():
        world = load_world(path)
        m = med[name]
        ratio = total[name] / total["clutter15"]
        ratio_tour = worst[name] / worst["clutter15"]
        lines.append(
            f"| {name} | {len(world.segments())} | {world.circles.shape[0]} | "
            f"{m['sense']:.1f} | {m['schemas']:.1f} | {m['act']:.1f} | {total[name]:.1f} | "
            f"**{ratio:.2f}×** | {tour[name]:.1f} | {worst[name]:.1f} | **{ratio_tour:.2f}×** | "
            f"{'' if name == 'clutter15' else f'≤ {MAP_TARGET:g}×'} | "
            f"{statistics.median(builds[name]):.1f} |"
        )
    ratio_physics = physics["turtlebot3"] / physics["clutter15"]
    lines += [
        "",
        f"Sonar and pymunk alone: {ratio_physics:.2f}× the 15 % world's. The ray caster tests "
        "each ray only against the wall segments that can be in its path from the robot's "
        "0.25 m cell, nearest first (`sins.sim.sonar.RayCaster`, a compiled kernel); a map "
        "this small has every cell built when its caster is made (*caster built*: once per "
        "world and process, shared by every trial in it), so the tour no longer pays for "
        "building cells; pymunk keeps its default bounding-box tree (its spatial hash "
        "measured slower here).",
    ]
    return "\n".join(lines) + "\n"


def warehouse_world(directory: Path, seed: int = 0) -> Path:
    """The synthetic warehouse (:func:`sins.maps.warehouse.warehouse_grid`, 286 × 423
    cells at 0.05 m) saved as a ``map_server`` map in ``directory`` and imported as
    ``sins world import`` does, from one corner of the map to the other: the world file."""
    blocked = warehouse_grid(seed=seed)
    rows, cols = blocked.shape
    res = WAREHOUSE_RESOLUTION
    path = save_map(blocked, directory / "warehouse.yaml", res)
    c = WAREHOUSE_CORNER
    output = directory / "warehouse-world.yaml"
    import_map(path, (c, c), (cols * res - c, rows * res - c), output=output)
    return output


def trial_costs(world: World, config: SinsConfig, trials: int) -> list[float]:
    """CPU ms per simulated second of ``trials`` fixed-gains trials in ``world`` (seed 1),
    one after the other as ``sins run --learner fixed`` runs them: the first in a world
    not used before (its sonar tables built as the robot enters their cells, its pymunk
    space made), the others in what the first left."""
    costs = []
    for k in range(trials):
        cpu = time.thread_time()
        result = run_one_trial(world, config, FixedGains(config), trial_rng(1, k + 1))
        costs.append((time.thread_time() - cpu) * 1e3 / result.time)
    return costs


def warehouse_section(config: SinsConfig, rounds: int = 5, trials: int = 4) -> str:
    """The warehouse map's cost per simulated second next to the 15 % world's."""
    first: dict[str, list[float]] = {"clutter15": [], "warehouse": []}
    later: dict[str, list[float]] = {"clutter15": [], "warehouse": []}
    with tempfile.TemporaryDirectory() as tmp:
        paths = {"clutter15": WORLD, "warehouse": warehouse_world(Path(tmp))}
        segments = {name: len(load_world(path).segments()) for name, path in paths.items()}
        for path in paths.values():  # compiled, and the fleet's Python warmed
            run_one_trial(load_world(path), config, FixedGains(config), trial_rng(1, 1))
        for _ in range(rounds):  # interleaved, so both see the same machine noise
            for name, path in paths.items():
                costs = trial_costs(load_world(path), config, trials)
                first[name].append(costs[0])
                later[name].extend(costs[1:])
    med_first = {name: statistics.median(v) for name, v in first.items()}
    med_later = {name: statistics.median(v) for name, v in later.items()}
    lines = [
        "## A warehouse map",
        "",
        "A synthetic warehouse (`sins.maps.warehouse.warehouse_grid`: 286 × 423 cells at "
        "0.05 m, rows of dashed shelving, free aisles) saved as a `map_server` map and "
        "imported (`sins.maps.importer.import_map`, as `sins world import`), next to "
        "`worlds/clutter15.yaml`: CPU ms per simulated second of fixed-gains trials "
        f"(`learner: fixed`), {trials} in a row in a world just loaded, {rounds} "
        "interleaved rounds; medians. *First trial*: it makes the world's pymunk space and "
        "builds the sonar tables of the cells it enters; *later trials*: what a run's "
        "other trials cost.",
        "",
        "| world | wall segments | first trial | × clutter15 | later trials | × clutter15 "
        "| target |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in paths:
        lines.append(
            f"| {name} | {segments[name]:,} | {med_first[name]:.2f} | "
            f"**{med_first[name] / med_first['clutter15']:.2f}×** | {med_later[name]:.2f} | "
            f"**{med_later[name] / med_later['clutter15']:.2f}×** | "
            f"{'' if name == 'clutter15' else f'≤ {WAREHOUSE_TARGET:g}×'} |"
        )
    lines += [
        "",
        "A trial's robot is a fleet of its own, its pymunk space taken from those the "
        "world's earlier fleets left (`sins.sim.fleet`): only the first trial makes the "
        "static segments. The sonar finds a wall cell's candidates among those of its 2 m "
        "tile (`sins.sim.sonar.WALL_TILE_CELLS`), both by compiled loops.",
    ]
    return "\n".join(lines) + "\n"


def run(rounds: int = 3) -> str:
    config = SinsConfig()
    learn_cfg = config.model_copy(update={"learner": SinsSettings(max_cases=50)})

    def warm() -> SinsLearner:
        # A learner holding 50 cases: learn for a few trials first.
        learner = SinsLearner(learn_cfg)
        world = load_world(WORLD)
        k = 0
        while learner.library.n_cases < 50 and k < 40:
            k += 1
            run_one_trial(world, learn_cfg, learner, trial_rng(99, k))
        return learner

    warmed = warm()
    arms: dict[str, tuple[list[float], list[float]]] = {"static": ([], []), "sins": ([], [])}
    for _ in range(rounds):  # interleaved, so both arms see the same machine noise
        for name, cfg, factory in (
            ("static", config, lambda: FixedGains(config)),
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
        "This is one robot alone (`sins run`, the robot, the single Gym env): each kernel "
        "is called for a batch of one, so the rest of a static step is the agent loop's "
        "Python bookkeeping and the kernels' call overhead; SINS adds per-step perception "
        "and, once per control interval, the CBR cycle (retrieval, a compiled scan: "
        "*Retrieval kernel* below; learning). Many robots at once: *The batched engine*.",
        "",
    ]
    return "\n".join(lines) + "\n" + map_section(config) + "\n" + warehouse_section(config)


if __name__ == "__main__":
    import sys

    if "--map" in sys.argv:
        print(map_section(SinsConfig()))
    elif "--warehouse" in sys.argv:
        print(warehouse_section(SinsConfig()))
    else:
        print(run())
