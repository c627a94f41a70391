"""The shipped configurations (``sins/presets/NAME.yaml``), and :func:`load_config`: a
configuration from nothing (the defaults), a shipped name or a YAML file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sins.config.reading import parse_model, read_yaml
from sins.config.schema import SinsConfig
from sins.config.versions import refuse_older
from sins.errors import InputError

PRESETS_DIR = Path(__file__).resolve().parents[1] / "presets"
"""Named configurations shipped with sins: ``presets/NAME.yaml`` (see ``docs/design.md``)."""


DEFAULT_PRESET = "default"
"""The shipped name of the defaults (``presets/default.yaml``: no keys, :class:`SinsConfig`)."""


def preset_names() -> list[str]:
    """The names of the shipped configurations, ``default`` first, then the others
    alphabetically (``default, cautious, paper, turtlebot3``): the one list every command
    accepts for a configuration (``--config NAME``, ``preset: NAME``) and names in its help."""
    names = sorted(p.stem for p in PRESETS_DIR.glob("*.yaml"))
    return sorted(names, key=lambda name: name != DEFAULT_PRESET)


def preset_list() -> str:
    """:func:`preset_names` as text for a help or an error: ``default, cautious, …``."""
    return ", ".join(preset_names())


def deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``over`` on top of ``base``, section by section. A ``learner`` section that names
    another learner than ``base``'s replaces it whole (the other learner's settings are
    not its own)."""
    out = dict(base)
    for key, value in over.items():
        held = out.get(key)
        if key == "learner" and isinstance(value, dict) and isinstance(held, dict):
            if value.get("kind", "sins") != held.get("kind", "sins"):
                out[key] = value
                continue
        if isinstance(value, dict) and isinstance(held, dict):
            out[key] = deep_merge(held, value)
        else:
            out[key] = value
    return out


def resolve_preset(data: Any, source: str) -> Any:
    """Apply a top-level ``preset: NAME`` key: the named configuration, overridden by the
    other keys of ``data``. A ``learner:`` given by name keeps the preset's learner
    settings when they are of that kind (``{preset: paper, learner: sins}`` is the
    paper's learner, as ``sins run --config paper --learner sins`` is), else it is that
    learner with its defaults. Anything else is returned as it is."""
    if not isinstance(data, dict) or "preset" not in data:
        return data
    name = data["preset"]
    names = preset_names()
    if not isinstance(name, str) or name not in names:
        raise InputError(
            f"{source}: preset: unknown configuration {name!r} (known: {preset_list()})"
        )
    preset = read_yaml(PRESETS_DIR / f"{name}.yaml")
    preset = preset if isinstance(preset, dict) else {}
    rest = {k: v for k, v in data.items() if k != "preset"}
    named, settings = rest.get("learner"), preset.get("learner")
    if isinstance(named, str) and isinstance(settings, dict) and (
            settings.get("kind", "sins") == named):
        rest["learner"] = {**settings, "kind": named}
    return deep_merge(preset, rest)


def load_config(path: Path | str | None) -> SinsConfig:
    """Load a run configuration: ``None`` gives the defaults; a shipped configuration's
    name (:func:`preset_names`: ``"default"``, ``"paper"``, …) gives it; anything else is
    a YAML file, which may start from a shipped configuration with ``preset: NAME``."""
    if path is None:
        return SinsConfig()
    text = str(path)
    if text in preset_names() and not Path(text).suffix and not Path(text).exists():
        return parse_model(SinsConfig, read_yaml(PRESETS_DIR / f"{text}.yaml"), text)
    source = Path(path)
    if not source.exists() and not source.suffix:
        raise InputError(
            f"{text}: no such file, nor a shipped configuration (shipped: {preset_list()})"
        )
    data = read_yaml(source)
    refuse_older(data, text)
    return parse_model(SinsConfig, resolve_preset(data, text), text)
