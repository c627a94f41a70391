"""The learning benchmark's machinery: world sets, arms (navigators) and their runs.

An *arm* is one navigator: SINS under a configuration (dotted-path overrides of the
defaults, optionally started from given gains), or fixed gains. An arm is run as
``learners`` independent learners × ``trials`` trials in each world of a set; learner
``i`` in world ``w`` gets a seed spawned from (root seed, world, ``i``) whatever the arm,
so arms are compared on common random numbers (the same trial seeds), and adding an arm
or a world reseeds nothing else.

World sets are generated, not shipped: ``dev`` (seeds 201–204) is what the learning
variants were designed on; ``test`` (seeds 101–104) is what they are judged on and
nothing was ever tuned on. Fixed gains are grid-tuned on ``worlds/clutter15.yaml``
(seed 7), a third world.

Run ``python -m benchmarks.learnlab --set dev --arm paper --arm default`` for a quick
comparison of named arms (see :data:`ARMS`); ``--arm 'default:learner.max_cases=5'`` adds
overrides, ``--arm 'fixed@0.3,2,0.5,10'`` runs fixed gains.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import os
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sins.agent.params import PARAM_NAMES, SchemaParams
from sins.agent.trials import NUMERICS
from sins.cbr.learner import SinsLearner
from sins.config import SinsConfig, resolve_preset
from sins.engine import LearnerJob, run_lockstep
from sins.learners import Learner, make_learner
from sins.learners.fixed import FixedGains
from sins.sim.generate import generate_clutter
from sins.sim.world import World, load_world
from sins.sweep.factors import set_path

ROOT = Path(__file__).resolve().parent.parent
TUNING_WORLD = ROOT / "worlds" / "clutter15.yaml"

WORLD_SETS: dict[str, tuple[tuple[float, int, float], ...]] = {
    # (clutter, seed, min_gap)
    "dev": ((0.15, 201, 1.0), (0.15, 202, 1.0), (0.15, 203, 1.0), (0.15, 204, 1.0)),
    "test": ((0.15, 101, 1.0), (0.15, 102, 1.0), (0.15, 103, 1.0), (0.15, 104, 1.0)),
    # Dense clutter: at 20 % the generator narrows the 1 m gap where placement jams
    # (here to 0.81, 0.9, 1.0 and 0.9 m), close to the robot's 0.68 m width.
    "narrow": ((0.20, 301, 1.0), (0.20, 302, 1.0), (0.20, 303, 1.0), (0.20, 304, 1.0)),
}

GRID: dict[str, tuple[float, ...]] = {
    "obstacle_gain": (0.1, 0.3, 0.6, 1.0),
    "goal_gain": (0.5, 1.25, 2.0),
    "noise_gain": (0.1, 0.5, 1.0),
    "noise_persistence": (3.0, 10.0),
}


@dataclass(frozen=True)
class Arm:
    """One navigator: SINS with ``overrides`` (dotted config paths), or fixed ``gains``
    (``learner: {kind: fixed}``: the overrides' learner settings do not apply to it)."""

    name: str
    overrides: dict[str, Any] = field(default_factory=dict)
    fixed: bool = False

    def config(self, gains: Sequence[float] | None = None) -> SinsConfig:
        data: dict[str, Any] = {}
        for path, value in self.overrides.items():
            set_path(data, path, value)
        if self.fixed:
            set_path(data, "learner.kind", "fixed")
        if gains is not None:
            data["params"] = dict(zip(PARAM_NAMES, (float(g) for g in gains), strict=True))
        return SinsConfig.model_validate(resolve_preset(data, self.name))


DEFAULT_GAINS = tuple(SinsConfig().params.to_params().as_array())
ARMS: dict[str, dict[str, Any]] = {
    "default": {},
    "paper": {"preset": "paper"},
    "reset": {"learner.memory": "reset"},
    "frozen5": {"learner.memory": "frozen", "learner.freeze_after": 5},
}
"""Named SINS arms for ``--arm NAME[:path=value,…][@G_o,G_g,G_n,P_n]`` (``fixed``: fixed
gains, the defaults unless given)."""


def world_set(name: str) -> list[World]:
    if name == "tuning":
        return [load_world(TUNING_WORLD)]
    return [generate_clutter(c, s, min_gap=g) for c, s, g in WORLD_SETS[name]]


def arm_seed(root: int, *keys: object) -> int:
    digest = hashlib.sha256(repr(keys).encode()).digest()
    key = tuple(int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4))
    return int(np.random.SeedSequence(root, spawn_key=key).generate_state(1)[0])


LearnerArgs = tuple[Arm, tuple[float, ...] | None, World, int, int]
"""An arm, its fixed gains (or ``None``), a world, a seed and a number of trials."""

BATCH = 64
"""Most learners one pool task runs in lockstep (``sins.engine``)."""


def _run_learners(batch: Sequence[LearnerArgs]) -> list[dict[str, Any]]:
    """Learners in lockstep (:func:`sins.engine.run_lockstep`): each one's numbers are
    those of ``iter_trials`` for it alone."""
    jobs, learners = [], []
    for arm, gains, world, seed, trials in batch:
        config = arm.config(gains if not arm.fixed else None)
        learner: Learner
        if arm.fixed:
            assert gains is not None
            fixed = FixedGains(config)
            fixed.params = SchemaParams(*gains)
            learner = fixed
        else:
            learner = make_learner(config)
        learners.append(learner)
        jobs.append(LearnerJob(world, config, learner, trials, seed))
    outs = []
    for learner, records in zip(learners, run_lockstep(jobs), strict=True):
        out: dict[str, Any] = {
            "time": [r.result.time for r in records],
            "reached": [float(r.result.reached) for r in records],
            "n_cases": [r.n_cases for r in records],
            "mean_len": [r.mean_case_length for r in records],
        }
        if isinstance(learner, SinsLearner):
            out["stats"] = [vars(learner.stats)]
        outs.append(out)
    return outs


def _run_learner(args: LearnerArgs) -> dict[str, Any]:
    """One learner: :func:`_run_learners` of one."""
    return _run_learners([args])[0]


def map_learners(pool: ProcessPoolExecutor, tasks: Sequence[LearnerArgs]) -> list[dict[str, Any]]:
    """``_run_learner`` over ``tasks`` in order, as batches of up to :data:`BATCH` spread
    over the pool's workers."""
    workers = max(1, getattr(pool, "_max_workers", 1))
    size = max(1, min(BATCH, -(-len(tasks) // workers)))
    batches = [tasks[i : i + size] for i in range(0, len(tasks), size)]
    return [out for outs in pool.map(_run_learners, batches) for out in outs]


@dataclass
class ArmResult:
    """Arrays ``(worlds, learners, trials)``."""

    time: np.ndarray
    reached: np.ndarray
    n_cases: np.ndarray
    mean_len: np.ndarray
    stats: list[dict[str, int]]

    def early_late(self, early: int = 5, late: int = 5) -> tuple[float, float]:
        return float(np.median(self.time[..., :early])), float(np.median(self.time[..., -late:]))


CACHE = ROOT / "out" / "bench-cache"
"""Finished arms, keyed by everything that shapes them, so a report can be rebuilt
without rerunning (delete the folder to start afresh)."""
CACHE_HITS: list[str] = []
"""Names of the arms this process read from :data:`CACHE` (for the report's header)."""


def run_arm(
    pool: ProcessPoolExecutor,
    arm: Arm,
    worlds: Sequence[World],
    *,
    learners: int,
    trials: int,
    seed: int,
    gains: Sequence[float] | None = None,
) -> ArmResult:
    g = tuple(float(x) for x in gains) if gains is not None else None
    key = hashlib.sha256(
        repr(
            (
                NUMERICS,
                arm.fixed,
                arm.config(g if not arm.fixed else None).model_dump_json(),
                g,
                [(w.name, w.seed, w.clutter, w.circles.tobytes()) for w in worlds],
                learners,
                trials,
                seed,
            )
        ).encode()
    ).hexdigest()[:20]
    cached = CACHE / f"{key}.npz"
    if cached.exists():
        CACHE_HITS.append(arm.name)
        with np.load(cached, allow_pickle=False) as z:
            return ArmResult(z["time"], z["reached"], z["n_cases"], z["mean_len"], [])
    result = _run_arm(pool, arm, worlds, g, learners=learners, trials=trials, seed=seed)
    CACHE.mkdir(parents=True, exist_ok=True)
    tmp = cached.with_suffix(".tmp.npz")
    np.savez(
        tmp,
        time=result.time,
        reached=result.reached,
        n_cases=result.n_cases,
        mean_len=result.mean_len,
    )
    tmp.replace(cached)
    return result


def _run_arm(
    pool: ProcessPoolExecutor,
    arm: Arm,
    worlds: Sequence[World],
    g: tuple[float, ...] | None,
    *,
    learners: int,
    trials: int,
    seed: int,
) -> ArmResult:
    tasks = [
        (arm, g, w, arm_seed(seed, w.name, w.seed, i), trials)
        for w in worlds
        for i in range(learners)
    ]
    results = map_learners(pool, tasks)

    def stack(key: str) -> np.ndarray:
        return np.array([r[key] for r in results]).reshape(len(worlds), learners, trials)

    return ArmResult(
        stack("time"),
        stack("reached"),
        stack("n_cases"),
        stack("mean_len"),
        [s for r in results for s in r.get("stats", [])],
    )


def grid_tune(
    pool: ProcessPoolExecutor, world: World, *, seed: int, trials: int = 3
) -> tuple[tuple[float, ...], float]:
    """The best fixed gains of :data:`GRID` on ``world`` (median of ``trials`` trials)."""
    grid = list(itertools.product(*GRID.values()))
    arms = [Arm(f"grid{i}", fixed=True) for i in range(len(grid))]
    tasks = [
        (a, g, world, arm_seed(seed, "grid", i), trials)
        for i, (a, g) in enumerate(zip(arms, grid, strict=True))
    ]
    scores = [float(np.median(r["time"])) for r in map_learners(pool, tasks)]
    best = int(np.argmin(scores))
    return grid[best], scores[best]


def parse_overrides(text: str, sep: str = ",") -> dict[str, Any]:
    """``path=value`` items separated by ``sep`` as dotted-path overrides, each value read
    as YAML (``yaml.safe_load``); an item without ``=`` is a ``ValueError``."""
    import yaml

    overrides: dict[str, Any] = {}
    for item in filter(None, text.split(sep)):
        path, eq, value = item.partition("=")
        if not eq:
            raise ValueError(f"{item!r} is not PATH=VALUE")
        overrides[path] = yaml.safe_load(value)
    return overrides


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", default="dev", choices=[*WORLD_SETS, "tuning"])
    parser.add_argument("--arm", action="append", default=[], help="NAME or NAME:path=v,path=v")
    parser.add_argument("--learners", type=int, default=8)
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    worlds = world_set(args.set)
    with ProcessPoolExecutor(args.workers) as pool:
        for spec in args.arm:
            head, _, gain_text = spec.partition("@")
            name, _, rest = head.partition(":")
            gains = [float(v) for v in gain_text.split(",")] if gain_text else None
            overrides = {**ARMS.get(name, {}), **parse_overrides(rest)}
            fixed = name == "fixed"
            arm = Arm(spec, overrides, fixed=fixed)
            t0 = time.perf_counter()
            r = run_arm(
                pool,
                arm,
                worlds,
                learners=args.learners,
                trials=args.trials,
                seed=args.seed,
                gains=gains if gains else (DEFAULT_GAINS if fixed else None),
            )
            e, late = r.early_late()
            per_world = " ".join(
                f"{np.median(r.time[w, :, :5]):.0f}>{np.median(r.time[w, :, -5:]):.0f}"
                for w in range(len(worlds))
            )
            print(
                f"{spec:60s} early {e:6.1f} late {late:6.1f} ratio {late / e:.3f} "
                f"reached {100 * r.reached.mean():5.1f}% cases {np.median(r.n_cases[..., -1]):.0f} "
                f"[{per_world}] {time.perf_counter() - t0:.0f}s",
                flush=True,
            )


if __name__ == "__main__":
    main()
