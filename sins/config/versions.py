"""Which version a configuration or grid document is, and the line that refuses one
older than this sins reads (its upgrade: :mod:`sins.config.upgrade`)."""

from __future__ import annotations

from typing import Any

from sins.errors import InputError

LAST_OLD_VERSION = 3
"""The newest configuration version this module upgrades (the one before 4)."""

GRID_VERSION_BEFORE = 1
"""Grid files of this version name version-3 configuration paths (``cbr.max_cases``)."""

OLD_SECTIONS = frozenset({"cbr", "tuner", "momentum"})
"""Top-level keys only a document of version 3 or older has."""


def whole(value: Any) -> int | None:
    """``value`` as the whole number a ``version`` field reads as (``1``, ``1.0``,
    ``"1"``), or ``None`` (absent, or not a whole number: left for validation)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, str) and value.strip().isdecimal():
        return int(value.strip())
    return None


def old_version(data: Any) -> int | None:
    """The version of a configuration document older than version 4 (``None``: not
    one). A document with no ``version`` but a section only older versions had
    (``cbr``, ``tuner``, ``momentum``) is of version 3."""
    if not isinstance(data, dict):
        return None
    version = whole(data.get("version"))
    if version is not None:
        return version if 1 <= version <= LAST_OLD_VERSION else None
    if "version" not in data and OLD_SECTIONS & set(data):
        return LAST_OLD_VERSION
    return None


def older_message(version: int, source: str | None) -> str:
    """The line that refuses a document of an older version and names the upgrade."""
    target = source if source else "FILE"
    return (
        f"configuration version {version} is older than this sins' (4, which names the "
        f"learner once: learner: {{kind: ...}}); `sins config upgrade {target}` writes it "
        "out as version 4"
    )


def refuse_older(data: Any, source: str | None = None) -> None:
    """Refuse a configuration document older than version 4, with the line naming its
    upgrade (an :class:`~sins.errors.InputError` naming ``source`` when given, else a
    ``ValueError`` for a model's validation)."""
    version = old_version(data)
    if version is None:
        return
    if source is not None:
        raise InputError(f"{source}: {older_message(version, source)}")
    raise ValueError(older_message(version, None))


def is_old_grid(data: Any) -> bool:
    """Whether ``data`` is a grid file of version 1 (its paths are version 3's): it says
    so, or says no version and names a version-3 path or base."""
    if not isinstance(data, dict):
        return False
    if "version" in data:
        return whole(data["version"]) == GRID_VERSION_BEFORE
    factors = data.get("factors")
    paths = [str(p) for p in factors] if isinstance(factors, dict) else []
    old_path = any(p.split(".")[0] in OLD_SECTIONS for p in paths)
    return old_path or old_version(data.get("base")) is not None


REMOVED_KEYS: dict[str, str] = {
    "navigator.aggregation": "the echoes' repulsions are summed",
    "learner.probe_rate": "no probes after good intervals",
    "learner.probe_step": "no probes after good intervals",
    "learner.reward_pooling": "each case's own reward table",
    "learner.explore_step": "an exploration step of ρ",
    "learner.confidence_count": "an exploration step of ρ",
    "learner.good_outcome": "good when ρ ≤ good_threshold",
    "learner.stuck_hold": "a trial judged after one interval",
    "learner.stuck_table": "a trial judged after one interval",
    "learner.motion": "speed towards the goal",
    "learner.reward_scope": "one reward table per case",
    "learner.enabled": "learner: {kind: fixed} for fixed gains",
    "learner.deltas": "each strategy's own delta table",
}
"""Keys configuration version 4 removed (by their version-4 path), and what stayed."""

SECTIONS_BEFORE: dict[str, str] = {
    "cbr": "learner: {kind: sins, ...}",
    "momentum": "learner: {kind: momentum, ...}",
    "tuner": "learner: {kind: ...}",
}
"""Version-3 top-level keys, and their version-4 spelling."""


def removed_hint(path: str) -> str | None:
    """Why the version-4 key ``path`` is unknown, when version 4 removed or renamed it."""
    if path in SECTIONS_BEFORE:
        return f"configuration version 3's key; version 4 writes {SECTIONS_BEFORE[path]}"
    if path in REMOVED_KEYS:
        return (f"removed in configuration version 4 ({REMOVED_KEYS[path]}: docs/config.md, "
                "*Removed in version 4*)")
    return None
