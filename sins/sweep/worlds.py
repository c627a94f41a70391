"""The worlds of a grid: world files, and generator specs expanded to worlds.

A grid's ``worlds`` list mixes two kinds of entry::

    worlds:
    - ../worlds/clutter15.yaml                       # a file, relative to the grid file
    - {kind: clutter, clutter: [0.15, 0.2], seeds: [1, 2]}   # 2 × 2 generated worlds

A generated world is serialised and parsed back before use, so the world the learners
drive in is exactly the one copied into the results directory. Every world is identified
by a digest of its geometry (full precision) and clutter metadata, not by its file name.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import Field

from sins.config import MAX_ROBOT_RADIUS, MAX_SEED, ROBOT_RADIUS, Frozen, parse_model
from sins.errors import InputError
from sins.sim.generate import MAX_CLUTTER, MAX_GAP, MIN_OBSTACLE_RADIUS, generate_clutter
from sins.sim.world import (
    MAX_ARENA_SIZE,
    World,
    load_world,
    world_digest,
    world_from_dict,
    world_to_yaml,
)


class ClutterWorlds(Frozen):
    """``{kind: clutter, clutter: [...], seeds: [...]}``: one generated world per
    (clutter, seed), named ``<name><percent>-s<seed>`` (``clutter15-s1``)."""

    kind: Literal["clutter"]
    clutter: list[Annotated[float, Field(gt=0.0, lt=MAX_CLUTTER)]] = Field(min_length=1)
    seeds: list[Annotated[int, Field(ge=0, le=MAX_SEED)]] = Field(
        default_factory=lambda: [0], min_length=1
    )
    name: str = Field("clutter", min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")
    width: float = Field(30.0, gt=0.0, le=MAX_ARENA_SIZE)
    height: float = Field(30.0, gt=0.0, le=MAX_ARENA_SIZE)
    start: tuple[float, float] | None = None
    """Default: ``(min(3, width/10), min(3, height/10))``, as ``sins world generate``."""
    goal: tuple[float, float] | None = None
    """Default: the start mirrored into the opposite corner."""
    r_min: float = Field(0.4, ge=MIN_OBSTACLE_RADIUS, le=MAX_ARENA_SIZE)
    r_max: float = Field(1.2, ge=MIN_OBSTACLE_RADIUS, le=MAX_ARENA_SIZE)
    min_gap: float = Field(1.0, ge=0.0, le=MAX_GAP)
    robot_radius: float = Field(ROBOT_RADIUS, gt=0.0, le=MAX_ROBOT_RADIUS)

    @property
    def count(self) -> int:
        """How many worlds the spec makes."""
        return len(self.clutter) * len(self.seeds)


@dataclass(frozen=True)
class GridWorld:
    """One world of a grid.

    ``name`` is its ``world`` column value (a file's stem, or the generated name);
    ``digest`` identifies its content; ``text`` is the YAML copied into the results
    directory; ``origin`` says where it came from, for messages.
    """

    name: str
    world: World
    digest: str
    text: str
    origin: str




def _percent(fraction: float) -> str:
    return format(round(fraction * 100, 6), "g")


def _generated(spec: ClutterWorlds, source: str, where: str) -> list[GridWorld]:
    width, height = spec.width, spec.height
    start = spec.start or (min(3.0, width / 10), min(3.0, height / 10))
    goal = spec.goal or (width - start[0], height - start[1])
    out = []
    for clutter in spec.clutter:
        for seed in spec.seeds:
            name = f"{spec.name}{_percent(clutter)}-s{seed}"
            try:
                made = generate_clutter(
                    clutter,
                    seed,
                    width=width,
                    height=height,
                    start=start,
                    goal=goal,
                    r_min=spec.r_min,
                    r_max=spec.r_max,
                    min_gap=spec.min_gap,
                    robot_radius=spec.robot_radius,
                )
            except InputError as err:
                raise InputError(
                    f"{source}: {where} (clutter {clutter}, seed {seed}): {err}"
                ) from None
            text = world_to_yaml(made)
            world = world_from_dict(yaml.safe_load(text), f"{source}: {where}", name=name)
            origin = f"{where}: generated clutter {clutter}, seed {seed}"
            out.append(GridWorld(name, world, world_digest(world), text, origin))
    return out


def _from_file(entry: str, base_dir: Path, source: str, where: str) -> GridWorld:
    path = Path(entry)
    if not path.is_absolute():
        path = base_dir / path
    try:
        world = load_world(path)
        text = path.read_text(encoding="utf-8")
    except InputError as err:
        raise InputError(f"{source}: {where}: {err}") from None
    return GridWorld(world.name, world, world_digest(world), text, f"{where}: {entry}")


def parse_world_entries(entries: Any, source: str) -> list[str | ClutterWorlds]:
    """Validate a grid's ``worlds`` list without loading or generating anything: file
    names stay strings, generator specs become :class:`ClutterWorlds`."""
    if not isinstance(entries, list) or not entries:
        raise InputError(
            f"{source}: worlds: give a list of world files and/or generator specs "
            "such as {kind: clutter, clutter: [0.15], seeds: [1]}"
        )
    parsed: list[str | ClutterWorlds] = []
    for i, entry in enumerate(entries):
        if isinstance(entry, str):
            parsed.append(entry)
        elif isinstance(entry, dict):
            parsed.append(parse_model(ClutterWorlds, entry, source, prefix=("worlds", i)))
        else:
            raise InputError(
                f"{source}: worlds[{i}]: expected a world file name or a generator spec "
                f"mapping, got {type(entry).__name__}"
            )
    return parsed


def count_worlds(entries: Any, source: str) -> int:
    """How many worlds a grid's ``worlds`` list makes (nothing is loaded or generated)."""
    return sum(1 if isinstance(e, str) else e.count for e in parse_world_entries(entries, source))


def resolve_worlds(entries: Any, base_dir: Path, source: str) -> tuple[GridWorld, ...]:
    """Load or generate every world of a grid's ``worlds`` list, in order.

    Raises a one-line :class:`InputError` naming the grid file and the entry for a
    missing or invalid file, a bad generator spec, or two worlds with the same name.
    """
    worlds: list[GridWorld] = []
    for i, entry in enumerate(parse_world_entries(entries, source)):
        where = f"worlds[{i}]"
        if isinstance(entry, str):
            worlds.append(_from_file(entry, base_dir, source, where))
        else:
            worlds.extend(_generated(entry, source, where))
    seen: dict[str, GridWorld] = {}
    for w in worlds:
        if w.name in seen:
            raise InputError(
                f"{source}: {w.origin.split(':')[0]}: world name '{w.name}' is already used by "
                f"{seen[w.name].origin}; world names label results, so they must differ"
            )
        seen[w.name] = w
    return tuple(worlds)
