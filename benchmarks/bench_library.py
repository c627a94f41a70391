"""Case-library persistence: a 10,000-case library of 20 associations, save and load."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from sins.cbr.library import CaseLibrary, LibraryShape, library_bytes, load_library, save_library
from sins.cbr.settings import SinsSettings
from sins.config import RangesConfig


def make_library(n: int = 10_000, size: int = 20, seed: int = 0) -> CaseLibrary:
    shape = LibraryShape.from_config(
        SinsSettings(max_cases=n, max_case_size=size), RangesConfig()
    )
    lib = CaseLibrary(shape)
    rng = np.random.default_rng(seed)
    lib.cases[:] = rng.random(lib.cases.shape)
    lib.lengths[:] = rng.integers(2, size + 1, n)
    lib.match_used[:] = rng.integers(0, 100, n)
    lib.match_mean[:] = rng.random(n)
    lib.match_var[:] = rng.random(n)
    lib.rewards[:] = rng.random(lib.rewards.shape)
    lib.n_cases = n
    return lib


def run() -> str:
    lib = make_library()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "lib.npz"
        saves, loads = [], []
        for _ in range(5):
            t0 = time.perf_counter()
            save_library(lib, path)
            saves.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            loaded = load_library(path)
            loads.append(time.perf_counter() - t0)
        size = path.stat().st_size
        stable = library_bytes(loaded) == path.read_bytes()
    return "\n".join(
        [
            "## Case library save / load",
            "",
            "10,000 cases × 20 associations × 8 values (+ statistics and reward tables), "
            "median of 5.",
            "",
            "| operation | median | all runs | target |",
            "|---|---|---|---|",
            f"| save (atomic) | {statistics.median(saves) * 1e3:.0f} ms | "
            f"{', '.join(f'{t * 1e3:.0f}' for t in saves)} ms | ≤ 1 s |",
            f"| load (validated) | {statistics.median(loads) * 1e3:.0f} ms | "
            f"{', '.join(f'{t * 1e3:.0f}' for t in loads)} ms | ≤ 1 s |",
            "",
            f"Size on disk: {size / 1e6:.1f} MB. save → load → save byte-stable: {stable}.",
            "",
        ]
    )


if __name__ == "__main__":
    print(run())
