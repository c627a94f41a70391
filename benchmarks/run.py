"""``make bench``: run every speed benchmark and write ``benchmarks/results.md``.

Each benchmark module has ``run() -> str`` returning a Markdown section. Numbers are
medians of repeated runs on this machine; the header records the machine and load so a
reader can judge the noise.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import time
from pathlib import Path

from sins import __version__
from sins.fileio import atomic_write_text

SECTIONS = (
    "bench_sim",
    "bench_engine",
    "bench_retrieve",
    "bench_library",
    "bench_analysis",
    "bench_sweep",
    "bench_sweep_batch",
)


def cpu_name() -> str:
    """The processor's model name (``/proc/cpuinfo`` on Linux, else ``platform``): kernels
    differ by vector unit, so every report says which processor its numbers are from."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


PACKAGES = ("numpy", "numba", "pymunk", "scipy", "statsmodels", "gymnasium", "cma", "optuna")
"""The installed packages a benchmark's numbers can depend on (a new release of one can
move a figure the code did not: an optimiser's path, the physics)."""


def packages() -> str:
    """``"numpy 2.4.6, numba 0.68.1, …"``: the installed version of each of
    :data:`PACKAGES` (those not installed left out), for a report's header."""
    from importlib.metadata import PackageNotFoundError, version

    found = []
    for name in PACKAGES:
        try:
            found.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            continue
    return ", ".join(found)


def yardstick(rounds: int = 5) -> float:
    """CPU ms of a fixed piece of plain Python (``sum(range(10**7))``), the fastest of
    ``rounds``: the same code on every run, so that two reports' ratio of it says how much
    faster one machine (or one moment of a shared one) was than the other."""
    best = float("inf")
    for _ in range(rounds):
        cpu = time.process_time()
        sum(range(10**7))
        best = min(best, time.process_time() - cpu)
    return best * 1e3


def header(load: float, before: float, after: float) -> str:
    return "\n".join(
        [
            "# Benchmarks",
            "",
            f"sins {__version__}; Python {platform.python_version()} on {platform.machine()} "
            f"({cpu_name()}), {os.cpu_count()} cores; load average before the run {load:.2f}; "
            f"written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {packages()}.",
            "",
            f"Yardstick (`sum(range(10**7))`, fastest of 5, CPU): {before:.0f} ms before the "
            f"run, {after:.0f} ms after. The machine is shared: absolute figures of two "
            "reports compare only in proportion to their yardsticks; the ratios within one "
            "report (against a baseline measured in the same run) do not depend on it.",
            "",
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results.md"))
    parser.add_argument("--only", nargs="*", default=list(SECTIONS))
    args = parser.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    before = yardstick()
    parts: list[str] = []
    for name in args.only:
        module = importlib.import_module(f"benchmarks.{name}")
        print(f"running {name} …", flush=True)
        t0 = time.perf_counter()
        section = module.run()
        parts.append(section + f"\n_({name}: {time.perf_counter() - t0:.0f} s)_\n")
        print(section, flush=True)
    parts.insert(0, header(load, before, yardstick()))
    atomic_write_text(args.out, "\n".join(parts))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
