"""The patches of variants that lost (benchmarks/patches/) still apply to this tree, and
the one a benchmark applies itself still gives the configuration it measures."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PATCH = ROOT / "benchmarks" / "patches" / "cases-search.diff"

_CHECK = """
from sins.config import SinsConfig
settings = SinsConfig.model_validate(
    {"learner": {"kind": "sins", "search": "gradient", "gradient_shared": 0.5}}
).learner
assert (settings.search, settings.gradient_sigma, settings.gradient_shared) == (
    "gradient", 0.1, 0.5
), settings
momentum = SinsConfig.model_validate({"learner": {"kind": "sins", "search": "momentum"}})
assert momentum.learner.search == "momentum"
try:
    SinsConfig.model_validate({"learner": {"kind": "sins", "search": "sideways"}})
except ValueError:
    print("ok")
"""


def test_the_search_patch_applies_and_configures_its_variants(tmp_path: Path) -> None:
    shutil.copytree(ROOT / "sins", tmp_path / "sins", ignore=shutil.ignore_patterns("__pycache__"))
    subprocess.run(["git", "apply", "--check", str(PATCH)], cwd=tmp_path, check=True)
    subprocess.run(["git", "apply", str(PATCH)], cwd=tmp_path, check=True)
    out = subprocess.run(
        [sys.executable, "-c", _CHECK],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(tmp_path)},
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == "ok"


def test_this_tree_has_no_gradient_search() -> None:
    """The variants lost: they are a patch, not a key (docs/design.md)."""
    from sins.cbr.settings import SinsSettings

    assert "search" not in SinsSettings.model_fields
