"""The shape of the package, read from its source with ``ast``: the CLI depends on the
library and never the reverse; library errors name parameters, not command-line flags;
only the CLI installs signal handlers."""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

import sins

ROOT = Path(sins.__file__).parent
CLI = ROOT / "cli"
ENTRY_POINTS = {ROOT / "sweep" / "__main__.py", ROOT / "robot" / "__main__.py"}
"""``python -m sins.sweep`` / ``python -m sins.robot``: they run the CLI, and nothing
imports them."""
FLAG = re.compile(r"(^|[\s(`'\"])--[a-z]")


def _modules() -> Iterator[Path]:
    yield from sorted(ROOT.rglob("*.py"))


def _library_modules() -> Iterator[Path]:
    for path in _modules():
        if CLI not in path.parents and path not in ENTRY_POINTS:
            yield path


def _imports(tree: ast.AST) -> Iterator[str]:
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
            yield from (f"{node.module}.{alias.name}" for alias in node.names)


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT.parent))


def test_nothing_outside_the_cli_imports_it() -> None:
    offenders = [
        f"{_rel(path)} imports {name}"
        for path in _library_modules()
        for name in _imports(_tree(path))
        if name == "sins.cli" or name.startswith("sins.cli.")
    ]
    assert not offenders, offenders


def test_a_command_module_takes_its_support_from_support_not_another_command() -> None:
    shared = {"sins.cli.support", "sins.cli.console"}
    offenders = []
    for path in sorted(CLI.glob("*.py")):
        if path.name in ("app.py", "__init__.py", "__main__.py", "support.py", "console.py"):
            continue
        for name in _imports(_tree(path)):
            module = ".".join(name.split(".")[:3])
            if module.startswith("sins.cli") and module not in shared and name != "sins.cli":
                offenders.append(f"{_rel(path)} imports {name}")
    assert not offenders, offenders


def _strings(node: ast.AST) -> Iterator[str]:
    for child in ast.walk(node):
        if isinstance(child, ast.Constant) and isinstance(child.value, str):
            yield child.value


def _callee(call: ast.Call) -> str:
    func = call.func
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")


def test_library_errors_name_no_command_line_flag() -> None:
    """An error raised by the library, or a label it gives a check, never spells
    ``--flag``: it marks a parameter with ``sins.errors.param`` instead."""
    offenders = []
    checks = {"check_number", "check_field", "check_writable_directory"}
    for path in _library_modules():
        for node in ast.walk(_tree(path)):
            texts: list[str] = []
            if isinstance(node, ast.Raise) and node.exc is not None:
                texts = list(_strings(node.exc))
            elif isinstance(node, ast.Call) and _callee(node) in checks:
                texts = [s for arg in node.args[1:] for s in _strings(arg)]
            offenders += [f"{_rel(path)}:{node.lineno}: {t!r}" for t in texts if FLAG.search(t)]
    assert not offenders, offenders


def test_only_the_cli_installs_signal_handlers() -> None:
    """(A sweep's pool worker ignores SIGINT in its own process: the parent stops it.)"""
    allowed = {ROOT / "sweep" / "executors.py"}
    offenders = []
    for path in _library_modules():
        if path in allowed:
            continue
        for node in ast.walk(_tree(path)):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "signal"
                and isinstance(node.func.value, ast.Name)
                and node.func.value.id == "signal"
            ):
                offenders.append(f"{_rel(path)}:{node.lineno}")
    assert not offenders, offenders


@pytest.mark.parametrize("name", ["workers", "time_limit"])
def test_a_marked_parameter_reads_as_its_name_or_as_a_flag(name: str) -> None:
    from sins.cli.support import error_line
    from sins.errors import InputError, param

    err = InputError(f"{param(name)} /tmp/{{odd}}: bad")
    assert str(err) == f"{name} /tmp/{{odd}}: bad"
    assert error_line(err) == f"--{name.replace('_', '-')} /tmp/{{odd}}: bad"
