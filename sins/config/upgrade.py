"""Configurations of an earlier version: refused with the line that upgrades them, and
upgraded by ``sins config upgrade FILE`` into a version-4 document that spells out what
the old one meant.

Version 4 (this sins) names the learner once (``learner: {kind: sins | momentum |
fixed, …}`` replaces ``tuner:``, ``cbr.enabled`` and the ``cbr:`` and ``momentum:``
sections) and removed the variant switches whose benchmark rows showed no effect
(docs/config.md, *Removed in version 4*). Nothing here runs when a version-4 document is
read: an older one is either upgraded once, explicitly, or refused.

An upgrade reads the old document as the sins of its version did — its ``preset:`` as
that version shipped it, every default of its version (versions 1 and 2 had other
defaults for ``navigator.avoid_past.gain``, ``cbr.stuck_window`` and
``navigator.avoid_past.keep``) — and writes every value out. A removed switch set to
anything but the behaviour that stayed cannot be carried over: the upgrade refuses it
with one line naming the key.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from sins.config.versions import (
    LAST_OLD_VERSION,
    old_version,
    whole,
)
from sins.errors import InputError

OLD_DEFAULTS: dict[str, Any] = {
    "robot": {
        "radius": 0.34, "v_max": 0.5, "dt": 0.1, "max_accel": 2.0, "odometry_noise": 0.0,
        "sonar": {"count": 24, "max_range": 8.0, "noise_sd": 0.0},
    },
    "navigator": {
        "sphere_of_influence": 1.5, "safety_margin": 0.15, "margin_magnitude": 100.0,
        "aggregation": "sum",
        "avoid_past": {
            "gain": 2.0, "cell": 0.5, "radius": 4.0, "saturation": 6.0, "goal_fade": 2.0,
            "extent": 64.0, "keep": "dead-ends",
        },
        "noise": True,
    },
    "params": {"obstacle_gain": 0.5, "goal_gain": 1.25, "noise_gain": 0.5,
               "noise_persistence": 10.5},
    "ranges": {"obstacle_gain": [0.0, 1.0], "goal_gain": [0.5, 2.0], "noise_gain": [0.0, 1.0],
               "noise_persistence": [1.0, 20.0]},
    "cbr": {
        "max_cases": 20, "max_case_size": 10, "representation": "high",
        "adaptation": "stochastic", "reward": "external", "control_interval": 1.0,
        "history_depth": 20, "alpha": 0.5, "beta": 1.0, "learning_rate": 0.9,
        "temperature": 0.1, "reward_bins": 8, "reward_scope": "case", "reward_prior": 1.0,
        "reward_rate": 0.3, "good_threshold": 0.5, "good_outcome": "threshold",
        "motion": "towards-goal", "stuck_window": 10, "stuck_hold": 1, "stuck_table": "case",
        "obstacle_density_radius": 2.0, "exploration": "trial", "commit": "good",
        "explore_after": 1, "reward_pooling": 0.0, "explore_step": "rho",
        "confidence_count": 10.0, "probe_rate": 0.0, "probe_step": 0.3,
        "new_case_outputs": "random", "enabled": True, "memory": "learn", "freeze_after": 0,
    },
    "trial": {"time_limit": 300.0, "goal_tolerance": 0.5},
    "tuner": "sins",
    "momentum": {
        "strategy": "ballooning", "control_interval": 1.0, "movement_threshold": 0.1,
        "progress_threshold": 0.1, "obstacle_radius": 1.5, "obstacle_threshold": 0.0,
        "deltas": {"no_movement": None, "progress": None, "blocked": None, "open": None},
    },
}
"""Every default of configuration version 3, as sins 0.1 (before version 4) had them."""

OLD_CHANGED_DEFAULTS: dict[int, dict[tuple[str, ...], Any]] = {
    2: {("navigator", "avoid_past", "gain"): 0.0, ("cbr", "stuck_window"): 0},
    3: {("navigator", "avoid_past", "keep"): "trial"},
}
"""For each old version, the defaults it changed and the value they had before it: a
document of version ``v`` meant those of every version above ``v``."""

_PAPER_CBR = {
    "max_cases": 20, "max_case_size": 10, "representation": "high", "adaptation": "stochastic",
    "reward": "external", "control_interval": 1.0, "history_depth": 20, "alpha": 0.5,
    "beta": 1.0, "learning_rate": 0.9, "temperature": 0.1, "reward_bins": 8,
    "reward_scope": "case", "reward_prior": 0.5, "reward_rate": 0.3, "good_threshold": 0.5,
    "good_outcome": "threshold", "motion": "towards-goal", "stuck_window": 0, "stuck_hold": 1,
    "stuck_table": "case", "obstacle_density_radius": 2.0, "exploration": "case",
    "commit": "good", "explore_after": 1, "reward_pooling": 0.0, "explore_step": "rho",
    "confidence_count": 10.0, "probe_rate": 0.0, "probe_step": 0.3,
    "new_case_outputs": "random", "memory": "learn", "freeze_after": 0,
}
OLD_PRESETS: dict[str, dict[str, Any]] = {
    "default": {"version": 3},
    "cautious": {
        "version": 3,
        "cbr": {"exploration": "trial", "reward_prior": 1.0, "new_case_outputs": "current",
                "commit": "better", "explore_after": 3},
    },
    "paper": {
        "version": 3,
        "cbr": _PAPER_CBR,
        "navigator": {"noise": True, "avoid_past": {"gain": 0.0}},
    },
    "turtlebot3": {"version": 3, "robot": {"radius": 0.105, "v_max": 0.22}},
}
"""The shipped configurations (``preset: NAME``) as version 3 shipped them."""

REMOVED: dict[tuple[str, ...], tuple[Any, str]] = {
    ("cbr", "probe_rate"): (0.0, "probes after good intervals"),
    ("cbr", "reward_pooling"): (0.0, "pooling a case's rewards with the library's"),
    ("cbr", "explore_step"): ("rho", "the confidence-scaled exploration step"),
    ("cbr", "good_outcome"): ("threshold", "the relative ('expected') good outcome"),
    ("cbr", "stuck_hold"): (1, "holding explored gains over several stuck intervals"),
    ("cbr", "motion"): ("towards-goal", "outcomes by raw speed or best progress"),
    ("cbr", "reward_scope"): ("case", "per-position reward tables"),
    ("navigator", "aggregation"): ("sum", "the 'max' aggregation of echoes"),
}
"""The switches version 4 removed: the value whose behaviour stayed, and what the
others were. A document setting another value cannot be upgraded."""

IGNORED_WITH: dict[tuple[str, ...], tuple[str, ...]] = {
    ("cbr", "probe_step"): ("cbr", "probe_rate"),
    ("cbr", "confidence_count"): ("cbr", "explore_step"),
    ("cbr", "stuck_table"): ("cbr", "stuck_hold"),
}
"""Removed keys that only mattered with another removed switch on: dropped whatever
their value once that switch holds the behaviour that stayed."""

def _get(data: dict[str, Any], path: tuple[str, ...]) -> Any:
    here: Any = data
    for key in path:
        here = here[key]
    return here


def _check_keys(data: Any, defaults: dict[str, Any], source: str, prefix: str = "") -> None:
    if not isinstance(data, dict):
        raise InputError(f"{source}: {prefix.rstrip('.') or '(top level)'}: expected a mapping")
    for key, value in data.items():
        if key not in defaults:
            raise InputError(f"{source}: unknown key '{prefix}{key}' (a version-3 document)")
        below = defaults[key]
        if isinstance(below, dict) and value is not None and key != "deltas":
            _check_keys(value, below, source, f"{prefix}{key}.")


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key != "deltas":
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def old_meaning(data: dict[str, Any], source: str) -> dict[str, Any]:
    """Every value of the version-1..3 document ``data``, as the sins of its version read
    it: its preset, then the defaults of its version."""
    data = dict(data)
    if "preset" in data:
        name = data.pop("preset")
        if not isinstance(name, str) or name not in OLD_PRESETS:
            raise InputError(
                f"{source}: preset: unknown configuration {name!r} (version 3 shipped "
                f"{', '.join(OLD_PRESETS)})"
            )
        data = _merge(copy.deepcopy(OLD_PRESETS[name]), data)
    version = whole(data.pop("version", LAST_OLD_VERSION))
    if version is None or not 1 <= version <= LAST_OLD_VERSION:
        raise InputError(f"{source}: version: expected 1, 2 or 3 for an upgrade")
    _check_keys(data, OLD_DEFAULTS, source)
    full = copy.deepcopy(OLD_DEFAULTS)
    for newer, changed in OLD_CHANGED_DEFAULTS.items():
        if newer > version:
            for path, value in changed.items():
                here = full
                for key in path[:-1]:
                    here = here[key]
                here[path[-1]] = value
    return _merge(full, copy.deepcopy(data))


def _coerced(value: Any, like: Any, where: str, source: str) -> Any:
    """``value`` as version 3's schema read it: the type of its default ``like``, with
    pydantic's lax coercions (``"false"``, ``0`` for a boolean; ``"1"`` for an integer)."""
    from pydantic import TypeAdapter, ValidationError

    try:
        return TypeAdapter(type(like)).validate_python(value)
    except ValidationError as err:
        message = err.errors()[0]["msg"]
        raise InputError(f"{source}: {where}: {message} (a version-3 document)") from None


def _kind(old: dict[str, Any], source: str) -> str:
    if _coerced(old["cbr"]["enabled"], True, "cbr.enabled", source) is False:
        return "fixed"
    tuner = old["tuner"]
    if tuner not in ("sins", "momentum"):
        raise InputError(f"{source}: tuner: {tuner!r} is neither sins nor momentum")
    return str(tuner)


def _removed_values(old: dict[str, Any], kind: str, source: str) -> None:
    """Refuse a removed switch that does not hold the behaviour that stayed."""
    for path, (kept, what) in REMOVED.items():
        if path[0] == "cbr" and kind != "sins":
            continue  # another learner's setting: it never ran
        value = _coerced(_get(old, path), kept, ".".join(path), source)
        if value != kept:
            raise InputError(
                f"{source}: {'.'.join(path)}: {value!r} cannot be upgraded: version 4 removed "
                f"{what} (its benchmark rows showed no effect; docs/config.md, *Removed in "
                f"version 4*); set it to {kept!r} to upgrade, or keep running it with sins 0.1"
            )
    deltas = old["momentum"].get("deltas") or {}
    if not isinstance(deltas, dict):
        raise InputError(f"{source}: momentum.deltas: expected a mapping of situations")
    if kind == "momentum" and any(v is not None for v in deltas.values()):
        raise InputError(
            f"{source}: momentum.deltas cannot be upgraded: version 4 has one delta table per "
            "strategy (sins.momentum.rules.STRATEGIES); remove the rows to upgrade"
        )


def upgrade_document(data: Any, source: str) -> dict[str, Any]:
    """The version-4 document (every value written out) that means what the version
    1..3 configuration ``data`` meant. One-line :class:`~sins.errors.InputError` for
    what cannot be carried over."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping of keys")
    old = old_meaning(data, source)
    kind = _kind(old, source)
    _removed_values(old, kind, source)
    learner: dict[str, Any] = {"kind": kind}
    if kind == "sins":
        dropped = {p[1] for p in (*REMOVED, *IGNORED_WITH) if p[0] == "cbr"} | {"enabled"}
        learner.update({k: v for k, v in old["cbr"].items() if k not in dropped})
    elif kind == "momentum":
        learner.update({k: v for k, v in old["momentum"].items() if k != "deltas"})
    navigator = {k: v for k, v in old["navigator"].items() if k != "aggregation"}
    return {
        "version": 4,
        "robot": old["robot"],
        "navigator": navigator,
        "params": old["params"],
        "ranges": old["ranges"],
        "learner": learner,
        "trial": old["trial"],
    }


def upgrade_file(path: Path, out: Path | None = None) -> tuple[Path, int | None]:
    """Upgrade the configuration file ``path`` of version 1–3 (written to ``out``,
    default: in place, atomically; the original kept beside it as ``NAME.vN.yaml``).
    Returns where it went and the old version (``None``: it is of version 4 already,
    nothing is written). Nothing is written when anything cannot be carried over."""
    from sins.config.identity import config_yaml
    from sins.config.reading import parse_model, read_yaml
    from sins.config.schema import SinsConfig

    source = str(path)
    data = read_yaml(path)
    version = old_version(data)
    if version is None:
        return path, None
    config = parse_model(SinsConfig, upgrade_document(data, source), source)
    text = config_yaml(
        config,
        f"upgraded by `sins config upgrade` from configuration version {version} "
        f"({path.name}): every value written out",
    )
    write_upgraded(path, out, text, version)
    return (out if out is not None else path), version


def write_upgraded(path: Path, out: Path | None, text: str, version: int) -> None:
    """Write an upgraded document: to ``out``, or over ``path`` with the original kept
    beside it as ``NAME.vN.yaml`` (both atomically)."""
    from sins.fileio import atomic_write_text

    if out is None:
        backup = path.with_name(f"{path.stem}.v{version}{path.suffix or '.yaml'}")
        atomic_write_text(backup, path.read_text(encoding="utf-8"))
    atomic_write_text(out if out is not None else path, text)
