"""Shared fixtures: a tiny world (8 × 8 m, three circles), short-trial configs, file
helpers, the kernels compiled before any test, and a run from an empty numba cache."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from sins.agent.body import Percept
from sins.config import SinsConfig, TrialConfig
from sins.sim.world import World, save_world, world_from_dict

ROOT = Path(__file__).resolve().parents[1]
"""The repository (its ``worlds/``)."""

TINY_WORLD: dict[str, Any] = {
    "format": "sins-world",
    "version": 1,
    "units": "m",
    "meta": {"kind": "custom"},
    "arena": {"width": 8.0, "height": 8.0},
    "start": [1.0, 1.0],
    "goal": [7.0, 7.0],
    "obstacles": [
        {"x": 3.0, "y": 3.5, "r": 0.6},
        {"x": 5.5, "y": 4.5, "r": 0.5},
        {"x": 4.0, "y": 6.5, "r": 0.4},
    ],
}
"""A small solvable world: start bottom-left, goal top-right, three circles between."""


@pytest.fixture
def tiny_world_dict() -> dict[str, Any]:
    """A fresh, mutable copy of :data:`TINY_WORLD` (edit it to make bad worlds)."""
    return yaml.safe_load(yaml.safe_dump(TINY_WORLD))


@pytest.fixture
def tiny_world(tiny_world_dict: dict[str, Any]) -> World:
    return world_from_dict(tiny_world_dict, "tiny.yaml", name="tiny")


@pytest.fixture
def tiny_world_file(tmp_path: Path, tiny_world: World) -> Path:
    path = tmp_path / "tiny.yaml"
    save_world(tiny_world, path)
    return path


@pytest.fixture
def write_yaml(tmp_path: Path) -> Callable[[str, Any], Path]:
    """``write_yaml(name, data)``: dump ``data`` (or write a string verbatim) under tmp_path."""

    def write(name: str, data: Any) -> Path:
        path = tmp_path / name
        text = data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False)
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture
def short_config() -> SinsConfig:
    """Default configuration with 3-second trials (a few dozen steps)."""
    return SinsConfig(trial=TrialConfig(time_limit=3.0))


@pytest.fixture
def short_config_file(write_yaml: Callable[[str, Any], Path]) -> Path:
    return write_yaml("short.yaml", {"version": 4, "trial": {"time_limit": 3.0}})


def empty_world(width: float = 20.0, height: float = 8.0, **kw: Any) -> World:
    """An obstacle-free arena (start and goal on the horizontal mid-line by default)."""
    data: dict[str, Any] = {
        "arena": {"width": width, "height": height},
        "start": kw.pop("start", [2.0, height / 2]),
        "goal": kw.pop("goal", [width - 2.0, height / 2]),
        **kw,
    }
    return world_from_dict(data, "empty.yaml", name="empty")


@pytest.fixture
def make_world() -> Callable[..., World]:
    """``make_world(width, height, start=…, goal=…, obstacles=[…], walls=[…])``."""
    return empty_world


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


class SerialExecutor:
    """The sweep executor protocol in this process: no worker start-up in a unit test."""

    description = "serial (test)"
    slots = 1

    def imap_unordered(
        self, fn: Callable[..., Any], tasks: Iterable[Any], on_event: Any = None
    ) -> Iterator[Any]:
        for task in tasks:
            yield fn(task) if on_event is None else fn(task, on_event)

    def close(self) -> None:
        pass


@pytest.fixture
def serial_sweeps(monkeypatch: pytest.MonkeyPatch) -> None:
    """Sweeps run in this process (:class:`SerialExecutor`) instead of a worker pool."""
    monkeypatch.setattr("sins.sweep.execute.make_executor", lambda *a, **k: SerialExecutor())


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    """Compile (or load) the numba kernels once, in this process, before any test: the
    CLI subprocesses and sweep workers the tests start then load them from the cache
    instead of compiling them side by side, and no command's output holds the line that
    says it compiles them (:func:`sins.cli.support.compile_kernels_once`)."""
    from sins.engine.kernels import compile_kernels

    compile_kernels()


@dataclass(frozen=True)
class NumbaCache:
    """A numba cache directory of its own (``NUMBA_CACHE_DIR``) for the processes a test
    starts, so that what they find there does not depend on the developer's cache."""

    path: Path

    def python(self, *args: str) -> subprocess.CompletedProcess[str]:
        """``python ARGS…`` in a new process using this cache."""
        return subprocess.run(
            [sys.executable, *args],
            capture_output=True,
            text=True,
            env={**os.environ, "NUMBA_CACHE_DIR": str(self.path)},
            timeout=300,
        )

    def sins(self, *args: str) -> subprocess.CompletedProcess[str]:
        """``sins ARGS…`` in a new process using this cache."""
        return self.python("-m", "sins.cli", *args)


@pytest.fixture
def empty_numba_cache(tmp_path: Path) -> NumbaCache:
    path = tmp_path / "numba-cache"
    path.mkdir()
    return NumbaCache(path)


@dataclass(frozen=True)
class ColdRun:
    """A ``sins run`` that started from an empty numba cache (:func:`cold_run`)."""

    cache: NumbaCache
    """The cache it filled."""
    result: subprocess.CompletedProcess[str]


@pytest.fixture(scope="session")
def cold_run(tmp_path_factory: pytest.TempPathFactory) -> ColdRun:
    """One short ``sins run`` from an empty numba cache, as the first run after installing
    sins: it compiles every kernel (some 12 s, once for the whole test session)."""
    cache = NumbaCache(tmp_path_factory.mktemp("numba-cache"))
    out = tmp_path_factory.mktemp("cold-run")
    world = ROOT / "worlds" / "clutter15.yaml"
    result = cache.sins("run", str(world), "--time-limit", "5", "--out", str(out))
    assert result.returncode == 0, result.stderr
    return ColdRun(cache, result)


N_SENSORS = 24
MAX_RANGE = 8.0
RING = np.arange(N_SENSORS) * (2.0 * np.pi / N_SENSORS)
"""Absolute bearings of a 24-sensor ring of a robot facing +x."""


def make_percept(
    x: float,
    y: float,
    *,
    near: int = 0,
    near_range: float = 1.0,
    ranges: np.ndarray | None = None,
    bearings: np.ndarray | None = None,
    contacts: int = 0,
    time: float = 0.0,
    max_range: float = MAX_RANGE,
) -> Percept:
    """A percept at ``(x, y)``; by default a 24-sensor ring seeing nothing, or, with
    ``near = k``, its first ``k`` sensors reading ``near_range``."""
    if ranges is None:
        ranges = np.full(N_SENSORS, max_range)
        ranges[:near] = near_range
    if bearings is None:
        bearings = RING.copy()
    return Percept(
        time=time,
        pose=np.array([x, y, 0.0]),
        ranges=np.asarray(ranges, dtype=np.float64),
        bearings=np.asarray(bearings, dtype=np.float64),
        max_range=max_range,
        contacts=contacts,
    )


@pytest.fixture(scope="session")
def percept() -> Callable[..., Percept]:
    """``percept(x, y, near=…, contacts=…)``: see :func:`make_percept`."""
    return make_percept
