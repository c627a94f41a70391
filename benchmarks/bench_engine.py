"""The batched engine (``sins.engine``): learners per CPU second in lockstep, against the
sequential path before it (the code of :data:`BASELINE`, run from ``git archive`` in a
subprocess in the same run) and the sequential path now; study 1 end to end; memory per
worker; where a lockstep step's time goes; the avoid-past kernel alone; the vector env.

Every arm runs the same learners (default configuration, ``worlds/clutter15.yaml``,
fresh learners, seeds 0, 1, …, :data:`TRIALS` trials each). Trials differ in length, so
the ratios are of CPU µs per simulated step; trials per CPU second are given beside them.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sins.agent.trials import iter_trials
from sins.config import SinsConfig
from sins.engine import LearnerJob, run_lockstep
from sins.learners import make_learner, with_learner
from sins.sim.world import load_world

ROOT = Path(__file__).resolve().parent.parent
WORLD = ROOT / "worlds" / "clutter15.yaml"
BASELINE = "bc3febd"
"""The last commit before the batched engine: its sequential path is "before"."""
TRIALS = 3
ROUNDS = 5
TARGETS = {"static": 20.0, "sins": 10.0}
"""Trials per CPU second over the sequential path before the engine (issue 18)."""

_SEQUENTIAL = """
import json, sys, time
from pathlib import Path
from sins.config import SinsConfig
from sins.sim.world import load_world
from sins.trials import iter_trials
from sins.cbr.tuner import SinsTuner
from sins.trial import StaticTuner
world = load_world(Path(sys.argv[1]))
kind, learners, trials = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
config = SinsConfig()
if kind == "static":
    config = config.model_copy(update={"cbr": config.cbr.model_copy(update={"enabled": False})})
def tuner():
    return StaticTuner(config.params.to_params()) if kind == "static" else SinsTuner(config)
list(iter_trials(world, config, tuner(), trials=1, seed=99))  # warm up
steps = n = 0
cpu = time.process_time()
for seed in range(learners):
    for record in iter_trials(world, config, tuner(), trials=trials, seed=seed):
        steps += record.result.steps
        n += 1
print(json.dumps({"cpu": time.process_time() - cpu, "steps": steps, "trials": n}))
"""
"""The sequential path as the :data:`BASELINE` commit has it, run in that commit's tree
(its own module names and tuners: ``sins.trials``, ``sins.cbr.tuner``, ``cbr.enabled``):
not this tree's API, and not to be migrated with it."""


def config_of(kind: str) -> SinsConfig:
    """The default configuration, with fixed gains for ``kind`` ``"static"``."""
    config = SinsConfig()
    if kind == "static":
        return with_learner(config, "fixed")
    return config


def baseline_tree(root: Path, commit: str = BASELINE) -> Path | None:
    """The files of ``commit`` (:data:`BASELINE`) under ``root`` (``None`` without git
    history)."""
    tree = root / commit
    tree.mkdir()
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=False
    )
    if archive.returncode != 0:
        return None
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive.stdout, check=True)
    return tree


def before(tree: Path, kind: str, learners: int) -> dict[str, float]:
    """The baseline's sequential path, in a subprocess importing the baseline's package."""
    out = subprocess.run(
        [sys.executable, "-c", _SEQUENTIAL, str(WORLD), kind, str(learners), str(TRIALS)],
        capture_output=True,
        text=True,
        check=True,
        cwd=tree,
        env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "1"},
    )
    result: dict[str, float] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def sequential(kind: str, learners: int) -> dict[str, float]:
    """This code's sequential path: ``iter_trials``, one learner after another."""
    world, config = load_world(WORLD), config_of(kind)
    list(iter_trials(world, config, make_learner(config), trials=1, seed=99))
    steps = n = 0
    cpu = time.process_time()
    for seed in range(learners):
        for record in iter_trials(world, config, make_learner(config), trials=TRIALS, seed=seed):
            steps += record.result.steps
            n += 1
    return {"cpu": time.process_time() - cpu, "steps": steps, "trials": n}


def lockstep(kind: str, learners: int) -> dict[str, float]:
    """The engine: ``learners`` learners in one lockstep run."""
    world, config = load_world(WORLD), config_of(kind)
    run_lockstep([LearnerJob(world, config, make_learner(config), 1, 99)])
    jobs = [LearnerJob(world, config, make_learner(config), TRIALS, s) for s in range(learners)]
    cpu = time.process_time()
    records = run_lockstep(jobs)
    cpu = time.process_time() - cpu
    flat = [r for rs in records for r in rs]
    return {"cpu": cpu, "steps": sum(r.result.steps for r in flat), "trials": len(flat)}


def per_step(m: dict[str, float]) -> float:
    return m["cpu"] / m["steps"] * 1e6


def speed_section() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        tree = baseline_tree(Path(tmp))
        arms: dict[str, Callable[[str], dict[str, float]]] = {
            "sequential now": lambda kind: sequential(kind, 4),
            "lockstep, 1": lambda kind: lockstep(kind, 1),
            "lockstep, 16": lambda kind: lockstep(kind, 16),
            "lockstep, 64": lambda kind: lockstep(kind, 64),
        }
        if tree is not None:
            arms = {"before (sequential)": lambda kind: before(tree, kind, 4), **arms}
        runs: dict[tuple[str, str], list[dict[str, float]]] = {}
        for _ in range(ROUNDS):  # interleaved, so every arm sees the same machine noise
            for kind in ("static", "sins"):
                for name, arm in arms.items():
                    runs.setdefault((kind, name), []).append(arm(kind))
    lines = [
        "## The batched engine",
        "",
        f"CPU µs per simulated step and trials per CPU second (medians of {ROUNDS} interleaved "
        f"rounds; default configuration, `worlds/clutter15.yaml`, fresh learners, {TRIALS} "
        "trials each). *Before*: the sequential path of the code before the engine "
        f"(commit `{BASELINE}`, from `git archive`, in a subprocess of this run). *Lockstep, "
        "B*: B learners in one `sins.engine.run_lockstep`; rows identical to the sequential "
        "path's (`tests/engine`, `tests/sweep/test_sweep_batch.py`). *× before*: the median "
        "of the rounds' own ratios (each round's baseline against the same round's arm, so "
        "that the machine's drift between rounds cancels), with their range.",
        "",
        "| navigator | path | µs / step | trials / CPU s | × before | range | target |",
        "|---|---|---|---|---|---|---|",
    ]
    for kind in ("static", "sins"):
        base: list[float] | None = None
        for name in arms:
            ms = runs[(kind, name)]
            us = statistics.median(per_step(m) for m in ms)
            tps = statistics.median(m["trials"] / m["cpu"] for m in ms)
            if name.startswith("before"):
                base = [per_step(m) for m in ms]
            ratio, spread = "–", ""
            if base is not None:
                ratios = [b / per_step(m) for b, m in zip(base, ms, strict=True)]
                ratio = f"**{statistics.median(ratios):.1f}×**"
                spread = f"{min(ratios):.1f}–{max(ratios):.1f}×"
            target = f"≥ {TARGETS[kind]:g}×" if name == "lockstep, 64" else ""
            label = "fixed gains" if kind == "static" else "SINS (default)"
            lines.append(
                f"| {label} | {name} | {us:.1f} | {tps:.1f} | {ratio} | {spread} | {target} |"
            )
    if "before (sequential)" not in arms:
        lines += ["", "(No git history here: the baseline arm was not run.)"]
    return "\n".join(lines) + "\n"


def study1_section() -> str:
    from sins.sweep import run_sweep

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = run_sweep(ROOT / "experiments" / "study1.yaml", Path(tmp) / "s1", workers=2)
        wall = time.perf_counter() - t0
    peak = max(w.peak_rss for w in summary.workers.values()) / 2**20
    learners = max(w.learners for w in summary.workers.values())
    return "\n".join(
        [
            "## Study 1 end to end",
            "",
            f"`sins sweep experiments/study1.yaml` (2,400 trials) on 2 local workers: "
            f"**{wall:.1f} s** wall (target ≤ 20 s; 2.1 min before the engine, issue 18). "
            f"Peak RSS of a worker: {peak:.0f} MiB, running {learners} learners in batches.",
            "",
        ]
    )


def memory_section() -> str:
    """RSS of one worker process running 1, 16 and 64 learners at once."""
    script = textwrap.dedent(
        """
        import sys
        from pathlib import Path
        import psutil
        from sins.config import SinsConfig
        from sins.engine import LearnerJob, iter_lockstep
        from sins.learners import make_learner
        from sins.sim.world import load_world
        world, config, b = load_world(Path(sys.argv[1])), SinsConfig(), int(sys.argv[2])
        jobs = [LearnerJob(world, config, make_learner(config), 3, s) for s in range(b)]
        rss = 0
        for _ in iter_lockstep(jobs):  # after each trial, while every learner is held
            rss = max(rss, psutil.Process().memory_info().rss)
        print(rss)
        """
    )
    peaks: dict[int, float] = {}
    for b in (1, 16, 64):
        out = subprocess.run(
            [sys.executable, "-c", script, str(WORLD), str(b)],
            capture_output=True, text=True, check=True,
        )
        peaks[b] = int(out.stdout.split()[-1]) / 2**20
    per = (peaks[64] - peaks[1]) / 63
    return "\n".join(
        [
            "## Memory",
            "",
            "Largest RSS, sampled after each trial, of one process running B learners "
            "(3 trials each) in lockstep: "
            + ", ".join(f"B = {b}: {mib:.0f} MiB" for b, mib in peaks.items())
            + f". Each learner beyond the first adds about {per:.2f} MiB (its robot, path "
            "buffer, learner and library); the rest is the interpreter and its libraries, which "
            "a sequential worker pays per process as well.",
            "",
        ]
    )


class StageTimer:
    """Seconds of ``clock`` (this thread's CPU time by default) spent in methods wrapped by
    :meth:`time`, by label."""

    def __init__(self, clock: Callable[[], float] = time.thread_time) -> None:
        self.clock = clock
        self.spent: dict[str, float] = {}
        self._undo: list[Callable[[], None]] = []

    def time(self, owner: Any, name: str, label: str) -> None:
        """Time ``owner.name`` under ``label`` (until :meth:`restore`); rows come in the
        order their labels were first given."""
        original, spent, clock = getattr(owner, name), self.spent, self.clock
        spent.setdefault(label, 0.0)

        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = clock()
            try:
                return original(*args, **kwargs)
            finally:
                spent[label] += clock() - t0

        setattr(owner, name, wrapper)
        self._undo.append(lambda: setattr(owner, name, original))

    def restore(self) -> None:
        """Unwrap every timed method."""
        for undo in self._undo:
            undo()
        self._undo.clear()

    def rows(self, total: float, per: float, rest: str) -> list[str]:
        """Table rows ``| label | µs per unit | share |`` (``per`` units in ``total`` s), the
        untimed remainder as ``rest``, and the total."""
        lines = []
        remainder = total - sum(self.spent.values())
        for label, seconds in [*self.spent.items(), (rest, remainder)]:
            lines.append(f"| {label} | {seconds / per * 1e6:.2f} | {seconds / total:.0%} |")
        lines.append(f"| **total** | **{total / per * 1e6:.2f}** | |")
        return lines


def profile_section(learners: int = 64) -> str:
    """Where a lockstep step of SINS learners goes: each stage timed in place."""
    import sins.engine.lanes as lanes_module
    from sins.agent.avoid_past import PastMemory
    from sins.agent.navigator import NoiseDirections
    from sins.agent.perception import PerceptionBatch
    from sins.cbr.learner import SinsLearner
    from sins.engine.cycles import LaneCycles
    from sins.sim.fleet import Fleet

    world, config = load_world(WORLD), SinsConfig()
    run_lockstep([LearnerJob(world, config, make_learner(config), 1, 99)])
    jobs = [LearnerJob(world, config, make_learner(config), TRIALS, s) for s in range(learners)]
    timer = StageTimer()
    timer.time(Fleet, "ranges", "sonar (one ray-cast call)")
    timer.time(Fleet, "act", "physics: slew, contacts, pymunk step, odometry")
    timer.time(lanes_module, "schemas", "motor schemas (one kernel call)")
    timer.time(NoiseDirections, "advance", "noise persistence")
    timer.time(PastMemory, "advance", "avoid-past memory (one kernel call)")
    timer.time(PerceptionBatch, "add", "perception (one kernel call)")
    timer.time(LaneCycles, "run", "CBR cycles, packed: the lanes due in one call")
    timer.time(SinsLearner, "end_interval", "CBR cycles a learner runs itself (first case …)")
    try:
        t0 = timer.clock()
        records = run_lockstep(jobs)
        total = timer.clock() - t0
    finally:
        timer.restore()
    steps = sum(r.result.steps for rs in records for r in rs)
    lines = [
        f"## Where a lockstep step goes ({learners} SINS learners)",
        "",
        "CPU µs per robot-step of each stage, timed in place (the timers add a little).",
        "",
        "| stage | µs / robot-step | share |",
        "|---|---|---|",
        *timer.rows(total, steps, "the loop's own bookkeeping (numpy, Python)"),
    ]
    return "\n".join(lines) + "\n"


TRIP = 750
"""Steps of one drifting trial in :func:`past_section` (75 s, 30 m)."""
VECTOR_TARGET = 50_000
"""Env steps per CPU second of the vector env at N = 64 (issue 28; issue 18's was 20,000)."""
VECTOR_BASELINES = (
    ("297baad", "before its intervals were batched, issue 28"),
    ("8c07106", "before its episodes' streams were made when first drawn from and a lane's "
     "robot was put back rather than made, stop 38"),
)
"""Earlier trees whose vector env is measured beside this one's in :func:`vector_section`
(commit, what it lacks), oldest first."""

_VECTOR = """
import sys, time
import gymnasium, numpy as np
import sins.gym
from sins.agent.params import normalise
from sins.config import SinsConfig
world, n_envs, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
config = SinsConfig()
action = normalise(config.params.to_params().as_array(), config.ranges.as_array())
venv = gymnasium.make_vec(sins.gym.ENV_ID, num_envs=n_envs,
                          vectorization_mode="vector_entry_point", world=world, config=config)
venv.reset(seed=0)
actions = np.tile(action, (n_envs, 1))
venv.step(actions)
cpu = time.process_time()
for _ in range(steps):
    venv.step(actions)
print(steps * n_envs / (time.process_time() - cpu))
"""
"""The vector env's loop of :func:`vector_section` as a script, for a commit's own tree."""


def vector_before(tree: Path, n_envs: int, steps: int) -> float:
    """Env steps per CPU second of the vector env of an earlier tree (``tree``, one of
    :data:`VECTOR_BASELINES`), in a subprocess importing that tree's package."""
    out = subprocess.run(
        [sys.executable, "-c", _VECTOR, str(WORLD), str(n_envs), str(steps)],
        capture_output=True,
        text=True,
        check=True,
        cwd=tree,
        env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "1"},
    )
    return float(out.stdout.strip().splitlines()[-1])


def vector_section(steps: int = 300) -> str:
    """Env steps per CPU second: the single env in a loop, and the vector env at N = 1, 8,
    64 (fixed gains every interval, ``worlds/clutter15.yaml``); at N = 64 also the vector
    env of each of :data:`VECTOR_BASELINES`, interleaved in the same rounds."""
    import gymnasium
    import numpy as np

    import sins.gym
    from sins.agent.params import normalise

    config = SinsConfig()
    action = normalise(config.params.to_params().as_array(), config.ranges.as_array())
    rates: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        trees = {}
        for commit, _ in VECTOR_BASELINES:
            tree = baseline_tree(Path(tmp), commit)
            if tree is not None:
                vector_before(tree, 64, 10)  # its kernels compiled into its tree's cache
                trees[commit] = tree
        for _ in range(ROUNDS):
            env = gymnasium.make(sins.gym.ENV_ID, world=WORLD, config=config)
            env.reset(seed=0)
            cpu, n = time.process_time(), 0
            for _ in range(steps):
                _, _, terminated, truncated, _ = env.step(action)
                n += 1
                if terminated or truncated:
                    env.reset()
            rates.setdefault("single env", []).append(n / (time.process_time() - cpu))
            for commit, tree in trees.items():
                rates.setdefault(f"vector, N = 64, before (`{commit}`)", []).append(
                    vector_before(tree, 64, steps)
                )
            for n_envs in (1, 8, 64):
                venv = gymnasium.make_vec(
                    sins.gym.ENV_ID, num_envs=n_envs, vectorization_mode="vector_entry_point",
                    world=WORLD, config=config,
                )
                venv.reset(seed=0)
                actions = np.tile(action, (n_envs, 1))
                venv.step(actions)  # compiled kernels loaded
                cpu = time.process_time()
                for _ in range(steps):
                    venv.step(actions)
                rates.setdefault(f"vector, N = {n_envs}", []).append(
                    steps * n_envs / (time.process_time() - cpu)
                )
                venv.close()
    base = statistics.median(rates["single env"])
    befores = "; ".join(f"`{commit}`: {what}" for commit, what in VECTOR_BASELINES)
    lines = [
        "## The vector Gym env",
        "",
        f"Env steps (control intervals) per CPU second, medians of {ROUNDS} runs of {steps} "
        "steps, fixed gains, `worlds/clutter15.yaml`: `gymnasium.make` in a loop against "
        '`gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`; *before*: the '
        f"vector env of an earlier commit ({befores}), from `git archive`, in a subprocess "
        "in the same rounds.",
        "",
        "| env | env steps / CPU s | × single | target |",
        "|---|---|---|---|",
    ]
    for name, values in rates.items():
        rate = statistics.median(values)
        target = f"≥ {VECTOR_TARGET:,}" if name == "vector, N = 64" else ""
        lines.append(f"| {name} | {rate:,.0f} | {rate / base:.1f}× | {target} |")
    paired = []
    for commit in trees:
        ratios = sorted(
            now / then
            for now, then in zip(
                rates["vector, N = 64"], rates[f"vector, N = 64, before (`{commit}`)"],
                strict=True,
            )
        )
        paired.append(
            f"* against `{commit}`: **{statistics.median(ratios):.2f}×** (the median of the "
            f"rounds' own ratios, {ratios[0]:.2f}–{ratios[-1]:.2f}×)."
        )
    if paired:
        lines += ["", "N = 64 against before:", "", *paired]
    return "\n".join(lines) + "\n"


def vector_profile_section(n_envs: int = 64, steps: int = 300) -> str:
    """Where a step of the vector env goes at ``n_envs`` envs (the loop of
    :func:`vector_section`): each stage timed in place, in env steps."""
    import gymnasium
    import numpy as np

    import sins.engine.lanes as lanes_module
    import sins.gym
    from sins.agent.avoid_past import PastMemory
    from sins.agent.intervals import IntervalBook
    from sins.agent.navigator import NoiseDirections
    from sins.agent.params import normalise
    from sins.engine.lanes import Lanes
    from sins.gym.vector import NavigationVectorEnv
    from sins.sim.fleet import Fleet

    config = SinsConfig()
    action = normalise(config.params.to_params().as_array(), config.ranges.as_array())
    venv = gymnasium.make_vec(
        sins.gym.ENV_ID, num_envs=n_envs, vectorization_mode="vector_entry_point",
        world=WORLD, config=config,
    )
    venv.reset(seed=0)
    actions = np.tile(action, (n_envs, 1))
    venv.step(actions)  # compiled kernels loaded
    timer = StageTimer(time.perf_counter)  # a CPU clock costs as much as a small stage here
    timer.time(NoiseDirections, "advance", "noise persistence")
    timer.time(PastMemory, "advance", "avoid-past memory (one kernel call)")
    timer.time(lanes_module, "schemas", "motor schemas (one kernel call)")
    timer.time(Fleet, "act", "physics: slew, contacts, pymunk step, odometry")
    timer.time(Fleet, "ranges", "sonar (one ray-cast call)")
    timer.time(IntervalBook, "step", "the intervals' count and perception (one kernel call)")
    timer.time(NavigationVectorEnv, "_end_intervals", "the intervals' ends: ρ, inputs, infos")
    timer.time(Lanes, "finish", "episode ends and autoresets (per env)")
    timer.time(NavigationVectorEnv, "_begin", "episode ends and autoresets (per env)")
    try:
        t0 = timer.clock()
        for _ in range(steps):
            venv.step(actions)
        total = timer.clock() - t0
    finally:
        timer.restore()
        venv.close()
    lines = [
        f"## Where a vector env step goes (N = {n_envs})",
        "",
        f"µs per env step (control interval) of each stage over {steps} steps of the loop "
        "above, timed in place by the wall clock (`time.perf_counter`: on this machine a CPU "
        "clock costs 1.7 µs a call, as much as a small stage; a busy machine stretches every "
        "stage alike): the first five are parts of the ten body steps "
        "(`sins.engine.lanes.Lanes.step`) an env step takes.",
        "",
        "| stage | µs / env step | share |",
        "|---|---|---|",
        *timer.rows(total, steps * n_envs, "the loops' own Python and numpy"),
    ]
    return "\n".join(lines) + "\n"


def past_section(robots: int = 64, steps: int = 3000) -> str:
    """The avoid-past kernel alone (``sins.agent.avoid_past.PastMemory.advance``): CPU µs per
    robot-step for ``robots`` robots over ``steps`` steps of two seeded synthetic paths:
    trials of :data:`TRIP` steps drifting towards a goal as in clutter (30 m, inside the
    default memory's 64 m square; the memory cleared at each), and one random walk that
    keeps coming back, as in a trap (its memory fills more of the cells it scans)."""
    import numpy as np

    from sins.agent.avoid_past import PastMemory
    from sins.config import AvoidPastConfig

    rng = np.random.default_rng(0)
    paths = {}
    drift = rng.normal(0.0, 0.05, (steps, robots, 2))
    drift[..., 1] += 0.04
    trips = [np.cumsum(drift[k : k + TRIP], axis=0) for k in range(0, steps, TRIP)]
    paths["drifting to the goal"] = (np.concatenate(trips), TRIP)
    paths["random walk"] = (np.cumsum(rng.normal(0.0, 0.05, (steps, robots, 2)), axis=0), steps)
    lines = [
        "## The avoid-past kernel",
        "",
        f"CPU µs per robot-step of `PastMemory.advance` alone (default `navigator.avoid_past`, "
        f"{robots} robots, {steps:,} steps of 0.1 s, steps of sd 0.05 m in x and y): trials "
        f"of {TRIP} steps drifting 0.04 m a step towards the goal (30 m; the start and goal "
        "of `worlds/clutter15.yaml` are 34 m apart), the memory cleared at each, and one "
        "random walk of "
        f"{steps:,} steps (as in a trap). Medians of {ROUNDS} runs. The kernel visits, in "
        "each row of cells within the radius, only the columns that row has time in.",
        "",
        "| path | µs / robot-step |",
        "|---|---|",
    ]
    for name, (path, trip) in paths.items():
        memory = PastMemory(AvoidPastConfig(), robots, 0.1)
        live = np.ones(robots, dtype=np.bool_)
        goal = np.full((robots, 2), 1e3)
        memory.advance(path[0], goal, live)  # compiled kernel loaded
        times = []
        for _ in range(ROUNDS):
            cpu = time.process_time()
            for k in range(steps):
                if k % trip == 0:
                    for robot in range(robots):
                        memory.reset(robot)
                memory.advance(path[k], goal, live)
            times.append((time.process_time() - cpu) / (steps * robots) * 1e6)
        lines.append(f"| {name} | {statistics.median(times):.2f} |")
    return "\n".join(lines) + "\n"


def run() -> str:
    return "\n".join(
        [
            speed_section(),
            profile_section(),
            past_section(),
            vector_section(),
            vector_profile_section(),
            memory_section(),
            study1_section(),
        ]
    )


if __name__ == "__main__":
    print(run())
