"""Factors: dotted paths into :class:`~sins.config.SinsConfig` and the levels they take.

A factor is named by the path of one configuration *field* (a leaf, not a section), as
in ``cbr.max_cases`` or ``ranges.goal_gain``. This module resolves and checks such paths
(with a "did you mean" for typos), reads and writes values at a path, and names the
``trials.csv`` column a factor is reported in.

Column convention: the five CBR fields that ``sins run`` already reports keep their
short ``trials.csv`` names (``cbr.max_cases`` → ``max_cases``, likewise
``max_case_size``, ``representation``, ``adaptation``, ``reward``); every other factor's
column is its dotted path exactly as written in the grid (``cbr.temperature``,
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
    "cbr.max_cases": "max_cases",
    "cbr.max_case_size": "max_case_size",
    "cbr.representation": "representation",
    "cbr.adaptation": "adaptation",
    "cbr.reward": "reward",
}
"""Factor paths already reported by :data:`sins.agent.trials.TRIAL_COLUMNS`, and their column."""

NOT_FACTORS: frozenset[str] = frozenset({"version"})
"""Fields that are bookkeeping, never a factor."""


def _section(model: type[BaseModel], name: str) -> type[BaseModel] | None:
    """The sub-model held by field ``name`` of ``model`` (``None`` for a value field)."""
    return find_model(model.model_fields[name].annotation)


def leaf_paths(model: type[BaseModel] = SinsConfig, prefix: str = "") -> Iterator[str]:
    """Every field path of ``model`` that holds a value (depth first, declaration order)."""
    for name in model.model_fields:
        path = f"{prefix}{name}"
        if not prefix and name in NOT_FACTORS:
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


def get_path(config: BaseModel, path: str) -> Any:
    """The value at ``path`` of a (validated) config."""
    value: Any = config
    for part in path.split("."):
        value = getattr(value, part)
    return value


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``path`` in a nested mapping in place (creating sections as needed)."""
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
