"""Grid files of version 1 (configuration version 3's paths, ``cbr.max_cases``)
upgraded to version 2 by ``sins config upgrade GRID``, cell for cell: every cell of the
upgraded grid is checked to be the configuration its old cell meant, or nothing is
written (:mod:`sins.config.upgrade` does the same for one configuration)."""

from __future__ import annotations

import copy
import itertools
from pathlib import Path
from typing import Any

from sins.config import SinsConfig, parse_model, read_yaml
from sins.config.upgrade import (
    IGNORED_WITH,
    LAST_OLD_VERSION,
    REMOVED,
    old_meaning,
    upgrade_document,
    write_upgraded,
)
from sins.config.versions import GRID_VERSION_BEFORE, is_old_grid
from sins.errors import InputError

FACTOR_PATHS: dict[str, str] = {"cbr": "learner", "momentum": "learner"}
"""Version-3 sections whose keys are the learner's in version 4."""


def _upgrade_factors(
    factors: dict[str, Any], base_kind: str, source: str
) -> tuple[dict[str, Any], str]:
    """Version-1 grid factors as version-2 ones, and the base learner they imply."""
    out: dict[str, Any] = {}
    choosing = [p for p in factors if p in ("tuner", "cbr.enabled")]
    if len(choosing) > 1:
        raise InputError(
            f"{source}: factors: tuner and cbr.enabled both choose the learner; version 4 "
            "has one factor, learner.kind: list the learners in it (e.g. [sins, momentum, "
            "fixed]) and upgrade again"
        )
    for path, levels in factors.items():
        if not isinstance(levels, list):
            raise InputError(f"{source}: factors.{path}: expected a list of levels")
        if path == "tuner":
            out["learner.kind"] = list(levels)
            continue
        if path == "cbr.enabled":
            out["learner.kind"] = [base_kind if on else "fixed" for on in levels]
            continue
        parts = tuple(path.split("."))
        if parts in REMOVED:
            kept = REMOVED[parts][0]
            if any(level != kept for level in levels):
                raise InputError(
                    f"{source}: factors.{path}: version 4 removed {REMOVED[parts][1]}; "
                    "drop the factor to upgrade"
                )
            continue
        if parts in IGNORED_WITH or path.startswith("momentum.deltas"):
            continue
        if parts[0] in FACTOR_PATHS:
            out[".".join((FACTOR_PATHS[parts[0]], *parts[1:]))] = levels
        else:
            out[path] = levels
    kinds = out.get("learner.kind", [base_kind])
    if any(p.startswith("learner.") and p != "learner.kind" for p in out) and len(set(kinds)) > 1:
        raise InputError(
            f"{source}: factors: a learner's setting is crossed with several learners; "
            "version 4 refuses the cells of learners without that setting: split the grid"
        )
    return out, base_kind


def upgrade_grid(data: Any, source: str) -> dict[str, Any]:
    """A version-1 grid file (version-3 configuration paths) as a version-2 one: its
    ``base`` written as the differences from the version-4 defaults (so the cells mean
    what they meant), its factor paths renamed (``cbr.X`` → ``learner.X``; ``tuner`` and
    ``cbr.enabled`` → ``learner.kind``)."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping of keys")
    base_doc = data.get("base") or {}
    if not isinstance(base_doc, dict):
        raise InputError(f"{source}: base: expected a mapping of keys")
    full = upgrade_document(base_doc, f"{source}: base")
    factors, kind = _upgrade_factors(dict(data.get("factors") or {}), full["learner"]["kind"],
                                     source)
    from sins.learners import entry

    defaults = SinsConfig(learner=entry(kind).defaults()).model_dump(mode="json")
    base = _difference(full, defaults)
    base.pop("version", None)
    if kind != "sins":
        base["learner"] = {"kind": kind, **base.get("learner", {})}
    out = {k: v for k, v in data.items() if k not in ("version", "base", "factors")}
    doc: dict[str, Any] = {"version": 2}
    if base:
        doc["base"] = base
    if factors:
        doc["factors"] = factors
    doc.update(out)
    return doc


def _difference(full: dict[str, Any], defaults: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in full.items():
        base = defaults.get(key)
        if isinstance(value, dict) and isinstance(base, dict):
            below = _difference(value, base)
            if below:
                out[key] = below
        elif value != base:
            out[key] = value
    return out




def _old_cells(data: dict[str, Any], source: str) -> list[SinsConfig]:
    """Every cell of the version-1 grid ``data``, as the configuration the old code ran
    (its base read as version 3 did, each factor level set on it)."""
    base = old_meaning(dict(data.get("base") or {}), f"{source}: base")
    if data.get("time_limit") is not None:
        base["trial"]["time_limit"] = data["time_limit"]
    factors = dict(data.get("factors") or {})
    out = []
    for combo in itertools.product(*factors.values()):
        cell = copy.deepcopy(base)
        for path, level in zip(factors, combo, strict=True):
            here = cell
            *sections, leaf = path.split(".")
            for part in sections:
                here = here.setdefault(part, {})
            here[leaf] = level
        doc = upgrade_document({"version": LAST_OLD_VERSION, **cell}, source)
        out.append(parse_model(SinsConfig, doc, source))
    return out


def _new_cells(doc: dict[str, Any], source: str) -> list[SinsConfig]:
    """Every cell of the version-2 grid ``doc``, as :func:`sins.sweep.grid.load_grid`
    builds them (without its worlds)."""
    from sins.config import resolve_preset
    from sins.sweep.factors import set_path
    from sins.sweep.grid import _check_learner_settings, _factor

    base = parse_model(SinsConfig, resolve_preset(doc.get("base") or {}, source), source)
    data = base.model_dump()
    if doc.get("time_limit") is not None:
        set_path(data, "trial.time_limit", doc["time_limit"])
    raw = dict(doc.get("factors") or {})
    kinds = raw.get("learner.kind")
    factors = [_factor(p, levels, data, source, kinds) for p, levels in raw.items()]
    out = []
    for combo in itertools.product(*(f.levels for f in factors)):
        levels = tuple((f.path, v) for f, v in zip(factors, combo, strict=True))
        _check_learner_settings(levels, base.learner.kind, "a cell", source)
        cell = copy.deepcopy(data)
        for path, value in levels:
            set_path(cell, path, value)
        out.append(SinsConfig.model_validate(cell))
    return out


def upgrade_grid_checked(data: Any, source: str) -> dict[str, Any]:
    """:func:`upgrade_grid`, refused unless every upgraded cell is the configuration its
    old cell meant."""
    doc = upgrade_grid(data, source)
    old, new = _old_cells(data, source), _new_cells(doc, source)
    if len(old) != len(new):
        raise InputError(
            f"{source}: cannot be upgraded cell for cell ({len(old)} cells would become "
            f"{len(new)}); write it as version 2 by hand (docs/sweep.md)"
        )
    for i, (a, b) in enumerate(zip(old, new, strict=True)):
        if a != b:
            changed = [k for k in a.model_dump() if a.model_dump()[k] != b.model_dump()[k]]
            raise InputError(
                f"{source}: cannot be upgraded cell for cell: cell {i} would change in "
                f"{', '.join(changed)} (a setting of one learner in a grid of several?); "
                "write it as version 2 by hand (docs/sweep.md)"
            )
    return doc


def upgrade_grid_file(path: Path, out: Path | None = None) -> tuple[Path, bool]:
    """Upgrade the version-1 grid file ``path`` (to ``out``, default: in place, the
    original kept as ``NAME.v1.yaml``). Returns where it went and whether anything was
    written (``False``: it is of version 2 already)."""
    import yaml

    data = read_yaml(path)
    if not is_old_grid(data):
        return path, False
    doc = upgrade_grid_checked(data, str(path))
    text = (
        f"# upgraded by `sins config upgrade` from grid version 1 ({path.name}); the "
        "cells mean what they meant\n" + yaml.safe_dump(doc, sort_keys=False, width=100)
    )
    write_upgraded(path, out, text, GRID_VERSION_BEFORE)
    return (out if out is not None else path), True
