"""Rendering numbers and tables as Markdown for ``report.md``.

The report rounds for reading; the CSVs keep full precision. Every string that comes
from the data (factor names and levels, world names, paths, notes) goes through
:func:`text` or :func:`name`, so it can neither inject HTML nor break a table or a code
span; :func:`csv_safe` guards the CSVs against spreadsheet formula injection.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

#: Columns holding p-values (formatted ``1.23e-05`` when small).
P_COLUMNS = frozenset({"p", "p_seq", "p_partial", "p_ols", "p_cluster_cell",
                       "p_cluster_learner", "p_mixed", "p_holm"})
#: Columns holding names (shown in code font).
NAME_COLUMNS = frozenset({"term", "terms", "factor", "source"})


def fmt_p(v: object) -> str:
    """A p-value: four decimals, or scientific below 1e-4 (``< 1e-300`` for underflow)."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    x = float(v)  # type: ignore[arg-type]
    if x == 0.0:
        return "< 1e-300"
    return f"{x:.2e}" if x < 1e-4 else f"{x:.4f}"


def fmt_num(v: object) -> str:
    """A number for reading: integers as is, floats to about four significant figures."""
    if v is None:
        return ""
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        x = float(v)
        if math.isnan(x):
            return ""
        if math.isinf(x):
            return "∞" if x > 0 else "−∞"
        if x == 0.0:
            return "0"
        if x.is_integer() and abs(x) < 1e6:
            return f"{x:.0f}" if abs(x) >= 1000 else f"{x:g}"
        a = abs(x)
        if a >= 1000:
            return f"{x:.1f}"
        if a >= 1:
            return f"{x:.3f}"
        if a >= 1e-3:
            return f"{x:.4f}"
        return f"{x:.3e}"
    return str(v)


def fmt_measure(v: object) -> str:
    """A measured quantity in the response's unit (a time, a length, a median count): one
    decimal from 1 up whether or not it happens to be whole, so values read side by side
    share one format (``109.3 → 92.0 s``, not ``109.300 → 92 s``); below 1 as
    :func:`fmt_num`. Full precision stays in the CSVs."""
    if isinstance(v, float | np.floating | int | np.integer) and not isinstance(
            v, bool | np.bool_):
        x = float(v)
        if math.isfinite(x) and abs(x) >= 1.0:
            return f"{x:.1f}"
    return fmt_num(v)


def fmt_level(v: object, whole: bool) -> str:
    """A design factor's value (a level, or a point the model found between levels).

    A factor whose levels are all whole numbers (``max_cases``, ``max_case_size``: numbers
    of things) is shown as a whole number: the model treats it as continuous, and a point it
    finds between the levels is rounded to the nearest runnable value and marked ``≈``
    (``≈ 18`` for 17.884). Other factors as :func:`fmt_num`. Returned with its relation
    sign: ``"= 20"``, ``"≈ 18"``, ``"= 0.3750"``.
    """
    if whole and isinstance(v, float | np.floating | int | np.integer):
        x = float(v)
        if math.isfinite(x):
            n = round(x)
            return f"= {n}" if abs(x - n) < 1e-6 else f"≈ {n}"  # 1e-6: a level, up to rounding
    return f"= {fmt_num(v)}"


_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")
_SPECIAL = re.compile(r"([\\`*\[\]|#~!$])")
_LONE_UNDERSCORE = re.compile(r"(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])")
_SAFE_NAME = re.compile(r"[A-Za-z0-9_.:/\-\[\]^ =,+]*")


def plain(value: object) -> str:
    """``value`` as one line of text: control characters dropped, newlines and tabs as spaces."""
    return _CONTROL.sub("", re.sub(r"[\r\n\t]+", " ", str(value)))


def text(value: object) -> str:
    """``value`` as literal Markdown text: HTML and Markdown punctuation escaped.

    ``<``, ``>`` and ``&`` become entities; backslash, backtick, ``*``, ``[``, ``]``, ``|``,
    ``#``, ``~``, ``!`` and ``$`` are backslash-escaped, and so is an ``_`` that could start
    or end emphasis (``max_cases`` stays as it is).
    """
    out = plain(value)
    out = out.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    out = _SPECIAL.sub(r"\\\1", out)
    return _LONE_UNDERSCORE.sub(r"\\_", out)


def name(value: object) -> str:
    """A name (factor, term, path) in code font when that is safe, else as escaped text."""
    out = plain(value)
    if out and _SAFE_NAME.fullmatch(out) and not out.startswith(" ") and not out.endswith(" "):
        return f"`{out}`"
    return text(out)


_MARKUP = re.compile(r"\\([\\`*\[\]|#~!$_])|`([^`]*)`|&(amp|lt|gt);|\*\*")
_ENTITIES = {"amp": "&", "lt": "<", "gt": ">"}


def unmark(markdown: str) -> str:
    """A sentence of this module's Markdown as the text it reads as, for a terminal: the
    escapes of :func:`text` undone (``\\|`` is ``|``, ``&lt;`` is ``<``), the backticks of
    :func:`name`'s code spans and the ``**`` of bold dropped. Not a Markdown parser: it
    reads back what :func:`text` and :func:`name` write, and a code span holds no escape."""

    def shown(m: re.Match[str]) -> str:
        escaped, code, entity = m.groups()
        if escaped is not None:
            return escaped
        if code is not None:
            return code
        return _ENTITIES[entity] if entity is not None else ""

    return plain(_MARKUP.sub(shown, markdown))


_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_safe(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with every string cell and column name that a spreadsheet would run as a
    formula (first character ``=``, ``+``, ``-``, ``@``, tab or CR) prefixed with ``'``.

    Numbers are untouched (``-1.5`` stays a number); only text cells are guarded.
    """

    def guard(v: object) -> object:
        if isinstance(v, str) and v.startswith(_FORMULA_START):
            return "'" + v
        return v

    out = frame.copy()
    out.columns = [guard(str(c)) for c in out.columns]
    for c in out.columns:
        if pd.api.types.is_object_dtype(out[c]) or pd.api.types.is_string_dtype(out[c]):
            out[c] = out[c].map(guard)
    return out


_BARE_PIPE = re.compile(r"(?<!\\)\|")


def _escape(cell: str) -> str:
    # text() has already escaped the pipes of data; formatter output may still hold some.
    return _BARE_PIPE.sub(r"\\|", cell.replace("\n", " "))


def table(
    frame: pd.DataFrame,
    columns: Sequence[str] | None = None,
    max_rows: int | None = None,
    formatters: dict[str, Callable[[object], str]] | None = None,
) -> str:
    """A GitHub-flavoured Markdown table of ``frame`` (optionally a column selection).

    With ``max_rows``, only the first rows are shown and a line says how many were left out.
    """
    cols = list(columns) if columns is not None else [str(c) for c in frame.columns]
    shown = frame if max_rows is None else frame.head(max_rows)
    formatters = formatters or {}
    head = [text(c) for c in cols]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in shown.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            if c in formatters:
                cell = formatters[c](v)
            elif c in P_COLUMNS:
                cell = fmt_p(v)
            elif c in NAME_COLUMNS and isinstance(v, str) and v:
                cell = name(v)
            elif isinstance(v, str):
                cell = text(v)
            else:
                cell = fmt_num(v)
            cells.append(_escape(cell))
        lines.append("| " + " | ".join(cells) + " |")
    out = "\n".join(lines)
    if max_rows is not None and len(frame) > max_rows:
        out += f"\n\n*… {len(frame) - max_rows} more row(s) in the CSV.*"
    return out


def bullet(items: Sequence[str]) -> str:
    """A Markdown bullet list."""
    return "\n".join(f"* {i}" for i in items)
