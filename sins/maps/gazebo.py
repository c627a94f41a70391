"""The static cylinders of a Gazebo world file (SDF XML), read safely.

A BARN world (:mod:`sins.maps.barn`) is an SDF ``<world>`` of a ground plane and a few
hundred static models ``unit_cylinder_K``, each one link with one cylinder collision::

    <sdf version='1.6'><world name='default'>
      <model name='unit_cylinder_0'>
        <static>1</static>
        <pose frame=''>-0.075 0.075 0 0 0 0</pose>          <!-- x y z roll pitch yaw -->
        <link name='link'><collision name='collision'>
          <geometry><cylinder><radius>0.075</radius><length>1</length></cylinder></geometry>
        ...
      <state world_name='default'> <model name='unit_cylinder_0'><pose>…</pose> … </state>

What is kept of each model with a collision: its cylinders, as discs ``(x, y, r)`` in the
world frame. The model's pose is the one its world's ``<state>`` gives, when it gives one
(Gazebo applies a world file's saved state as it loads it; in BARN both agree), composed
with its link's and collision's poses. A plane collision is the floor and is skipped, and
so is a model without collisions (nothing to bump into).

Refused, each with one line: a file over :data:`MAX_GAZEBO_WORLD_BYTES` or not UTF-8; a
DTD or entity declaration (``<!DOCTYPE``, ``<!ENTITY``: checked in the text before it is
parsed, so no entity is ever expanded); text that is not well-formed XML (a truncated
file); more than :data:`MAX_GAZEBO_ELEMENTS` elements (counted while parsing); a root
other than ``<sdf>`` or not one ``<world>``; more than :data:`MAX_GAZEBO_MODELS` models;
any geometry but cylinders and planes; a model with cylinders that is not static (BARN's
dynamic worlds move theirs); a nested model, an actor, a population or an ``<include>``
of anything but the sun and the ground plane (sins cannot resolve a ``model://`` URI); a
pose that is not six finite numbers within :data:`MAX_GAZEBO_COORD`, tilts a cylinder off
the vertical or is relative to a named frame; a radius that is not a finite number in
(0, :data:`MAX_CYLINDER_RADIUS`] m.
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from sins.errors import InputError
from sins.fileio import read_regular_file
from sins.sim.world import MAX_OBSTACLES

# Limits (docs/reliability.md, *Limits*): what a Gazebo world may cost to read.
MAX_GAZEBO_WORLD_BYTES = 16 * 2**20
"""Largest Gazebo world file, bytes (a BARN world is about 0.5 MB)."""
MAX_GAZEBO_ELEMENTS = 500_000
"""Most XML elements in a Gazebo world, counted as it is parsed (a BARN world has about
25,000): bounds the parsed tree's memory to some 100 MB, whatever the file holds."""
MAX_GAZEBO_MODELS = MAX_OBSTACLES
"""Most models in a Gazebo world (a world holds at most this many obstacles)."""
MAX_GAZEBO_COORD = 100.0
"""Largest ``|x|``, ``|y|``, ``|z|`` of a pose, m (a world's arena is at most 200 m a side)."""
MAX_CYLINDER_RADIUS = 10.0
"""Largest cylinder radius, m."""

TILT_TOLERANCE = 1e-6
"""Largest roll or pitch (rad) of an upright cylinder's pose."""

_DECLARATION = re.compile(r"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)
_HARMLESS_INCLUDES = frozenset({"model://sun", "model://ground_plane"})
_CHUNK = 2**16


@dataclass(frozen=True)
class GazeboCylinders:
    """The static cylinders of a Gazebo world.

    Attributes:
        discs: ``(N, 3)`` float64 ``x, y, r`` in the world frame (m), one row per cylinder
            collision, in the file's order.
        models: ``(N,)`` the name of each row's model.
        source: the world file.
    """

    discs: NDArray[np.float64]
    models: tuple[str, ...]
    source: Path


class _CountingBuilder(ET.TreeBuilder):
    """A tree builder that refuses more than :data:`MAX_GAZEBO_ELEMENTS` elements."""

    def __init__(self, source: str) -> None:
        super().__init__()
        self.count = 0
        self.source = source

    def start(self, tag: Any, attrs: Any) -> Any:
        self.count += 1
        if self.count > MAX_GAZEBO_ELEMENTS:
            raise InputError(
                f"{self.source}: more than the limit of {MAX_GAZEBO_ELEMENTS:,} XML elements"
            )
        return super().start(tag, attrs)


def parse_sdf(data: bytes, source: str) -> ET.Element:
    """The root element of the SDF text ``data`` (bytes of a file of at most
    :data:`MAX_GAZEBO_WORLD_BYTES`), refusing what is not UTF-8, a DTD or an entity
    declaration, malformed XML and more than :data:`MAX_GAZEBO_ELEMENTS` elements."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"{source}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    if not text.strip():
        raise InputError(f"{source}: is empty, not a Gazebo world")
    found = _DECLARATION.search(text)
    if found:
        raise InputError(
            f"{source}: has a <!{found.group(1).upper()} declaration; a Gazebo world needs "
            "none, and sins refuses DTDs and entities unparsed"
        )
    builder = _CountingBuilder(source)
    # encoding= overrides any declared one: the text checked above is the text parsed.
    parser = ET.XMLParser(target=builder, encoding="utf-8")
    raw = text.encode("utf-8")
    try:
        for at in range(0, len(raw), _CHUNK):
            parser.feed(raw[at : at + _CHUNK])
        root: ET.Element = parser.close()
    except ET.ParseError as err:
        line, column = err.position
        reason = str(err).split(":", 1)[0]
        raise InputError(
            f"{source}: not well-formed XML ({reason} at line {line}, column {column + 1})"
        ) from None
    return root


def _numbers(text: str | None, count: int, what: str, source: str) -> list[float]:
    parts = (text or "").split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != count:
        raise InputError(f"{source}: {what} must be {count} numbers, got {text!r}")
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{source}: {what} must be finite numbers, got {text!r}")
    return values


def _pose(element: ET.Element | None, what: str, source: str) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of an element's ``<pose>`` (zeros without one), checked: six
    finite numbers, within :data:`MAX_GAZEBO_COORD`, upright, in its parent's frame."""
    pose = None if element is None else element.find("pose")
    if pose is None:
        return 0.0, 0.0, 0.0
    frame = pose.get("frame") or pose.get("relative_to")
    if frame:
        raise InputError(
            f"{source}: {what}'s pose is relative to frame {frame!r}; sins reads poses in "
            "their parent's frame only"
        )
    x, y, z, roll, pitch, yaw = _numbers(pose.text, 6, f"{what}'s pose", source)
    if max(abs(x), abs(y), abs(z)) > MAX_GAZEBO_COORD:
        raise InputError(
            f"{source}: {what}'s pose ({x:g}, {y:g}, {z:g}) is more than "
            f"{MAX_GAZEBO_COORD:g} m from the origin"
        )
    if max(abs(roll), abs(pitch)) > TILT_TOLERANCE:
        raise InputError(
            f"{source}: {what} is tilted (roll {roll:g}, pitch {pitch:g} rad); sins imports "
            "upright cylinders only"
        )
    return x, y, yaw


def _compose(
    outer: tuple[float, float, float], inner: tuple[float, float, float]
) -> tuple[float, float, float]:
    x, y, yaw = outer
    c, s = math.cos(yaw), math.sin(yaw)
    return x + c * inner[0] - s * inner[1], y + s * inner[0] + c * inner[1], yaw + inner[2]


def _radius(cylinder: ET.Element, what: str, source: str) -> float:
    (r,) = _numbers(cylinder.findtext("radius"), 1, f"{what}'s cylinder radius", source)
    if not 0.0 < r <= MAX_CYLINDER_RADIUS:
        raise InputError(
            f"{source}: {what}'s cylinder radius must be in (0, {MAX_CYLINDER_RADIUS:g}] m, "
            f"got {r:g}"
        )
    return r


def _is_static(model: ET.Element) -> bool:
    return (model.findtext("static") or "").strip().lower() in ("1", "true")


def _model_discs(
    model: ET.Element, pose: tuple[float, float, float], source: str
) -> list[tuple[float, float, float]]:
    """The discs of one model's cylinder collisions (world frame), none for the floor or a
    model without collisions."""
    name = model.get("name") or "(unnamed)"
    what = f"model {name!r}"
    if model.find("model") is not None:
        raise InputError(f"{source}: {what} nests models; sins reads flat models only")
    discs = []
    for link in model.findall("link"):
        at_link = _compose(pose, _pose(link, f"{what}'s link", source))
        for collision in link.findall("collision"):
            geometry = collision.find("geometry")
            shapes = [] if geometry is None else list(geometry)
            kind = shapes[0].tag if len(shapes) == 1 else f"{len(shapes)} shapes of"
            if kind == "plane":
                continue  # the floor
            if kind != "cylinder":
                raise InputError(
                    f"{source}: {what} has {kind} geometry; sins imports cylinders (and the "
                    "ground plane) only"
                )
            x, y, _ = _compose(at_link, _pose(collision, f"{what}'s collision", source))
            discs.append((x, y, _radius(shapes[0], what, source)))
    if discs and not _is_static(model):
        raise InputError(
            f"{source}: {what} is not static; sins imports static worlds only (a moving "
            "obstacle would stand still)"
        )
    return discs


def _state_poses(world: ET.Element, source: str) -> dict[str, tuple[float, float, float]]:
    """The model poses the world's ``<state>`` sets, by model name."""
    state = world.find("state")
    if state is None:
        return {}
    return {
        str(m.get("name")): _pose(m, f"model {m.get('name')!r} in the state", source)
        for m in state.findall("model")
        if m.find("pose") is not None
    }


def _refuse_unresolvable(world: ET.Element, source: str) -> None:
    for include in world.findall("include"):
        uri = (include.findtext("uri") or "").strip()
        if uri not in _HARMLESS_INCLUDES:
            raise InputError(
                f"{source}: includes {uri or 'a model'!r}, which sins cannot resolve; "
                "inline the model in the world file"
            )
    for tag in ("actor", "population"):
        if world.find(tag) is not None:
            raise InputError(f"{source}: has an <{tag}>; sins imports static models only")


def cylinders_of(root: ET.Element, source: str) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    """``(discs, models)`` of a parsed SDF document (see :class:`GazeboCylinders`)."""
    if root.tag != "sdf":
        raise InputError(f"{source}: not an SDF file (its root element is <{root.tag}>)")
    worlds = root.findall("world")
    if len(worlds) != 1:
        raise InputError(f"{source}: an SDF file with {len(worlds)} <world> elements, not one")
    world = worlds[0]
    _refuse_unresolvable(world, source)
    models = world.findall("model")
    if len(models) > MAX_GAZEBO_MODELS:
        raise InputError(
            f"{source}: {len(models):,} models, more than the limit of {MAX_GAZEBO_MODELS:,}"
        )
    state = _state_poses(world, source)
    discs: list[tuple[float, float, float]] = []
    names: list[str] = []
    for model in models:
        name = str(model.get("name") or "(unnamed)")
        pose = state.get(name) or _pose(model, f"model {name!r}", source)
        found = _model_discs(model, pose, source)
        discs += found
        names += [name] * len(found)
    array = np.array(discs, dtype=np.float64).reshape(-1, 3)
    return array, tuple(names)


def read_gazebo_world(path: str | os.PathLike[str]) -> GazeboCylinders:
    """Read the static cylinders of a Gazebo world file (see the module docstring).

    Raises ``InputError`` (one line) for a missing, unreadable or oversized file, text
    that is not well-formed, declaration-free XML, and any model sins cannot represent.
    A world without cylinders is returned with none (the caller decides)."""
    source = Path(path)
    data = read_regular_file(source, "a Gazebo world", MAX_GAZEBO_WORLD_BYTES)
    root = parse_sdf(data, str(source))
    discs, models = cylinders_of(root, str(source))
    discs.setflags(write=False)
    return GazeboCylinders(discs=discs, models=models, source=source)
