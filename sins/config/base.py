"""``Frozen``: the base of every configuration model — immutable, unknown keys refused,
numbers finite and never booleans."""

from __future__ import annotations

import typing
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationInfo, field_validator


def _accepts_bool(annotation: Any) -> bool:
    if annotation is bool or annotation is Any:
        return True
    return any(_accepts_bool(arg) for arg in typing.get_args(annotation))


def _holds_bool(value: Any, depth: int = 0) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, list | tuple) and depth < 2:
        return any(_holds_bool(v, depth + 1) for v in value)
    return False


class Frozen(BaseModel):
    """Base: immutable, unknown keys rejected, numbers finite and never booleans."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, allow_inf_nan=False, use_attribute_docstrings=True
    )

    @field_validator("*", mode="before")
    @classmethod
    def _no_booleans(cls, value: Any, info: ValidationInfo) -> Any:
        # pydantic reads true as 1: a YAML `max_cases: true` or a factor level
        # [true, 2] would be taken for a number.
        if info.field_name is None or not _holds_bool(value):
            return value
        if not _accepts_bool(cls.model_fields[info.field_name].annotation):
            raise ValueError(f"expected a number, got a boolean ({value!r})")
        return value


class LearnerSettings(Frozen):
    """The base of every learner's settings (the run configuration's ``learner:``
    section): ``kind`` is the learner's registered name (:mod:`sins.learners`). A
    subclass declares ``kind: Literal["its-name"] = "its-name"`` and its own keys."""

    kind: str

    def identity(self) -> dict[str, Any]:
        """The settings as the data a configuration's identity (its digest, a sweep
        cell's seeds) is computed from: every field. A learner whose setting names a file
        gives the file's content instead of its name (the learners depend on what it
        holds, not on where it lies)."""
        return self.model_dump(mode="json")
