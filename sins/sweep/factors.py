"""Factors: dotted paths into :class:`~sins.config.SinsConfig` and the levels they take.

A factor is named by the path of one configuration *field* (a leaf, not a section), as
in ``learner.max_cases`` or ``ranges.goal_gain``; the learner's own settings are under
``learner.`` (the fields of every registered learner, :mod:`sins.learners`), and
``learner.kind`` varies the learner itself. This module resolves and checks such paths
(with a "did you mean" for typos), reads and writes values at a path, and names the
``trials.csv`` column a factor is reported in.

Column convention: the fields ``sins run`` already reports keep their ``trials.csv``
names (``learner.kind`` → ``mode``; SINS' ``learner.max_cases`` → ``max_cases``, likewise
``max_case_size``, ``representation``, ``adaptation``, ``reward``); every other factor's
column is its dotted path exactly as written in the grid (``learner.temperature``,
``ranges.goal_gain``), so a column can always be traced back to its config field and two
fields with the same last name (``params.goal_gain``, ``ranges.goal_gain``) never clash.
"""

from __future__ import annotations

import difflib
import json
from collections.abc import Iterator, Mapping
from typing import Any

from pydantic import BaseModel

from sins.config import SinsConfig, find_model
from sins.errors import InputError

STANDARD_COLUMNS: Mapping[str, str] = {
    "learner.kind": "mode",
    "learner.max_cases": "max_cases",
    "learner.max_case_size": "max_case_size",
    "learner.representation": "representation",
    "learner.adaptation": "adaptation",
    "learner.reward": "reward",
}
"""Factor paths already reported by :data:`sins.agent.trials.TRIAL_COLUMNS`, and their column."""

NOT_FACTORS: frozenset[str] = frozenset({"version"})
"""Fields that are bookkeeping, never a factor."""

OLD_SECTIONS: Mapping[str, str] = {"cbr": "learner", "momentum": "learner", "tuner": "learner.kind"}
"""Configuration version 3's names of what version 4 calls ``learner…``."""


def learner_fields() -> list[str]:
    """Every field a registered learner's settings have (``kind`` first)."""
    from sins.learners import entries

    names = ["kind"]
    for found in entries().values():
        names += [f for f in found.settings_model.model_fields if f not in names]
    return names


def _section(model: type[BaseModel], name: str) -> type[BaseModel] | None:
    """The sub-model held by field ``name`` of ``model`` (``None`` for a value field)."""
    return find_model(model.model_fields[name].annotation)


def leaf_paths(model: type[BaseModel] = SinsConfig, prefix: str = "") -> Iterator[str]:
    """Every field path of ``model`` that holds a value (depth first, declaration order;
    the learner's: every registered learner's fields)."""
    for name in model.model_fields:
        path = f"{prefix}{name}"
        if not prefix and name in NOT_FACTORS:
            continue
        if model is SinsConfig and name == "learner":
            yield from (f"{path}.{field}" for field in learner_fields())
            continue
        sub = _section(model, name)
        if sub is None:
            yield path
        else:
            yield from leaf_paths(sub, f"{path}.")


def check_path(path: str, source: str) -> None:
    """Raise a one-line :class:`InputError` unless ``path`` names a config field."""
    model: type[BaseModel] = SinsConfig
    parts = path.split(".")
    if parts[0] == "learner":
        if len(parts) == 2 and parts[1] in learner_fields():
            return
        if len(parts) == 1:
            raise InputError(
                f"{source}: factors: 'learner' is a section, not a field; name one of its "
                "fields (e.g. 'learner.kind', 'learner.max_cases')"
            )
    if parts[0] in OLD_SECTIONS:
        new = OLD_SECTIONS[parts[0]] + "".join(f".{p}" for p in parts[1:])
        raise InputError(
            f"{source}: factors: '{path}' is configuration version 3's name; write '{new}' "
            "(configuration version 4)"
        )
    from sins.config.versions import removed_hint

    removed = removed_hint(path)
    if removed is not None:
        raise InputError(f"{source}: factors: '{path}' was {removed.removeprefix('removed ')}")
    for depth, part in enumerate(parts):
        if part not in model.model_fields or (depth == 0 and part in NOT_FACTORS):
            close = difflib.get_close_matches(path, list(leaf_paths()), n=1, cutoff=0.6)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise InputError(f"{source}: factors: unknown config field '{path}'{hint}")
        sub = _section(model, part)
        if sub is None:
            if depth != len(parts) - 1:
                raise InputError(
                    f"{source}: factors: '{'.'.join(parts[: depth + 1])}' is a value, "
                    f"it has no field '{parts[depth + 1]}'"
                )
            return
        model = sub
    example = next(leaf_paths(model, f"{path}."))
    raise InputError(
        f"{source}: factors: '{path}' is a section, not a field; name one of its fields "
        f"(e.g. '{example}')"
    )


def get_path(config: BaseModel, path: str, default: Any = None) -> Any:
    """The value at ``path`` of a (validated) config (``default`` where it has none: a
    learner's setting in a configuration of another learner)."""
    value: Any = config
    for part in path.split("."):
        value = getattr(value, part, default)
    return value


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``path`` in a nested mapping in place (creating sections as needed). Setting
    ``learner.kind`` to another learner replaces the section with that learner's (its
    defaults): another learner's settings are not its own."""
    if path == "learner.kind":
        held = data.get("learner")
        if not isinstance(held, dict) or held.get("kind", "sins") != value:
            data["learner"] = {"kind": value}
            return
    *sections, leaf = path.split(".")
    node = data
    for part in sections:
        node = node.setdefault(part, {})
    node[leaf] = value


def column_name(path: str) -> str:
    """The ``trials.csv`` column that reports factor ``path`` (see the module docstring)."""
    return STANDARD_COLUMNS.get(path, path)


def csv_value(value: Any) -> Any:
    """A factor value as written in a CSV cell: scalars as they are, sequences as compact
    JSON (``[0.5,2.0]``), so a range factor is one categorical level."""
    if isinstance(value, tuple | list):
        return json.dumps(list(value), separators=(",", ":"))
    return value


def json_value(value: Any) -> Any:
    """A factor value in canonical JSON form (tuples become lists)."""
    if isinstance(value, tuple | list):
        return [json_value(v) for v in value]
    return value
