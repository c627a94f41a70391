"""The compiled kernels as a whole (issue 33: the first trial of every worker compiled
them): each is cached on disk for one signature, the warm-up compiles all of them, and a
new process then loads them and compiles none. Processes that look at a cache get one of
their own (``NUMBA_CACHE_DIR``), so nothing depends on the developer's."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

import sins
from sins.engine.kernels import KERNEL_MODULES, kernels

if TYPE_CHECKING:
    from tests.conftest import ColdRun, NumbaCache

PACKAGE = Path(sins.__file__).parent
DECORATOR = re.compile(r"^@(?:numba\.)?n?jit\b(.*)$", re.MULTILINE)

CACHED = "from sins.engine.kernels import kernels_cached; print(kernels_cached())"

# A new process after the warm-up: a run of every shipped learner (SINS traced, as
# `sins run --trace` does, and with the paper's rules), a lockstep batch of them in a map
# world; then every dispatcher numba compiled or loaded, and its cache misses.
RUNS = """
import json, sys
from pathlib import Path
from numba.extending import is_jitted
from sins.cli.app import main
from sins.config import load_config, SinsConfig
from sins.engine import LearnerJob, run_lockstep
from sins.learners import make_learner, with_learner
from sins.sim.world import load_world

out, worlds = Path(sys.argv[1]), Path(sys.argv[2])
for name, options in {
    "sins": ["--trace", str(out / "trace.csv")],
    "paper": ["--config", "paper"],
    "momentum": ["--learner", "momentum"],
    "fixed": ["--learner", "fixed"],
}.items():
    try:
        main(["run", str(worlds / "clutter15.yaml"), "--trials", "2", "--time-limit", "20",
              "--out", str(out / name), *options])
    except SystemExit as exit:
        assert exit.code == 0, (name, exit.code)
world = load_world(worlds / "turtlebot3.yaml")
configs = [with_learner(SinsConfig(), kind) for kind in ("sins", "momentum", "fixed")]
jobs = [LearnerJob(world, c, make_learner(c), trials=1, seed=s) for s, c in enumerate(configs)]
run_lockstep(jobs)
found = {}
for module in [m for name, m in sys.modules.items() if name.startswith("sins")]:
    for value in vars(module).values():
        if is_jitted(value) and value.py_func.__module__ == module.__name__:
            name = f"{module.__name__}.{value.__name__}"
            found[name] = [len(value.signatures), sum(value.stats.cache_misses.values())]
print(json.dumps(found))
"""


def _kernel_sources() -> dict[str, list[str]]:
    """Each module of ``sins`` that compiles a function: its decorators' arguments."""
    found: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        decorators = DECORATOR.findall(path.read_text(encoding="utf-8"))
        if decorators:
            module = ".".join(("sins", *path.relative_to(PACKAGE).with_suffix("").parts))
            found[module] = decorators
    return found


def test_the_kernel_modules_are_those_listed() -> None:
    assert set(_kernel_sources()) == set(KERNEL_MODULES)


def test_every_kernel_is_cached_on_disk() -> None:
    for module, decorators in _kernel_sources().items():
        for arguments in decorators:
            assert "cache=True" in arguments, f"{module}: @njit{arguments}"


def test_the_kernels_are_found_but_not_the_inlined_helpers() -> None:
    names = {f"{k.py_func.__module__}.{k.__name__}" for k in kernels()}
    assert {"sins.sim.sonar._cast_kernel", "sins.agent.trial.arrive_kernel"} <= names
    assert "sins.cbr.retrieve._lag_term" not in names  # inline="always"
    assert len(names) >= 30


@pytest.mark.slow
def test_no_kernel_is_cached_in_an_empty_cache(empty_numba_cache: NumbaCache) -> None:
    result = empty_numba_cache.python("-c", CACHED)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


@pytest.mark.slow
def test_every_kernel_is_cached_after_the_warm_up(cold_run: ColdRun) -> None:
    result = cold_run.cache.python("-c", CACHED)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "True"


@pytest.mark.slow
def test_a_new_process_loads_every_kernel_and_compiles_none(
    cold_run: ColdRun, tmp_path: Path
) -> None:
    worlds = PACKAGE.parent / "worlds"
    result = cold_run.cache.python("-c", RUNS, str(tmp_path), str(worlds))
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout.strip().splitlines()[-1])
    missed = {name: misses for name, (_, misses) in found.items() if misses}
    assert not missed, f"compiled in a new process (not in the warm-up?): {missed}"
    twice = {name: sigs for name, (sigs, _) in found.items() if sigs > 1}
    assert not twice, f"compiled for more than one signature: {twice}"
    loaded = {name for name, (sigs, _) in found.items() if sigs}
    listed = {f"{k.py_func.__module__}.{k.__name__}" for k in kernels()}
    assert loaded <= listed
