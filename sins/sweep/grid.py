"""Grid files: what a sweep crosses, validated once into frozen objects.

A grid file is YAML::

    version: 2
    base: {trial: {goal_tolerance: 0.5}}   # a partial SinsConfig over the defaults
                                            # ({preset: paper, …}: over a shipped one)
    factors:                                # dotted config paths → lists of levels
      learner.max_cases: [10, 20, 40, 80]   # (learner.kind: [sins, momentum, fixed]
      learner.max_case_size: [5, 10, 15, 20] #  varies the learner itself)
    worlds: [../worlds/clutter15.yaml]      # files (relative to this file) and/or specs
    arms:                                   # optional: named configurations over the
      SINS: {learner: sins}                 #  base (each may name a preset), crossed
      paper: {preset: paper}                #  with the worlds and factors
    learners: 5                             # independent learners per cell
    trials: 30                              # experience levels per learner
    seed: 1                                 # root seed
    time_limit: 300                         # seconds per trial (sets trial.time_limit)

A *cell* is one world × one arm (when the grid names arms) × one level of every factor;
cells are numbered from 0 with the worlds outermost, then the arms, and the last factor
varying fastest; a grid with arms has an ``arm`` column. A learner's setting crossed with a
learner that lacks it, or two cells of one configuration, are refused (they would be the
same learners under two labels). A grid of version 1 (configuration version 3's paths,
``cbr.max_cases``) is refused with the line that upgrades it. Every problem is a one-line
:class:`~sins.errors.InputError` naming the file, the key and, for typos, a suggestion —
before anything runs.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import Field, ValidationError, model_validator

from sins.agent.trials import TRIAL_COLUMNS
from sins.config import (
    MAX_SEED,
    MAX_TIME_LIMIT,
    MAX_TRIALS,
    Frozen,
    SinsConfig,
    canonical_json,
    identity_dump,
    parse_model,
    read_yaml,
    resolve_preset,
)
from sins.config.reading import located
from sins.errors import InputError
from sins.sim.simbody import SimBody
from sins.sim.world import check_goal_tolerance
from sins.sweep.factors import check_path, column_name, csv_value, get_path, json_value, set_path
from sins.sweep.seeding import cell_identity, learner_seed
from sins.sweep.worlds import GridWorld, count_worlds, resolve_worlds

GRID_VERSION = 2
"""The grid format (2: configuration version 4's paths, ``learner.*``)."""

# Limits (docs/reliability.md, *Limits*), checked before any world is generated or any
# cell is built, so an absurd grid is refused at once.
MAX_SWEEP_CELLS = 10_000
"""Most cells (worlds × factor levels) in a grid."""
MAX_SWEEP_LEARNERS = 100_000
"""Most learners (cells × learners per cell) in a grid."""
MAX_SWEEP_TRIALS = 1_000_000
"""Most trials (learners × trials per learner) in a grid."""


class GridFile(Frozen):
    """The grid file as written (worlds and factors are checked by :func:`load_grid`)."""

    version: int = Field(GRID_VERSION, ge=1)
    base: SinsConfig = SinsConfig()
    factors: dict[str, Any] = Field(default_factory=dict)
    worlds: list[Any] = Field(min_length=1)
    arms: dict[str, dict[str, Any]] = Field(default_factory=dict)
    """Named partial configurations over ``base`` (each may start from ``preset: NAME``)."""
    learners: int = Field(5, ge=1, le=MAX_SWEEP_LEARNERS)
    trials: int = Field(30, ge=1, le=MAX_TRIALS)
    seed: int = Field(0, ge=0, le=MAX_SEED)
    time_limit: float | None = Field(None, gt=0.0, le=MAX_TIME_LIMIT)

    @model_validator(mode="after")
    def _version(self) -> GridFile:
        if self.version > GRID_VERSION:
            raise ValueError(
                f"grid version {self.version} is newer than this sins supports ({GRID_VERSION})"
            )
        return self


@dataclass(frozen=True)
class Factor:
    """A varied config field: its dotted ``path``, its ``trials.csv`` ``column`` and its
    validated ``levels`` in grid order."""

    path: str
    column: str
    levels: tuple[Any, ...]


@dataclass(frozen=True)
class Cell:
    """One combination: a world and one level of each factor, with the resulting config."""

    index: int
    world: GridWorld
    levels: tuple[tuple[str, Any], ...]
    config: SinsConfig
    identity: str
    arm: str = ""
    """Its arm's name (``""`` in a grid without arms)."""

    def seed(self, root: int, learner: int) -> int:
        """The seed of learner ``learner`` of this cell (see :mod:`sins.sweep.seeding`)."""
        return learner_seed(root, self.identity, learner)

    def label(self) -> str:
        """Short human label: ``clutter15 max_cases=10 max_case_size=5``."""
        parts = [self.world.name, *([f"arm={self.arm}"] if self.arm else []),
                 *(f"{column_name(p)}={csv_value(v)}" for p, v in self.levels)]
        return " ".join(parts)


@dataclass(frozen=True)
class Grid:
    """A validated grid: its worlds, factors and cells (see the module docstring)."""

    source: Path
    base: SinsConfig
    factors: tuple[Factor, ...]
    worlds: tuple[GridWorld, ...]
    cells: tuple[Cell, ...]
    learners: int
    trials: int
    seed: int
    arms: tuple[tuple[str, SinsConfig], ...] = ()
    """The named arms and their configurations (the base under each), in grid order."""

    @property
    def n_learners(self) -> int:
        return len(self.cells) * self.learners

    @property
    def n_trials(self) -> int:
        return self.n_learners * self.trials

    def learner_keys(self) -> Iterator[tuple[int, int]]:
        """Every ``(cell, learner)`` in order."""
        for cell in self.cells:
            for learner in range(self.learners):
                yield cell.index, learner

    @property
    def extra_columns(self) -> tuple[str, ...]:
        """The ``arm`` column (with arms) and the factor columns that
        ``sins.agent.trials.TRIAL_COLUMNS`` does not already hold."""
        arm = ("arm",) if self.arms else ()
        return (*arm, *(f.column for f in self.factors if f.column not in TRIAL_COLUMNS))

    @property
    def label_columns(self) -> tuple[str, ...]:
        """Columns that describe a cell in ``cells.csv``: world, clutter, the arm (with
        arms), the factors."""
        arm = ("arm",) if self.arms else ()
        return ("world", "clutter", *arm, *(f.column for f in self.factors))

    def cell_labels(self, cell: Cell) -> dict[str, Any]:
        """A cell's values of :attr:`label_columns`, as written in CSV."""
        clutter = cell.world.world.clutter
        out: dict[str, Any] = {
            "world": cell.world.name,
            "clutter": "" if clutter is None else clutter,
        }
        if self.arms:
            out["arm"] = cell.arm
        for f in self.factors:
            out[f.column] = csv_value(get_path(cell.config, f.path, ""))
        return out

    def identity(self) -> dict[str, Any]:
        """Everything the results depend on, as JSON data: two grids with equal identities
        produce the same learners (file names and world file paths are not part of it)."""
        identity = {
            "format": "sins-sweep-grid",
            "version": GRID_VERSION,
            "base": identity_dump(self.base),
            "factors": [[f.path, [json_value(v) for v in f.levels]] for f in self.factors],
            "worlds": [{"name": w.name, "digest": w.digest} for w in self.worlds],
            "learners": self.learners,
            "trials": self.trials,
            "seed": self.seed,
        }
        if self.arms:  # absent without arms: a grid without them keeps its identity
            identity["arms"] = [[name, identity_dump(config)] for name, config in self.arms]
        return identity

    @property
    def sha256(self) -> str:
        return hashlib.sha256(canonical_json(self.identity()).encode()).hexdigest()

    def canonical_yaml(self, world_files: dict[str, str]) -> str:
        """The grid as run: the full base configuration, the factors, and ``world_files``
        (world name → path written in place of each world). Loading it gives an equal
        :meth:`identity`."""
        doc = {
            "version": GRID_VERSION,
            "base": self.base.model_dump(mode="json"),
            "factors": {f.path: [json_value(v) for v in f.levels] for f in self.factors},
            **({"arms": {name: config.model_dump(mode="json") for name, config in self.arms}}
               if self.arms else {}),
            "worlds": [world_files[w.name] for w in self.worlds],
            "learners": self.learners,
            "trials": self.trials,
            "seed": self.seed,
        }
        head = (
            "# sins sweep: the grid as run (canonical form: the full base configuration;\n"
            "# the worlds are copies in worlds/). Its SHA-256 identity is in manifest.json.\n"
        )
        return head + yaml.dump(doc, Dumper=_GridDumper, sort_keys=False, width=100)


class _GridDumper(yaml.SafeDumper):
    """Block mappings, one-line lists: ``learner.max_cases: [10, 20]``."""


_GridDumper.add_representer(
    list,
    lambda dumper, data: dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=True),
)


def _first_message(err: ValidationError) -> str:
    first = err.errors()[0]
    msg = str(first["msg"]).removeprefix("Value error, ")
    return located(msg, tuple(first["loc"]))


def _validated(data: dict[str, Any]) -> SinsConfig:
    return SinsConfig.model_validate(data)


def _base(spec: GridFile, source: str) -> SinsConfig:
    if spec.time_limit is None:
        return spec.base
    if "time_limit" in spec.base.trial.model_fields_set:
        raise InputError(
            f"{source}: time_limit is given twice (top level and base.trial.time_limit); keep one"
        )
    if "trial.time_limit" in spec.factors:
        raise InputError(
            f"{source}: time_limit: trial.time_limit is also a factor; drop the top-level "
            "time_limit"
        )
    data = spec.base.model_dump()
    set_path(data, "trial.time_limit", spec.time_limit)
    return _validated(data)


def _factor(
    path: str, raw: Any, base: dict[str, Any], source: str, kinds: list[Any] | None = None
) -> Factor:
    """The factor ``path`` with its levels ``raw``, each validated on ``base`` — a
    learner's setting on the first of the grid's learners (``kinds``: the levels of its
    ``learner.kind`` factor, if any) that has it."""
    check_path(path, source)
    if path.startswith("learner.") and path != "learner.kind" and kinds:
        base = copy.deepcopy(base)
        for kind in kinds:
            set_path(base, "learner.kind", kind)
            if path.removeprefix("learner.") in base.get("learner", {}) or _has_setting(
                kind, path
            ):
                break
    where = f"{source}: factors.{path}"
    if not isinstance(raw, list):
        raise InputError(
            f"{where}: expected a list of levels, got {type(raw).__name__} "
            f"(write [{raw}] for one level, or set it in base)"
        )
    if not raw:
        raise InputError(f"{where}: empty list; give at least one level")
    if len(raw) > MAX_SWEEP_CELLS:
        raise InputError(
            f"{where}: {len(raw)} levels, more than the limit of {MAX_SWEEP_CELLS:,} cells"
        )
    levels: list[Any] = []
    for level in raw:
        data = copy.deepcopy(base)
        set_path(data, path, level)
        try:
            value = get_path(_validated(data), path)
        except ValidationError as err:
            raise InputError(f"{where}: level {level!r}: {_first_message(err)}") from None
        if value in levels:
            raise InputError(f"{where}: level {level!r} is listed twice")
        levels.append(value)
    return Factor(path, column_name(path), tuple(levels))


def _has_setting(kind: Any, path: str) -> bool:
    from sins.learners import entry

    try:
        return path.removeprefix("learner.") in entry(str(kind)).settings_model.model_fields
    except InputError:
        return False


def _cells(
    base: SinsConfig,
    factors: list[Factor],
    worlds: tuple[GridWorld, ...],
    source: str,
    arms: tuple[tuple[str, SinsConfig], ...] = (),
) -> tuple[Cell, ...]:
    cells: list[Cell] = []
    fitted: set[tuple[str, str]] = set()
    seen: dict[str, str] = {}
    for world, (arm, under), combo in itertools.product(
        worlds, arms or (("", base),), itertools.product(*(f.levels for f in factors))
    ):
        levels = tuple((f.path, v) for f, v in zip(factors, combo, strict=True))
        label = ", ".join(
            [*([f"arm={arm}"] if arm else []), *(f"{p}={csv_value(v)}" for p, v in levels)]
        ) or "the base"
        _check_learner_settings(levels, under.learner.kind, label, source)
        data = under.model_dump()
        for path, value in levels:
            set_path(data, path, value)
        try:
            config = _validated(data)
        except ValidationError as err:
            raise InputError(
                f"{source}: factors: the combination {label} is not a valid configuration "
                f"({_first_message(err)})"
            ) from None
        fit = {
            "robot": config.robot.model_dump(mode="json"),
            "goal_tolerance": config.trial.goal_tolerance,
        }
        robot_key = (world.digest, canonical_json(fit))
        if robot_key not in fitted:
            try:
                SimBody(world.world, config.robot, np.random.default_rng(0))
                check_goal_tolerance(world.world, config.trial.goal_tolerance)
            except InputError as err:
                raise InputError(f"{source}: {world.origin} with {label}: {err}") from None
            fitted.add(robot_key)
        identity = cell_identity(config, world.digest)
        if identity in seen:
            raise InputError(
                f"{source}: factors: the combinations {seen[identity]} and {label} in "
                f"{world.name} are the same configuration: their learners would be one arm "
                "under two labels; drop one of them"
            )
        seen[identity] = label
        cells.append(Cell(len(cells), world, levels, config, identity, arm))
    return tuple(cells)


ARM_NAME = r"^[A-Za-z0-9][A-Za-z0-9 _.()+-]{0,59}$"
"""What an arm's name may be: it is a column's value and names results."""


def _arms(spec: GridFile, base: SinsConfig, source: str) -> tuple[tuple[str, SinsConfig], ...]:
    """Each arm's configuration: its partial configuration (its ``preset`` first) over the
    base."""
    import re

    from sins.config import deep_merge

    out = []
    for name, partial in spec.arms.items():
        if not re.fullmatch(ARM_NAME, name):
            raise InputError(f"{source}: arms: {name!r} is not an arm name (letters, digits, "
                             "spaces and _.()+- , at most 60)")
        where = f"{source}: arms.{name}"
        data = deep_merge(base.model_dump(), resolve_preset(partial, where))
        out.append((name, parse_model(SinsConfig, data, where)))
    return tuple(out)


def _check_learner_settings(
    levels: tuple[tuple[str, Any], ...], base_kind: str, label: str, source: str
) -> None:
    """Refuse a combination that sets a learner's setting on a learner without it."""
    from sins.learners import entry

    kind = next((v for p, v in levels if p == "learner.kind"), base_kind)
    try:
        fields = entry(kind).settings_model.model_fields
    except InputError:
        return  # an unknown learner: its level was refused already
    for path, _ in levels:
        key = path.removeprefix("learner.")
        if path.startswith("learner.") and key != "kind" and key not in fields:
            raise InputError(
                f"{source}: factors: the combination {label} sets {path}, a setting the "
                f"{kind} learner does not have; vary a learner's settings in a grid of that "
                "learner alone"
            )


def check_size(spec: GridFile, source: str) -> None:
    """Refuse a grid over :data:`MAX_SWEEP_CELLS`, :data:`MAX_SWEEP_LEARNERS` or
    :data:`MAX_SWEEP_TRIALS`, counting before anything is generated or built."""
    cells = count_worlds(spec.worlds, source) * max(1, len(spec.arms))
    for levels in spec.factors.values():
        cells *= len(levels) if isinstance(levels, list) else 1
    learners = cells * spec.learners
    trials = learners * spec.trials
    for what, n, limit in (
        ("cells (worlds × factor levels)", cells, MAX_SWEEP_CELLS),
        ("learners (cells × learners)", learners, MAX_SWEEP_LEARNERS),
        ("trials (learners × trials)", trials, MAX_SWEEP_TRIALS),
    ):
        if n > limit:
            raise InputError(
                f"{source}: the grid has {n:,} {what}, more than the limit of {limit:,}; "
                "split it into smaller sweeps"
            )


def _refuse_older(raw: Any, source: str) -> None:
    """A grid of version 1, or whose base is a configuration of version 3 or older, is
    refused with the line that upgrades it."""
    from sins.config.versions import is_old_grid, old_version

    upgrade = f"`sins config upgrade {source}` writes it out as version {GRID_VERSION}"
    if is_old_grid(raw):
        raise InputError(
            f"{source}: grid version 1 names configuration version 3's keys (cbr.max_cases, "
            f"tuner, …); {upgrade}"
        )
    if isinstance(raw, dict) and old_version(raw.get("base")) is not None:
        raise InputError(
            f"{source}: base: a configuration of version {old_version(raw['base'])}; {upgrade}"
        )


def load_grid(path: Path) -> Grid:
    """Read and validate a grid file: worlds loaded or generated, every cell's config built.

    Raises a one-line :class:`InputError` for an unknown key or factor (with a
    suggestion), an empty or malformed level list, an invalid level or combination, a
    missing or invalid world, a learner or trial count below 1.
    """
    source = str(path)
    raw = read_yaml(path)
    _refuse_older(raw, source)
    if isinstance(raw, dict) and isinstance(raw.get("base"), dict):
        raw = {**raw, "base": resolve_preset(raw["base"], f"{source}: base")}
    spec = parse_model(GridFile, raw, source)
    check_size(spec, source)
    base = _base(spec, source)
    base_data = base.model_dump()
    kinds = spec.factors.get("learner.kind")
    kinds = kinds if isinstance(kinds, list) else None
    factors = [_factor(str(p), raw, base_data, source, kinds) for p, raw in spec.factors.items()]
    worlds = resolve_worlds(spec.worlds, path.parent, source)
    arms = _arms(spec, base, source)
    cells = _cells(base, factors, worlds, source, arms)
    return Grid(
        source=path,
        base=base,
        factors=tuple(factors),
        worlds=worlds,
        cells=cells,
        learners=spec.learners,
        trials=spec.trials,
        seed=spec.seed,
        arms=arms,
    )


def identity_diff(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """Names of what differs between two grid identities (``learners``,
    ``factors.learner.max_cases``, ``base.trial.time_limit``, ``worlds``, …)."""
    out: list[str] = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        if key == "base" and isinstance(a, dict) and isinstance(b, dict):
            out.extend(f"base.{p}" for p in _dict_diff(a, b))
        elif key == "factors" and isinstance(a, list) and isinstance(b, list):
            fa, fb = {p: v for p, v in a}, {p: v for p, v in b}
            changed = [f"factors.{p}" for p in sorted(set(fa) | set(fb)) if fa.get(p) != fb.get(p)]
            out.extend(changed or ["factors (order)"])
        else:
            out.append(key)
    return out


def _dict_diff(a: dict[str, Any], b: dict[str, Any], prefix: str = "") -> list[str]:
    out: list[str] = []
    for key in sorted(set(a) | set(b)):
        va, vb = a.get(key), b.get(key)
        if va == vb:
            continue
        if isinstance(va, dict) and isinstance(vb, dict):
            out.extend(_dict_diff(va, vb, f"{prefix}{key}."))
        else:
            out.append(f"{prefix}{key}")
    return out
