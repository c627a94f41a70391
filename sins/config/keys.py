"""Every settable key of the run configuration, as one table (docs/config.md is this
table, written by ``sins config keys --markdown``; a test keeps the file current).

A *key* is a leaf: a value a document may set (``robot.sonar.noise_sd``), not a section;
the learner's keys are listed per registered learner (``learner.max_cases``, SINS'), and
``learner.kind`` once.
"""

from __future__ import annotations

import typing
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from sins.config.reading import find_model
from sins.config.schema import SinsConfig


@dataclass(frozen=True)
class Key:
    """One settable key."""

    path: str
    """Its dotted path (``learner.max_cases``)."""
    learner: str
    """The learner whose setting it is (``""``: every configuration's)."""
    default: Any
    allowed: str
    """Its type and range, or its choices (``integer in [1, 10000]``, ``high | low``)."""
    doc: str
    """What it does (the first sentence of its docstring)."""


def _number(value: Any) -> str:
    x = float(value)
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e7 else f"{x:g}"


def _allowed(info: FieldInfo) -> str:
    annotation: Any = info.annotation
    if typing.get_origin(annotation) is typing.Literal:
        return " | ".join(str(a) for a in typing.get_args(annotation))
    low: Any = None
    high: Any = None
    low_open = high_open = False
    for item in info.metadata:
        if isinstance(item, annotated_types.Gt):
            low, low_open = item.gt, True
        elif isinstance(item, annotated_types.Ge):
            low = item.ge
        elif isinstance(item, annotated_types.Lt):
            high, high_open = item.lt, True
        elif isinstance(item, annotated_types.Le):
            high = item.le
    name = {int: "integer", float: "number", bool: "true | false"}.get(annotation, "")
    if not name:
        name = "[low, high]" if typing.get_origin(annotation) is tuple else str(annotation)
    if low is None and high is None:
        return name
    if high is None:
        return f"{name} {'>' if low_open else '≥'} {_number(low)}"
    if low is None:
        return f"{name} {'<' if high_open else '≤'} {_number(high)}"
    span = f"{_number(low)}, {_number(high)}"
    return f"{name} in {'(' if low_open else '['}{span}{')' if high_open else ']'}"


def _doc(info: FieldInfo) -> str:
    text = " ".join((info.description or "").split())
    end = text.find(". ")
    return text if end < 0 else text[: end + 1]


def _walk(model: type[BaseModel], prefix: str, learner: str, defaults: Any) -> Iterator[Key]:
    for name, info in model.model_fields.items():
        path = f"{prefix}{name}"
        sub = find_model(info.annotation)
        if sub is not None and name != "learner":
            yield from _walk(sub, f"{path}.", learner, getattr(defaults, name))
            continue
        default = getattr(defaults, name)
        yield Key(path, learner, default, _allowed(info), _doc(info))


def config_keys() -> list[Key]:
    """Every settable key: the sections in declaration order, the learner's after
    ``learner.kind``, grouped by learner."""
    from sins.config.registry import entries

    defaults = SinsConfig()
    out: list[Key] = []
    for key in _walk(SinsConfig, "", "", defaults):
        if key.path != "learner":
            out.append(key)
            continue
        kinds = " | ".join(entries())
        doc = "Who sets the gains: a registered learner."
        out.append(Key("learner.kind", "", "sins", kinds, doc))
        for found in entries().values():
            settings = found.defaults()
            for sub in _walk(found.settings_model, "learner.", found.kind, settings):
                if sub.path != "learner.kind":
                    out.append(sub)
    return out


def keys_markdown() -> str:
    """The table of :func:`config_keys`, as docs/config.md holds it."""
    keys = config_keys()
    lines = [
        "| key | learner | default | allowed | what it does |",
        "|---|---|---|---|---|",
    ]
    for k in keys:
        default = "true" if k.default is True else "false" if k.default is False else k.default
        if isinstance(default, tuple):
            default = list(default)
        cells = [f"`{k.path}`", k.learner or "all", f"`{default}`", k.allowed, k.doc]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"
