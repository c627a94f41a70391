"""``make bench-league``: the league of ``experiments/league.yaml`` → ``benchmarks/league.md``.

Runs ``sins compare experiments/league.yaml --quick`` into a fresh directory (its wall
time is issue 28's ≤ 5 min criterion), then the whole league into ``out/league``
(resumable: rerun after an interruption; its wall time, when it ran in one go, is the
≤ 60 min criterion), and writes the report: the machine, the date, the commands, both
wall times, and the whole league's ``report.md`` with its figures beside it
(``benchmarks/league-curves.png``, ``benchmarks/league-chart.png``). ``--keep-times``
rewrites the file from the finished league (after a change to how the report reads the
same trials) and keeps the wall times of the run that made it.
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
    parser.add_argument(
        "--keep-times", action="store_true",
        help="rewrite the report from the finished league in --league (sins compare "
             "rewrites its outputs, running nothing) and keep the wall times the file "
             "states from the run that made it")
    args = parser.parse_args()
    quick_out = ROOT / "out" / "league-quick-bench"
    load = os.getloadavg()[0]
    kept: list[str] = []
    if args.keep_times:
        kept = [line for line in args.out.read_text(encoding="utf-8").splitlines()
                if line.startswith("* `sins compare experiments/league.yaml")]
        if len(kept) != 2:
            parser.error(f"{args.out} states no wall times to keep")
        _compare(args.league)
    else:
        shutil.rmtree(quick_out, ignore_errors=True)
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
    if not kept:
        whole = (f"{full / 60:.1f} min from nothing" if fresh else
                 f"{full / 60:.1f} min to finish what an earlier run had started")
        kept = [
            f"* `sins compare experiments/league.yaml --quick`: {quick / 60:.1f} min (wall, "
            "from nothing; issue 28 asks ≤ 5 min on 2 cores).",
            f"* `sins compare experiments/league.yaml --out out/league`: {whole} (issue 28 "
            "asks ≤ 60 min).",
        ]
    lines = [
        "# The league",
        "",
        f"sins {__version__}; Python {platform.python_version()} on {platform.machine()} "
        f"({cpu_name()}), {os.cpu_count()} cores; load average before {load:.2f}; written "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} by `make bench-league`; "
        f"{packages()}.",
        "",
        *kept,
        "",
        "The whole league's report follows.",
        body,
    ]
    atomic_write_text(args.out, "\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
