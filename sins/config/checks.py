"""Numbers from outside — a command-line option, a grid level — checked against a range,
with one line naming the problem."""

from __future__ import annotations

import math
import numbers
from typing import Any

import annotated_types
from pydantic import BaseModel

from sins.errors import InputError


def interval_text(
    low: float | None, high: float | None, *, low_open: bool = False, high_open: bool = False
) -> str:
    """``[0, 1]``, ``(0, 86400]``, ``>= 1``: how a range is written in messages."""

    def text(v: float) -> str:
        return str(v) if isinstance(v, int) else f"{v:g}"

    if low is not None and high is not None:
        return f"{'(' if low_open else '['}{text(low)}, {text(high)}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {text(low)}"
    if high is not None:
        return f"{'<' if high_open else '<='} {text(high)}"
    return "(-inf, inf)"


def check_number(
    value: Any,
    name: str,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
    integer: bool = False,
) -> Any:
    """``value`` if it is a finite number (an integer with ``integer``; never a bool) in the
    range, else a one-line :class:`InputError`: ``width must be a finite number in
    (0, 200] m, got nan``. The one check every number from the command line goes through."""
    span = interval_text(low, high, low_open=low_open, high_open=high_open)
    kind = "an integer" if integer else "a finite number"
    what = f"{name} must be {kind} in {span}{' ' + unit if unit else ''}, got {value!r}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(what)
    if integer and not isinstance(value, numbers.Integral):
        raise InputError(what)
    number: Any = value
    if isinstance(number, numbers.Integral):
        number = int(number)  # exact: a huge integer must not overflow a float
    elif not math.isfinite(number):
        raise InputError(what)
    if low is not None and (number <= low if low_open else number < low):
        raise InputError(what)
    if high is not None and (number >= high if high_open else number > high):
        raise InputError(what)
    return value


def field_limits(model: type[BaseModel], field: str) -> dict[str, Any]:
    """The bounds of a numeric field of ``model`` as :func:`check_number` keywords."""
    out: dict[str, Any] = {}
    for item in model.model_fields[field].metadata:
        if isinstance(item, annotated_types.Gt):
            out.update(low=item.gt, low_open=True)
        elif isinstance(item, annotated_types.Ge):
            out.update(low=item.ge)
        elif isinstance(item, annotated_types.Lt):
            out.update(high=item.lt, high_open=True)
        elif isinstance(item, annotated_types.Le):
            out.update(high=item.le)
    return out


def check_field(model: type[BaseModel], field: str, value: Any, name: str, unit: str = "") -> Any:
    """Check a command-line value against the bounds of the config field it sets (one fact
    in one place: ``--time-limit`` has the range of ``trial.time_limit``)."""
    integer = model.model_fields[field].annotation is int
    return check_number(value, name, unit=unit, integer=integer, **field_limits(model, field))
