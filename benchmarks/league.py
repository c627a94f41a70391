"""``make bench-league``: the league of ``experiments/league.yaml`` → ``benchmarks/league.md``.

Runs ``sins compare experiments/league.yaml --quick`` into a fresh directory (its wall
time is issue 28's ≤ 5 min criterion), then the whole league into ``out/league``
(resumable: rerun after an interruption; its wall time, when it ran in one go, is the
≤ 60 min criterion), and writes the report: the machine, the date, the commands, both
wall times, and the whole league's ``report.md`` with its figures beside it
(``benchmarks/league-curves.png``, ``benchmarks/league-chart.png``).
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.run import cpu_name, packages
from sins import __version__
from sins.fileio import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "experiments" / "league.yaml"


def _compare(out: Path, *extra: str) -> float:
    """Run ``sins compare`` on the shipped suite; its wall time (s)."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sins.cli", "compare", str(SUITE), "--out", str(out),
                    *extra], check=True)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "league.md")
    parser.add_argument("--league", type=Path, default=ROOT / "out" / "league")
    args = parser.parse_args()
    quick_out = ROOT / "out" / "league-quick-bench"
    shutil.rmtree(quick_out, ignore_errors=True)
    load = os.getloadavg()[0]
    quick = _compare(quick_out, "--quick")
    fresh = not args.league.exists()
    full = _compare(args.league)
    for name, copy in (("learning_curves.png", "league-curves.png"),
                       ("league.png", "league-chart.png")):
        shutil.copyfile(args.league / name, ROOT / "benchmarks" / copy)
    report = (args.league / "report.md").read_text(encoding="utf-8")
    report = report.replace("](learning_curves.png)", "](league-curves.png)")
    report = report.replace("](league.png)", "](league-chart.png)")
    body = report.split("\n", 1)[1]  # its own title replaced by this file's
    whole = (f"{full / 60:.1f} min from nothing" if fresh else
             f"{full / 60:.1f} min to finish what an earlier run had started")
    lines = [
        "# The league",
        "",
        f"sins {__version__}; Python {platform.python_version()} on {platform.machine()} "
        f"({cpu_name()}), {os.cpu_count()} cores; load average before {load:.2f}; written "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} by `make bench-league`; "
        f"{packages()}.",
        "",
        f"* `sins compare experiments/league.yaml --quick`: {quick / 60:.1f} min (wall, "
        "from nothing; issue 28 asks ≤ 5 min on 2 cores).",
        f"* `sins compare experiments/league.yaml --out out/league`: {whole} (issue 28 "
        "asks ≤ 60 min).",
        "",
        "The whole league's report follows.",
        body,
    ]
    atomic_write_text(args.out, "\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
