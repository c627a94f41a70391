"""``make bench-commands``: the README's commands, timed as a user runs them.

Each command runs as a subprocess of the installed ``sins`` (``.venv/bin/sins``), in a
fresh output directory, wall time from start to exit, ``--repeats`` times (median, and
the range); the first run of the learning sweep is also timed *cold*, with an empty numba
cache (``NUMBA_CACHE_DIR`` set to a new directory: what the first run after installing
pays to compile the kernels). The figures the commands themselves print — the early →
late medians of ``sins sweep experiments/learn.yaml`` and of ``sins run … --trials 30``
— are copied out of their output, so that the README can quote the command's own words.
Writes ``benchmarks/commands.md`` with the machine, the date and the load.

``python -m benchmarks.commands [--repeats N] [--out FILE] [--skip-robot]``
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from benchmarks.run import cpu_name, packages, yardstick
from sins import __version__
from sins.fileio import atomic_write_text

ROOT = Path(__file__).resolve().parent.parent
SINS = str(Path(sys.executable).with_name("sins"))


@dataclass
class Timed:
    """One README command: its wall times and the lines it printed that the README
    quotes."""

    label: str
    command: str
    walls: list[float] = field(default_factory=list)
    quoted: list[str] = field(default_factory=list)

    def row(self) -> str:
        w = self.walls
        spread = f"{min(w):.1f}–{max(w):.1f}" if len(w) > 1 else ""
        median = statistics.median(w)
        return f"| {self.label} | `{self.command}` | {len(w)} | {median:.1f} | {spread} |"


def _env(cache: Path | None = None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "NUMBA_CACHE_DIR")}
    env["TERM"] = "dumb"
    env["MPLBACKEND"] = "Agg"
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def _run(args: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, stdin=subprocess.DEVNULL,
        check=False,
    )
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(args)} exited {done.returncode}:\n{done.stderr[-2000:]}")
    return wall, done.stdout + done.stderr


def _quote(output: str, pattern: str) -> list[str]:
    return [line.strip() for line in output.splitlines() if re.search(pattern, line)]


def _time(
    timed: Timed, args: list[str], work: Path, repeats: int, quote: str | None = None,
    cache: Path | None = None,
) -> Timed:
    for i in range(repeats):
        out = work / f"{timed.label.replace(' ', '-')}-{i}"
        wall, output = _run([SINS, *args, "--out", str(out)], ROOT, _env(cache))
        timed.walls.append(wall)
        if quote is not None and not timed.quoted:
            timed.quoted = _quote(output, quote)
        shutil.rmtree(out, ignore_errors=True)
    return timed


def _robot_trial(work: Path, repeats: int) -> Timed:
    """``sins robot`` against ``sins robot emulate`` (real time), one trial each run."""
    timed = Timed(
        "robot trial (emulated Create 2)",
        "sins robot --port PTY --goal 6.40,0.00 --room worlds/lab.yaml --trials 1 --no-wait",
    )
    for i in range(repeats):
        emulator = subprocess.Popen(
            [SINS, "robot", "emulate", "--world", "worlds/lab.yaml"], cwd=ROOT, env=_env(),
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            start_new_session=True,
        )
        try:
            port = None
            assert emulator.stdout is not None
            for line in emulator.stdout:
                found = re.search(r"(/dev/pts/\d+)", line)
                if found:
                    port = found.group(1)
                    break
            if port is None:
                raise SystemExit("the emulator printed no port")
            out = work / f"robot-{i}"
            wall, _ = _run(
                [SINS, "robot", "--port", port, "--goal", "6.40,0.00", "--room",
                 "worlds/lab.yaml", "--trials", "1", "--no-wait", "--out", str(out)],
                ROOT, _env(),
            )
            timed.walls.append(wall)
        finally:
            os.killpg(emulator.pid, signal.SIGINT)
            try:
                emulator.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(emulator.pid, signal.SIGKILL)
                emulator.wait()
    return timed


def run(repeats: int = 3, robot: bool = True) -> str:
    load = os.getloadavg()
    before = yardstick()
    rows: list[Timed] = []
    with tempfile.TemporaryDirectory(prefix="bench-commands-") as tmp:
        work = Path(tmp)
        learn = ["sweep", "experiments/learn.yaml"]
        rows.append(
            _time(
                Timed("learning sweep, cold", "sins sweep experiments/learn.yaml (empty numba "
                      "cache)"),
                learn, work, 1, cache=work / "numba-cache",
            )
        )
        rows.append(
            _time(Timed("learning sweep", "sins sweep experiments/learn.yaml"), learn, work,
                  repeats, quote=r"^median time:")
        )
        analysed = work / "analysed"
        _run([SINS, *learn, "--out", str(analysed)], ROOT, _env())
        analyze = Timed("analysis of the learning sweep", "sins analyze out/learn")
        for _ in range(repeats):
            wall, _ = _run([SINS, "analyze", str(analysed)], ROOT, _env())
            analyze.walls.append(wall)
        rows.append(analyze)
        rows.append(
            _time(Timed("smoke sweep", "sins sweep experiments/smoke.yaml"),
                  ["sweep", "experiments/smoke.yaml"], work, repeats)
        )
        rows.append(
            _time(Timed("study 1 (2,400 trials)", "sins sweep experiments/study1.yaml"),
                  ["sweep", "experiments/study1.yaml"], work, max(1, repeats - 1))
        )
        rows.append(
            _time(
                Timed("one learner, 30 trials", "sins run worlds/clutter15.yaml --trials 30"),
                ["run", "worlds/clutter15.yaml", "--trials", "30"], work, repeats,
                quote=r"^median time:",
            )
        )
        rows.append(
            _time(
                Timed("fixed gains, 5 trials", "sins run worlds/clutter15.yaml --trials 5 "
                      "--learner fixed"),
                ["run", "worlds/clutter15.yaml", "--trials", "5", "--learner", "fixed"], work,
                repeats,
            )
        )
        if robot:
            rows.append(_robot_trial(work, max(1, repeats - 1)))
    after = yardstick()
    quoted = [f"* `{t.command}` prints: `{line}`" for t in rows for line in t.quoted]
    lines = [
        "# The README's commands, timed",
        "",
        f"sins {__version__}; Python {platform.python_version()} on {platform.machine()} "
        f"({cpu_name()}), {os.cpu_count()} cores; written "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; load average before "
        f"{load[0]:.2f} (1 min), {load[1]:.2f} (5 min), after {os.getloadavg()[0]:.2f}. "
        f"Yardstick (`sum(range(10**7))`, fastest of 5, CPU): {before:.0f} ms before, "
        f"{after:.0f} ms after (`benchmarks/results.md` explains it); {packages()}.",
        "",
        "Each command as the README gives it (`.venv/bin/sins`, `TERM=dumb`, a fresh `--out` "
        "each run), wall time from start to exit, so start-up (imports, the worker pool, "
        "loading the compiled kernels) is included. *Cold*: with an empty numba cache, as "
        "on the first run after installing. `python -m benchmarks.commands` "
        "(`make bench-commands`).",
        "",
        "| what | command | runs | wall (s, median) | range (s) |",
        "|---|---|---:|---:|---:|",
        *(t.row() for t in rows),
        "",
        "What the commands print, quoted in the README:",
        "",
        *quoted,
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "commands.md")
    parser.add_argument("--skip-robot", action="store_true")
    args = parser.parse_args()
    text = run(args.repeats, robot=not args.skip_robot)
    print(text)
    atomic_write_text(args.out, text)


if __name__ == "__main__":
    main()
