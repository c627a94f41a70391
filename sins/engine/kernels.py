"""The simulator's compiled kernels as a whole: whether this machine has them cached, and
compiling them all at once.

Every kernel is compiled by numba with ``cache=True``: the first process that calls one
compiles it and writes its machine code to numba's cache, and later processes load it
instead (half a second for all of them, most of it numba's own start-up). The cache is
beside the sources (``sins/**/__pycache__/*.nbi, *.nbc``) when that directory is
writable, else in the user's cache directory (``~/.cache/numba``); ``NUMBA_CACHE_DIR``
puts it elsewhere. An entry is for one signature, one CPU (name and features), one numba
and the source file's content: the first run after installing or upgrading sins, or on
another processor, compiles again.

* :func:`kernels_cached` — whether a process would load every kernel and compile none;
  it reads numba's cache indexes and compiles nothing.
* :func:`compile_kernels` — compile (or load) all of them, by running a few steps of each
  learner in a small world, alone and in lockstep: each kernel is compiled for the very
  argument types the simulator passes it, so a run afterwards compiles nothing.
* :data:`COMPILE_SECONDS` — how long :func:`compile_kernels` takes from an empty cache.

Compile before starting worker processes (``sins.sweep.run_sweep`` does): workers that
start with an empty cache each compile the same kernels side by side, and with more
workers than cores each waits for all of them. Two processes compiling at once are safe —
numba writes each cache file under a temporary name and renames it into place — only
wasteful.
"""

from __future__ import annotations

import importlib
import logging
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from numba.extending import is_jitted

if TYPE_CHECKING:
    from sins.config import SinsConfig

log = logging.getLogger(__name__)

KERNEL_MODULES = (
    "sins.agent.avoid_past",
    "sins.agent.intervals",
    "sins.agent.navigator",
    "sins.agent.perception",
    "sins.agent.trial",
    "sins.cbr.cycle",
    "sins.cbr.history",
    "sins.cbr.learning",
    "sins.cbr.outcome",
    "sins.cbr.retrieve",
    "sins.engine.cycles",
    "sins.engine.lanes",
    "sins.sim.beam",
    "sins.sim.fleet",
    "sins.sim.generate",
    "sins.sim.kinematics",
    "sins.sim.sonar",
)
"""The modules that define compiled kernels (``tests/engine/test_engine_kernels.py``
checks that no other module does)."""

COMPILE_SECONDS = 12
"""Seconds :func:`compile_kernels` takes from an empty cache: 12.2-12.4 s measured on the
development machine (AMD EPYC, 2 cores, otherwise idle; numba 0.68, Python 3.11) with
``NUMBA_CACHE_DIR=$(mktemp -d) python -c 'from sins.engine.kernels import
compile_kernels; compile_kernels()'``, 14 s with another process busy (docs/engine.md,
*Compiling once*)."""

WARM_UP_TRIALS = 2
"""Trials of each learner :func:`compile_kernels` runs (the second starts from what the
first learnt, as every later trial does)."""

WARM_UP_TIME_LIMIT = 3.0
"""Seconds of simulated time per warm-up trial: three control intervals."""

_WARM_UP_WORLD: dict[str, Any] = {
    "arena": {"width": 8.0, "height": 8.0},
    "start": [1.0, 1.0],
    "goal": [7.0, 7.0],
    "obstacles": [{"x": 5.0, "y": 5.0, "r": 0.5}],
    "walls": [[[1.0, 2.6], [2.6, 2.6], [2.6, 1.0]]],
}
"""A corner of wall across the way to the goal, a disc beyond: every learner's first
interval gains ground (a good one, reinforced), the next meet the corner (bad ones,
explored), and the sonar meets walls, disc and arena."""


def kernels() -> list[Any]:
    """The numba dispatchers of every kernel a process compiles on its own: those of
    :data:`KERNEL_MODULES`, less the helpers inlined into the kernels that call them
    (``inline="always"``), which have no machine code of their own."""
    found = []
    for name in KERNEL_MODULES:
        module = importlib.import_module(name)
        for value in vars(module).values():
            if (
                is_jitted(value)
                and value.py_func.__module__ == name
                and value.targetoptions.get("inline") != "always"
            ):
                found.append(value)
    return found


def _cached(kernel: Any) -> bool:
    """Whether numba's cache holds machine code of ``kernel`` for this CPU, this numba and
    its current source, whatever the signature (each kernel has one: see
    ``tests/engine/test_engine_kernels.py``). Reads the cache index as
    ``Dispatcher.compile`` does before it compiles, without loading the code."""
    # numba's private cache objects (0.68): a numba that changes them makes kernels_cached
    # False (and the test of a full cache fail), one warm-up too many, never one too few
    cache = kernel._cache
    index = cache._cache_file._load_index()  # {} when missing, stale or another numba's
    _, machine, code = cache._index_key(None, kernel.targetctx.codegen())
    return any(
        key[1:] == (machine, code) and os.path.exists(cache._cache_file._data_path(data))
        for key, data in index.items()
    )


def kernels_cached() -> bool:
    """Whether numba's cache holds every kernel's machine code for this machine: a new
    process would load them all and compile none. Compiles and loads nothing (a few
    milliseconds); ``False`` when the cache cannot be read at all."""
    try:
        return all(_cached(kernel) for kernel in kernels())
    except Exception as err:  # numba's cache internals changed, or an index it cannot read
        log.debug("cannot read numba's cache: %r", err)
        return False


def compile_kernels() -> None:
    """Compile every kernel into numba's cache, or load it from there: the check a run
    makes of its world, then a few steps of each shipped learner (and of SINS with the
    paper's rules, of the default learner with the realistic sonar, and fixed gains on a
    robot whose odometry drifts, holonomic and differential) in a small world, alone and
    then in lockstep, so that each kernel is
    compiled for the argument types the simulator passes it. Takes about
    :data:`COMPILE_SECONDS` from an empty cache, under a second from a full one;
    afterwards :func:`kernels_cached` is ``True``."""
    from sins.agent.trials import iter_trials
    from sins.config import SinsConfig, load_config
    from sins.engine.lockstep import LearnerJob, run_lockstep
    from sins.learners import BUILTIN, make_learner, with_learner
    from sins.sim.generate import check_passable
    from sins.sim.world import world_from_dict

    log.info("compiling the simulator kernels")
    world = world_from_dict(_WARM_UP_WORLD, "the warm-up world", name="warm-up")
    check_passable(world, SinsConfig().robot.radius, SinsConfig().trial.goal_tolerance)
    configs = [
        _short(config)
        for config in (
            *(with_learner(SinsConfig(), kind) for kind in sorted(BUILTIN)),
            load_config("paper"),
            load_config("realistic"),  # the sonar beam model's kernels
            _moving(with_learner(SinsConfig(), "fixed"), "holonomic"),
            _moving(with_learner(SinsConfig(), "fixed"), "differential"),
        )
    ]
    for config in configs:
        learner = make_learner(config)
        if hasattr(learner, "on_cycle"):  # SINS traced, as `sins run --trace` does
            learner.on_cycle = lambda record: None
        for _ in iter_trials(world, config, learner, trials=WARM_UP_TRIALS, seed=0):
            pass
    # a second SINS learner beside the first: the engine's packed cycles put it in the list
    # the first made (sins.engine.cycles)
    run_lockstep(
        [
            LearnerJob(world, c, make_learner(c), trials=WARM_UP_TRIALS, seed=0)
            for c in (*configs, _short(SinsConfig()))
        ]
    )
    # the warm-up's robots may touch nothing: the kernel of a step with contacts, directly
    # (the arrays of the kinds pymunk's buffers give)
    from sins.sim.fleet import _contacts_kernel

    _contacts_kernel(np.zeros((1, 2), dtype=np.uintp), np.zeros((1, 2)),
                     np.zeros(1, dtype=np.uintp), np.zeros(1, dtype=np.intp))


def _moving(config: SinsConfig, drive: str) -> SinsConfig:
    """``config`` with every kernel of the robot's motion on: odometry drift, wheel slip,
    the ``drive`` named (the turning of holonomic commands, the differential's wheels)."""
    motion = {"odometry_heading_sd": 0.01, "odometry_scale_sd": 0.01, "wheel_slip": 0.5}
    robot = config.robot.model_copy(update={**motion, "drive": drive})
    return config.model_copy(update={"robot": robot})


def _short(config: SinsConfig) -> SinsConfig:
    """``config`` with warm-up trials of :data:`WARM_UP_TIME_LIMIT`."""
    trial = config.trial.model_copy(update={"time_limit": WARM_UP_TIME_LIMIT})
    return config.model_copy(update={"trial": trial})
