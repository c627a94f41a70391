"""The tree tells a newcomer where each part lives (issue 27): the agent's parts in one
room, the Gym environments together, a learner one module, module names that say one
thing each."""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

import sins

ROOT = Path(sins.__file__).parent

ROLES = frozenset({"learner", "settings", "plots", "report", "verdicts", "summary", "upgrade"})
"""Names that mean the same role in every package holding one (a learner package's
``learner`` and ``settings``; a package's ``plots``, ``report``, ``verdicts``,
``summary``, and the ``upgrade`` of its older files); ``sins/cli/NAME.py`` is the command
``sins NAME``, over the library."""

TOP_LEVEL = {"__init__", "api", "errors", "fileio", "filekind", "paper", "resume", "runner"}
"""The loose modules at the top of ``sins/`` (16 before issue 27)."""


def _modules() -> list[Path]:
    return [p for p in ROOT.rglob("*.py") if p.stem not in ("__init__", "__main__")]


def test_module_names_say_one_thing_each() -> None:
    by_name: dict[str, list[Path]] = defaultdict(list)
    for path in _modules():
        by_name[path.stem].append(path)
    clashes = {
        name: [str(p.relative_to(ROOT)) for p in paths]
        for name, paths in by_name.items()
        if len([p for p in paths if p.parent.name != "cli"]) > 1 and name not in ROLES
    }
    assert not clashes, clashes


def test_few_loose_modules_at_the_top() -> None:
    assert {p.stem for p in ROOT.glob("*.py")} == TOP_LEVEL


def test_the_agents_parts_are_in_one_room() -> None:
    agent = {p.stem for p in (ROOT / "agent").glob("*.py")}
    for part in ("body", "params", "navigator", "avoid_past", "perception", "contract",
                 "intervals", "trial", "trials"):
        assert part in agent
    assert {p.stem for p in (ROOT / "gym").glob("*.py")} == {"__init__", "env", "vector"}


def _imports(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_the_agent_knows_no_learner() -> None:
    """The loop drives the contract; no module of sins/agent imports a learner (cbr,
    momentum, learners) — they import the agent."""
    for path in (ROOT / "agent").glob("*.py"):
        bad = {m for m in _imports(path) if m.split(".")[:2] in (["sins", "cbr"],
               ["sins", "momentum"], ["sins", "learners"])}
        assert not bad, f"{path.name} imports {bad}"


def test_no_interval_bookkeeping_outside_the_loop() -> None:
    """Steps per interval are counted in one place (sins.agent.intervals): no learner, no
    environment, no engine computes ``round(control_interval / dt)`` itself."""
    per_interval = re.compile(r"(interval|seconds)\w*\s*/\s*[\w.]*\bdt\b")
    offenders = [
        str(p.relative_to(ROOT))
        for p in _modules()
        if per_interval.search(p.read_text(encoding="utf-8"))
    ]
    assert offenders == ["agent/contract.py"], offenders
