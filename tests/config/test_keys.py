"""The table of every configuration key (sins.config.keys; docs/config.md)."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from sins.cli import app
from sins.config import SinsConfig
from sins.config.keys import config_keys, keys_markdown
from sins.sweep.factors import leaf_paths

ROOT = Path(__file__).resolve().parents[2]
MAX_KEYS = 81
"""Issue 27: a configuration a reader can hold in mind (88 settable leaves before it;
66 after it). Issue 30 added 13, each a physical property of a real robot with its
source, off by default: the sonar beam model's 7 (``robot.sonar``: a beam, specular
reflection, range-proportional noise, dropouts, blanking, a sweep) and the drive's 6
(odometry drift in scale and heading, wheel slip, a differential drive, its wheelbase
and wheel speed). Issue 29 added two: ``learner.momentum``, Learning Momentum's step in
the cases, off by default, and ``learner.momentum_sum``, how its steps add up
(benchmarks/momentum-steps.md)."""


def test_the_configuration_fits_on_a_page() -> None:
    keys = config_keys()
    assert len(keys) <= MAX_KEYS
    assert len({(k.path, k.learner) for k in keys}) == len(keys)


def test_every_key_is_a_documented_leaf_with_its_default() -> None:
    defaults = SinsConfig().model_dump(mode="json")
    for key in config_keys():
        assert key.doc, f"{key.path} has no docstring"
        if key.learner in ("", "sins") and key.path != "learner.kind":
            value: object = defaults
            for part in key.path.split("."):
                value = value[part]  # type: ignore[index]
            want = list(key.default) if isinstance(key.default, tuple) else key.default
            assert value == want, key.path
    listed = {k.path for k in config_keys()} - {"version"}
    assert listed == set(leaf_paths())  # the sweep's factors are exactly the keys


def test_docs_config_md_holds_the_current_table() -> None:
    text = (ROOT / "docs" / "config.md").read_text(encoding="utf-8")
    held = text.split("<!-- keys:begin -->\n", 1)[1].split("<!-- keys:end -->", 1)[0]
    assert held == keys_markdown(), "regenerate with: sins config keys --markdown"


def test_sins_config_keys_and_show() -> None:
    runner = CliRunner()
    listed = runner.invoke(app, ["config", "keys"])
    assert listed.exit_code == 0
    assert listed.stdout.strip().endswith(f"{len(config_keys())} keys")
    shown = runner.invoke(app, ["config", "show", "paper", "--learner", "momentum"])
    assert shown.exit_code == 0
    assert "kind: momentum" in shown.stdout and "gain: 0.0" in shown.stdout
    bad = runner.invoke(app, ["config", "show", "default", "--learner", "cbr"])
    assert bad.exit_code == 2 and "unknown learner 'cbr'" in bad.stderr
