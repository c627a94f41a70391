"""Many simulated robots in one world: one pymunk space, robots that pass through each other.

A :class:`Fleet` holds a world's obstacles once (static discs and segments) and up to
``size`` robots, one per *lane*, each a dynamic disc that collides with the obstacles but
not with the other robots (they share a non-zero ``ShapeFilter`` group). One
:meth:`Fleet.act` advances every robot one fixed step: the commands are slewed
(bounded acceleration) and stripped of their components into whatever each robot touches
by one compiled kernel, handed to pymunk in one batch (``pymunk.batch``), the space takes
one step, and the new positions come back in one batch for the odometry. One
:meth:`Fleet.sense` casts every robot's sonar ring at once (``RayCaster.cast_many``).

A robot's numbers do not depend on the others: pymunk solves each contact against the
static body (infinite mass), so the impulses of one robot's contacts never reach another
robot, and the order in which one robot's own contacts are found and solved comes from the
static shapes' tree alone. ``SimBody`` is a fleet of one; ``tests/sim/test_sim_fleet.py``
checks that a robot's trajectory is bit-identical alone and among others.

The ring does not rotate: a Denning MRV-III is synchro-drive, its sonar turret keeps its
orientation while the wheels steer, so a velocity is applied holonomically and sensor 0
always points along +x. With ``robot.drive: differential`` the command is turned into
two wheel speeds by the Create 2's rule (``sins.sim.kinematics``, compiled into
:func:`_wheel_kernel`) and the body moves along a true heading kept per lane; the ring
still points sensor 0 along +x (the sensor model is not the drive's to change).

The odometry is the sum of the true moves unless the robot's configuration asks for
drift (``odometry_scale_sd``, ``odometry_heading_sd``: per-robot errors drawn when it is
placed), wheel slip (``wheel_slip``) or a differential drive; then :func:`_drift_kernel`
integrates what the wheels rolled along the heading the odometry believes.
"""

from __future__ import annotations

import math
import threading
import weakref
from collections.abc import Callable

import numba
import numpy as np
import pymunk
import pymunk.batch as pb
from numpy.typing import NDArray

from sins.config import RobotConfig
from sins.errors import InputError
from sins.sim.beam import Beam, noise_key
from sins.sim.kinematics import TURN_GAIN, rate_limited, wheel_targets, wrap
from sins.sim.sonar import RayCaster, ring_directions
from sins.sim.world import World

ROBOT_TYPE = 1
OBSTACLE_TYPE = 2
WALL_RADIUS = 0.02
"""Physical half-thickness of wall segments (m)."""

_CONTACT_FIELDS = pb.ArbiterFields.BODY_A_ID | pb.ArbiterFields.BODY_B_ID | pb.ArbiterFields.NORMAL
"""What the fleet reads of each contact (made once: combining the flags costs per step)."""
_VELOCITY, _POSITION = pb.BodyFields.VELOCITY, pb.BodyFields.POSITION
_NO_CONTACTS = np.zeros(0, dtype=np.intp)
"""The lanes of no contact, shared by every fleet (empty: nothing writes it; writable, as
a read-only array would compile the command kernel a second time)."""

ROBOT_GROUP = 1
"""The ``ShapeFilter`` group of every robot: shapes of one group never collide."""
_ROBOT_FILTER = pymunk.ShapeFilter(group=ROBOT_GROUP)
"""Robots do not collide with each other (a filter is an immutable tuple: one serves all)."""

MAX_FLEET = 4096
"""Most robots one fleet holds (a batch of learners in one world)."""

_CASTERS: dict[tuple[int, bytes, float], tuple[weakref.ref[World], RayCaster]] = {}
"""One ray caster per (world, ring, range), shared by every fleet in it: the caster's
per-cell candidates are built once per world rather than once per trial."""


def shared_caster(world: World, directions: NDArray[np.float64], max_range: float) -> RayCaster:
    """The :class:`RayCaster` of ``world`` (immutable: read-only arrays) for this ray fan and
    range, made on first use. Its answers do not depend on what it has cached."""
    key = (id(world), directions.tobytes(), float(max_range))
    entry = _CASTERS.get(key)
    if entry is not None and entry[0]() is world:
        return entry[1]
    for k in [k for k, (ref, _) in _CASTERS.items() if ref() is None]:
        del _CASTERS[k]  # worlds gone: their ids may be reused
    caster = RayCaster(
        world.width,
        world.height,
        np.ascontiguousarray(world.circles),
        np.ascontiguousarray(world.segments()[4:]),
        directions,
        max_range,
    )
    _CASTERS[key] = (weakref.ref(world), caster)
    return caster


MAX_IDLE_SPACES = 4
"""Most idle pymunk spaces kept per world (:func:`_take_space`)."""

_SPACES: dict[int, tuple[weakref.ref[World], list[pymunk.Space]]] = {}
_SPACES_LOCK = threading.Lock()


def _take_space(world: World) -> pymunk.Space:
    """A pymunk space holding ``world``'s obstacles and no robot: one a fleet gone left
    (:func:`_give_back`), or a new one. Each trial's robot is a fleet of its own, and the
    static shapes cost some 12 µs each to make: a warehouse map's 2,500 wall segments
    30 ms, what 40 simulated seconds of the robot cost. A space emptied of its robots
    steps a robot put in it as a new space does: pymunk solves each robot against the
    static body alone, and the static shapes' tree is left as it was built (the batched
    engine puts trial after trial in one space; ``tests/sim/test_sim_fleet_spaces.py``)."""
    key = id(world)
    with _SPACES_LOCK:
        entry = _SPACES.get(key)
        if entry is not None and entry[0]() is world and entry[1]:
            return entry[1].pop()
    space = pymunk.Space()
    space.iterations = 10
    # pymunk's defaults suit pixels at 60 Hz; in metres at 10 Hz they let the robot
    # sink a fifth of a metre into what it pushes against.
    space.collision_slop = 0.005
    space.collision_bias = pow(0.5, 60)
    # One static body holds every obstacle; pymunk's default bounding-box tree indexes
    # them (its spatial hash, `use_spatial_hash`, measured slower for an imported map's
    # hundreds of segments of mixed lengths, as pymunk's docs expect).
    static = space.static_body
    shapes: list[pymunk.Shape] = []
    for x, y, r in world.circles.tolist():
        shapes.append(pymunk.Circle(static, r, (x, y)))
    for x0, y0, x1, y1 in world.segments().tolist():
        shapes.append(pymunk.Segment(static, (x0, y0), (x1, y1), WALL_RADIUS))
    for s in shapes:
        s.collision_type = OBSTACLE_TYPE
        s.friction = 0.0
        s.elasticity = 0.0
    space.add(*shapes)
    return space


def _give_back(ref: weakref.ref[World], space: pymunk.Space) -> None:
    """Empty ``space`` of its robots and keep it for the next fleet in the world (the
    finalizer of the fleet that had it: the space holds nothing of the fleet)."""
    world = ref()
    if world is None:
        return
    for body in list(space.bodies):
        space.remove(body, *body.shapes)
    with _SPACES_LOCK:
        for k in [k for k, (r, _) in _SPACES.items() if r() is None]:
            del _SPACES[k]  # worlds gone: their ids may be reused
        entry = _SPACES.get(id(world))
        if entry is None or entry[0]() is not world:
            entry = _SPACES[id(world)] = (ref, [])
        if len(entry[1]) < MAX_IDLE_SPACES:
            entry[1].append(space)


def _contact_counter(
    contacts: NDArray[np.int64], lane_of_shape: dict[pymunk.Shape, int]
) -> Callable[[pymunk.Arbiter, pymunk.Space, object], None]:
    """The ``begin`` callback counting a robot's contacts: it holds the fleet's arrays, not
    the fleet, so that the fleet is freed (and its space given back) as soon as it is
    dropped."""

    def begin(arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        contacts[lane_of_shape[arbiter.shapes[0]]] += 1

    return begin


def check_start(world: World, radius: float) -> None:
    """Raise :class:`~sins.errors.InputError` unless a robot of ``radius`` fits at
    ``world.start`` (clear of every disc, wall segment and the arena wall)."""
    r = radius
    start = world.start
    circles = world.circles
    if len(circles):
        gap = np.hypot(*(circles[:, :2] - start).T) - circles[:, 2]
        if np.any(gap < r):
            raise InputError(
                f"{world.name}: the robot (radius {r} m) does not fit at the start "
                f"{start.tolist()}: an obstacle is {float(gap.min()):.2f} m away"
            )
    segments = world.segments()[4:]
    if len(segments):
        p, e = segments[:, :2], segments[:, 2:] - segments[:, :2]
        t = np.clip(((start - p) * e).sum(1) / np.maximum((e * e).sum(1), 1e-12), 0.0, 1.0)
        gap = np.hypot(*(p + t[:, None] * e - start).T) - WALL_RADIUS
        if np.any(gap < r):
            raise InputError(
                f"{world.name}: the robot (radius {r} m) does not fit at the start "
                f"{start.tolist()}: a wall is {float(gap.min()):.2f} m away"
            )
    if min(start[0], start[1], world.width - start[0], world.height - start[1]) < r:
        raise InputError(f"{world.name}: the start is closer than {r} m to the arena wall")


# Compiled without fastmath or threads: IEEE arithmetic in a fixed order, the same
# numbers on any CPU, for any number of robots, in any worker process.
@numba.njit(cache=True, inline="always")
def _strip_kernel(
    live: NDArray[np.bool_],
    contact_lane: NDArray[np.intp],
    contact_normal: NDArray[np.float64],
    out: NDArray[np.float64],
    order: NDArray[np.intp],
    rows: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Take from each live robot's velocity in ``out`` its components into each contact
    normal of the robot (outwards from it), in the contacts' order: an obstacle stops the
    wheels' motion into it and the robot slides along it. ``rows`` gets ``out`` in
    pymunk's body order ``order`` (lane, or -1 for the static body: 0)."""
    for a in range(contact_lane.shape[0]):
        i = contact_lane[a]
        if i < 0 or not live[i]:
            continue
        nx, ny = contact_normal[a, 0], contact_normal[a, 1]
        into = out[i, 0] * nx + out[i, 1] * ny
        if into > 0.0:
            out[i, 0] -= into * nx
            out[i, 1] -= into * ny
    for r in range(order.shape[0]):
        i = order[r]
        rows[r, 0] = out[i, 0] if i >= 0 else 0.0
        rows[r, 1] = out[i, 1] if i >= 0 else 0.0


@numba.njit(cache=True)
def _command_kernel(
    command: NDArray[np.float64],
    velocity: NDArray[np.float64],
    live: NDArray[np.bool_],
    max_dv: float,
    contact_lane: NDArray[np.intp],
    contact_normal: NDArray[np.float64],
    out: NDArray[np.float64],
    order: NDArray[np.intp],
    rows: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """The holonomic drive: slew each live robot's velocity towards its command by at most
    ``max_dv`` (m/s), keep it in ``velocity``, and write it to ``out`` and ``rows`` less
    its components into the robot's contacts (:func:`_strip_kernel`)."""
    for i in range(command.shape[0]):
        if not live[i]:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        vx, vy = velocity[i, 0], velocity[i, 1]
        dvx, dvy = command[i, 0] - vx, command[i, 1] - vy
        norm = math.sqrt(dvx * dvx + dvy * dvy)
        if norm > max_dv:
            dvx, dvy = dvx * max_dv / norm, dvy * max_dv / norm
        vx, vy = vx + dvx, vy + dvy
        velocity[i, 0], velocity[i, 1] = vx, vy
        out[i, 0], out[i, 1] = vx, vy
    _strip_kernel(live, contact_lane, contact_normal, out, order, rows)


@numba.njit(cache=True)
def _wheel_kernel(
    command: NDArray[np.float64],
    believed: NDArray[np.float64],
    live: NDArray[np.bool_],
    drive: NDArray[np.float64],
    wheels: NDArray[np.float64],
    heading: NDArray[np.float64],
    velocity: NDArray[np.float64],
    contact_lane: NDArray[np.intp],
    contact_normal: NDArray[np.float64],
    out: NDArray[np.float64],
    order: NDArray[np.intp],
    rows: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """The differential drive: each live robot's command (m/s, odometry frame) becomes
    wheel targets from its believed heading ``believed[i, 2]`` by the real robot's rule
    (:func:`sins.sim.kinematics.wheel_targets`), its ``wheels`` ``(left, right)`` m/s
    move towards them by at most ``max_step`` each (:func:`rate_limited`), and its body
    moves for ``dt`` along its true ``heading`` (rad, updated): ``velocity`` gets the
    wheels' mean speed along the heading at mid-step (the chord of the step's arc), and
    ``out`` and ``rows`` that less its components into the contacts (:func:`_strip_kernel`).
    ``drive``: ``(wheel_speed, wheelbase, turn_gain, max_step, dt)``."""
    max_speed, wheelbase, turn_gain, max_step, dt = drive[0], drive[1], drive[2], drive[3], drive[4]
    for i in range(command.shape[0]):
        if not live[i]:
            out[i, 0] = 0.0
            out[i, 1] = 0.0
            continue
        left, right = wheel_targets(
            command[i, 0], command[i, 1], believed[i, 2], max_speed, wheelbase, turn_gain
        )
        left = rate_limited(wheels[i, 0], left, max_step)
        right = rate_limited(wheels[i, 1], right, max_step)
        wheels[i, 0], wheels[i, 1] = left, right
        forward = 0.5 * (left + right)
        turn = (right - left) / wheelbase * dt
        mid = heading[i] + 0.5 * turn
        heading[i] = wrap(heading[i] + turn)
        vx, vy = forward * math.cos(mid), forward * math.sin(mid)
        velocity[i, 0], velocity[i, 1] = vx, vy
        out[i, 0], out[i, 1] = vx, vy
    _strip_kernel(live, contact_lane, contact_normal, out, order, rows)


@numba.njit(cache=True)
def _turn_kernel(
    command: NDArray[np.float64], error: NDArray[np.float64], out: NDArray[np.float64]
) -> None:  # pragma: no cover - compiled
    """``out[i]``: command ``i`` (odometry frame) in the world frame, turned by ``-error[i]``
    (rad, the odometry's heading error): a holonomic robot steers relative to the
    heading it believes it has."""
    for i in range(command.shape[0]):
        c, s = math.cos(error[i]), math.sin(error[i])
        out[i, 0] = c * command[i, 0] + s * command[i, 1]
        out[i, 1] = c * command[i, 1] - s * command[i, 0]


@numba.njit(cache=True)
def _moved_kernel(
    rows: NDArray[np.float64],
    order: NDArray[np.intp],
    position: NDArray[np.float64],
    live: NDArray[np.bool_],
    path_length: NDArray[np.float64],
    steps: NDArray[np.int64],
    moved: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """For each live robot, from its new position in ``rows`` (pymunk's body order
    ``order``): its displacement into ``moved`` (dx, dy, length), the length added to
    ``path_length``, ``position`` set to the new one, one more step."""
    for i in range(moved.shape[0]):
        moved[i, 0] = moved[i, 1] = moved[i, 2] = 0.0
    for r in range(order.shape[0]):
        i = order[r]
        if i < 0 or not live[i]:
            continue
        mx, my = rows[r, 0] - position[i, 0], rows[r, 1] - position[i, 1]
        dist = math.sqrt(mx * mx + my * my)
        position[i, 0], position[i, 1] = rows[r, 0], rows[r, 1]
        path_length[i] += dist
        steps[i] += 1
        moved[i, 0], moved[i, 1], moved[i, 2] = mx, my, dist


@numba.njit(cache=True, inline="always")
def _lane_of(
    body: int, body_ids: NDArray[np.uintp], body_lanes: NDArray[np.intp]
) -> int:  # pragma: no cover - compiled
    """The lane of pymunk body ``body`` (``-1``: not a robot: the static body)."""
    k = np.searchsorted(body_ids, body)
    if k < body_ids.shape[0] and body_ids[k] == body:
        return int(body_lanes[k])
    return -1


@numba.njit(cache=True)
def _order_kernel(
    ids: NDArray[np.uintp], known: NDArray[np.uintp], lanes: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.uintp], NDArray[np.intp]]:  # pragma: no cover
    """From pymunk's bodies ``ids`` in its order and the robots' ``known`` ids with their
    ``lanes``: each body's lane in that order (-1: not a robot, the static body), and the
    robots' ids ascending with their lanes (what :func:`_lane_of` searches)."""
    by_id = np.argsort(known, kind="mergesort")  # stable, as np.argsort(kind="stable")
    body_ids = known[by_id]
    body_lanes = lanes[by_id]
    order = np.full(ids.shape[0], -1, dtype=np.intp)
    for r in range(ids.shape[0]):
        order[r] = _lane_of(ids[r], body_ids, body_lanes)
    return order, body_ids, body_lanes


@numba.njit(cache=True)
def _contacts_kernel(
    ids: NDArray[np.uintp],
    normals: NDArray[np.float64],
    body_ids: NDArray[np.uintp],
    body_lanes: NDArray[np.intp],
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:  # pragma: no cover - compiled
    """The contacts pymunk lists (``ids`` ``(C, 2)``: the two bodies of each, ``normals``
    from the first to the second) as each robot's: its lane and the normal pointing
    away from it (flipped where the robot is the second body), sorted by lane, then
    normal x, then normal y, ties in pymunk's order (``np.lexsort``'s stable order).
    pymunk lists a robot's contacts in an order that depends on the other robots in the
    space; sorted so, they are the same alone or among many."""
    c = ids.shape[0]
    lanes = np.empty(c, dtype=np.intp)
    flipped = np.empty((c, 2))
    for a in range(c):
        lane, sign = _lane_of(ids[a, 0], body_ids, body_lanes), 1.0
        if lane < 0:
            lane = _lane_of(ids[a, 1], body_ids, body_lanes)
            if lane >= 0:
                sign = -1.0
        lanes[a] = lane
        flipped[a, 0] = normals[a, 0] * sign
        flipped[a, 1] = normals[a, 1] * sign
    order = np.arange(c)
    for i in range(1, c):  # insertion sort: stable, and a step has few contacts
        cur = order[i]
        j = i
        while j > 0:
            prev = order[j - 1]
            if lanes[cur] != lanes[prev]:
                before = lanes[cur] < lanes[prev]
            elif flipped[cur, 0] != flipped[prev, 0]:
                before = flipped[cur, 0] < flipped[prev, 0]
            else:
                before = flipped[cur, 1] < flipped[prev, 1]
            if not before:
                break
            order[j] = prev
            j -= 1
        order[j] = cur
    out_lanes = np.empty(c, dtype=np.intp)
    out_normals = np.empty((c, 2))
    for k in range(c):
        out_lanes[k] = lanes[order[k]]
        out_normals[k, 0] = flipped[order[k], 0]
        out_normals[k, 1] = flipped[order[k], 1]
    return out_lanes, out_normals


@numba.njit(cache=True)
def _odometry_kernel(
    moved: NDArray[np.float64], odometry: NDArray[np.float64]
) -> None:  # pragma: no cover - compiled
    for i in range(moved.shape[0]):
        odometry[i, 0] += moved[i, 0]
        odometry[i, 1] += moved[i, 1]


@numba.njit(cache=True)
def _moved_odometry_kernel(
    rows: NDArray[np.float64],
    order: NDArray[np.intp],
    position: NDArray[np.float64],
    live: NDArray[np.bool_],
    path_length: NDArray[np.float64],
    steps: NDArray[np.int64],
    moved: NDArray[np.float64],
    odometry: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """:func:`_moved_kernel`, then :func:`_odometry_kernel`: one call for odometry that
    neither drifts nor has noise."""
    _moved_kernel(rows, order, position, live, path_length, steps, moved)
    _odometry_kernel(moved, odometry)


@numba.njit(cache=True)
def _drift_kernel(
    moved: NDArray[np.float64],
    velocity: NDArray[np.float64],
    out: NDArray[np.float64],
    live: NDArray[np.bool_],
    slip: float,
    scale: NDArray[np.float64],
    bias: NDArray[np.float64],
    heading: NDArray[np.float64],
    error: NDArray[np.float64],
    odometry: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Encoder odometry that drifts, for each live robot ``i``.

    The wheels roll the true displacement ``moved[i, :2]`` (m, world frame) and
    ``slip`` (s: the slip fraction times the step) times ``velocity[i] - out[i]`` (m/s:
    the commanded motion its contacts took away this step, wheels spinning against
    them). The odometry adds ``(1 + scale[i])`` times that roll, turned by its heading
    error ``error[i]`` at mid-step, and the error grows by ``bias[i]`` (rad/m) times the
    length rolled; its heading ``odometry[i, 2]`` is the true ``heading[i]`` plus the
    error, in ``(-π, π]``. With every array 0 it adds ``moved`` (and sets the heading).
    """
    for i in range(moved.shape[0]):
        if not live[i]:
            continue
        wx = moved[i, 0] + slip * (velocity[i, 0] - out[i, 0])
        wy = moved[i, 1] + slip * (velocity[i, 1] - out[i, 1])
        rolled = math.sqrt(wx * wx + wy * wy)
        turn = bias[i] * rolled
        mid = error[i] + 0.5 * turn
        c, s = math.cos(mid), math.sin(mid)
        k = 1.0 + scale[i]
        odometry[i, 0] += k * (c * wx - s * wy)
        odometry[i, 1] += k * (s * wx + c * wy)
        error[i] += turn
        odometry[i, 2] = wrap(heading[i] + error[i])


@numba.njit(cache=True)
def _clearance_kernel(
    ranges: NDArray[np.float64], radius: float, max_range: float, live: NDArray[np.bool_]
) -> None:  # pragma: no cover - compiled
    """In place: hit distance less the robot's radius, within [0, max_range]; rows of
    empty lanes read max_range."""
    for i in range(ranges.shape[0]):
        for s in range(ranges.shape[1]):
            r = ranges[i, s] - radius if live[i] else max_range
            ranges[i, s] = min(max(r, 0.0), max_range)


@numba.njit(cache=True)
def _ping_plan(
    live: NDArray[np.bool_],
    steps: NDArray[np.int64],
    start: int,
    stop: int,
    plan: NDArray[np.intp],
    counts: NDArray[np.intp],
) -> None:  # pragma: no cover - compiled
    """The live lanes of ``start … stop - 1`` that ping each group of a ring swept in
    ``plan.shape[0]`` steps into the rows of ``plan``, their numbers into ``counts``: a
    lane at step ``k`` pings group ``k`` mod the sweep, and every group at step 0 (a robot
    placed has its whole ring read)."""
    sweep = plan.shape[0]
    counts[:] = 0
    for lane in range(start, stop):
        if not live[lane]:
            continue
        for g in range(sweep):
            if steps[lane] == 0 or steps[lane] % sweep == g:
                plan[g, counts[g]] = lane
                counts[g] += 1


class Fleet:
    """Up to ``size`` simulated Denning-class robots in ``world`` (one pymunk space).

    A lane holds a robot after :meth:`place` (a fresh robot at ``world.start``, its own
    random stream for sonar and odometry noise) until :meth:`clear`. Per-lane state is in
    arrays indexed by lane: true :attr:`position` ``(size, 2)``, :attr:`odometry`
    ``(size, 3)`` (x, y, heading), :attr:`steps`, :attr:`contacts` (bump events since
    placed) and :attr:`path_length` (true metres travelled); of the drive, the true
    :attr:`heading` (rad; 0 on a holonomic drive, whose turret never turns) and the
    differential drive's :attr:`wheels` ``(size, 2)`` (left, right m/s); of the odometry's
    drift, each robot's :attr:`scale` error and heading :attr:`bias` (rad/m), drawn when it
    is placed, and its heading :attr:`error` so far (rad: believed less true heading).
    """

    def __init__(self, world: World, config: RobotConfig, size: int = 1) -> None:
        if not 1 <= size <= MAX_FLEET:
            raise ValueError(f"a fleet holds 1..{MAX_FLEET} robots, not {size}")
        check_start(world, config.radius)
        self.world = world
        self.config = config
        self.size = size
        self.bearings, directions = ring_directions(config.sonar.count)
        self.bearings.setflags(write=False)
        reach = config.sonar.max_range + config.radius
        self.caster = shared_caster(world, directions, reach)
        self.beam = None if config.sonar.ideal else Beam(config)
        """The sonar model (:mod:`sins.sim.beam`), ``None`` for the ideal ring: one exact
        ray per sensor."""
        if self.beam is not None:
            groups = self.beam.groups
            self._group_casters = [shared_caster(world, g.directions, reach) for g in groups]
            self._hits = [np.zeros((size, g.directions.shape[0])) for g in groups]
            self._incidence = [np.zeros((size, g.directions.shape[0])) for g in groups]
            self._where = np.zeros((size, 2))
            self._plan = np.zeros((len(groups), size), dtype=np.intp)
            self._plan_counts = np.zeros(len(groups), dtype=np.intp)
            self._readings = np.full((size, config.sonar.count), config.sonar.max_range)
            self._keys = np.zeros(size, dtype=np.int64)

        self.space = _take_space(world)
        weakref.finalize(self, _give_back, weakref.ref(world), self.space).atexit = False

        self.position = np.zeros((size, 2))
        self._lanes_in_order = np.arange(size, dtype=np.intp)
        self._todo = np.arange(size, dtype=np.intp)
        self._cells = np.zeros((size, 2), dtype=np.intp)
        """:meth:`ranges`' scratch for the caster (``RayCaster.cast_into``)."""
        self.odometry = np.zeros((size, 3))
        self.velocity = np.zeros((size, 2))
        """The slewed velocity of each robot (m/s), before contacts strip it."""
        self.heading = np.zeros(size)
        self.wheels = np.zeros((size, 2))
        self.scale = np.zeros(size)
        self.bias = np.zeros(size)
        self.error = np.zeros(size)
        self._differential = config.drive == "differential"
        step = config.max_accel * config.dt
        self._drive = np.array([config.wheel_speed, config.wheelbase, TURN_GAIN, step, config.dt])
        """The differential drive's ``(wheel_speed, wheelbase, turn_gain, max_step, dt)``."""
        self._turns = config.odometry_heading_sd > 0.0 and not self._differential
        """Whether holonomic commands are turned into the world frame (:func:`_turn_kernel`)."""
        errors = (config.odometry_scale_sd, config.odometry_heading_sd, config.wheel_slip)
        self._drifts = self._differential or any(e > 0.0 for e in errors)
        """Whether the odometry is :func:`_drift_kernel`'s (else the plain sum of moves)."""
        self._world_command = np.zeros((size, 2))
        self.steps = np.zeros(size, dtype=np.int64)
        self.contacts = np.zeros(size, dtype=np.int64)
        self.path_length = np.zeros(size)
        self.live = np.zeros(size, dtype=np.bool_)
        self._bodies: list[pymunk.Body | None] = [None] * size
        self._shapes: list[pymunk.Circle | None] = [None] * size
        """Each lane's robot's body and shape (``None``: no robot)."""
        self._rngs: list[np.random.Generator | None] = [None] * size
        self._lane_of_shape: dict[pymunk.Shape, int] = {}
        self.space.on_collision(
            ROBOT_TYPE, OBSTACLE_TYPE, begin=_contact_counter(self.contacts, self._lane_of_shape)
        )
        self._lane_of_body: dict[int, int] = {}
        self._order = np.zeros(0, dtype=np.intp)
        self._body_ids = np.zeros(0, dtype=np.uintp)
        self._body_lanes = np.zeros(0, dtype=np.intp)
        """The robots' pymunk body ids, ascending, and each one's lane (:meth:`_reorder`)."""
        """Lanes in pymunk's native body order (what the batch calls read and write)."""
        self._out = np.zeros((size, 2))
        self._moved = np.zeros((size, 3))
        self._contact_lane = np.zeros(0, dtype=np.intp)
        self._contact_normal = np.zeros((0, 2))
        self._buffer = pb.Buffer()
        self._setter = pb.Buffer()
        self._rows = np.zeros((0, 2))
        self._any = False

    # ---------------------------------------------------------------- lanes

    def place(
        self, lane: int, rng: np.random.Generator, drift: np.random.Generator | None = None
    ) -> None:
        """Put a fresh robot at rest at ``world.start`` in ``lane`` (replacing any robot
        there); ``rng`` is its sonar and odometry noise stream (unused without noise),
        ``drift`` the stream its odometry's systematic errors are drawn from (``rng`` when
        ``None``): one robot driven trial after trial is placed with a stream that gives
        the same errors every time (:func:`sins.agent.trials.robot_rng`)."""
        start = self.world.start
        body, shape = self._bodies[lane], self._shapes[lane]
        if body is None:
            body = pymunk.Body(1.0, float("inf"))
            shape = pymunk.Circle(body, self.config.radius)
            shape.collision_type = ROBOT_TYPE
            shape.friction = 0.0
            shape.elasticity = 0.0
            shape.filter = _ROBOT_FILTER
            self._bodies[lane], self._shapes[lane] = body, shape
            self._lane_of_shape[shape] = lane
            self._lane_of_body[body.id] = lane
        else:
            # The lane's robot again, as a new one: out of the space (its contacts go with
            # it) and back in (appended to the bodies, a new shape id), at rest, and with
            # the bias velocity pymunk's contact solver left in it cleared (an update of
            # its position over no time: what a new body starts with).
            assert shape is not None
            self._take_out(lane)
            body.velocity = (0.0, 0.0)
            body.angular_velocity = 0.0
            body.force = (0.0, 0.0)
            body.torque = 0.0
            body.angle = 0.0
            pymunk.Body.update_position(body, 0.0)
        body.position = (float(start[0]), float(start[1]))
        self.space.add(body, shape)
        self._rngs[lane] = rng
        if self.beam is not None:
            self._keys[lane] = noise_key(rng)
        cfg = self.config
        # Drawn only when asked for: without drift the stream is the sonar's and the
        # odometry noise's alone, as it always was.
        scale_sd, heading_sd = cfg.odometry_scale_sd, cfg.odometry_heading_sd
        errors = rng if drift is None else drift
        self.scale[lane] = float(errors.normal(0.0, scale_sd)) if scale_sd > 0.0 else 0.0
        self.bias[lane] = float(errors.normal(0.0, heading_sd)) if heading_sd > 0.0 else 0.0
        self.error[lane] = 0.0
        self.heading[lane] = 0.0
        self.wheels[lane] = 0.0
        self.position[lane] = start
        self.odometry[lane] = (start[0], start[1], 0.0)
        self.velocity[lane] = 0.0
        self.steps[lane] = 0
        self.contacts[lane] = 0
        self.path_length[lane] = 0.0
        self.live[lane] = True
        self._reorder()

    def clear(self, lane: int) -> None:
        """Take the robot out of ``lane`` (if any)."""
        if self._remove(lane):
            self._reorder()

    def _remove(self, lane: int) -> bool:
        """:meth:`clear` but for the lanes' order in the space; whether there was a robot."""
        body, shape = self._bodies[lane], self._shapes[lane]
        if body is None:
            return False
        assert shape is not None  # placed together
        self._take_out(lane)
        self._lane_of_shape.pop(shape, None)
        self._lane_of_body.pop(body.id, None)
        self._bodies[lane] = self._shapes[lane] = None
        return True

    def _take_out(self, lane: int) -> None:
        """Take ``lane``'s robot (there is one) out of the space; the lane is empty."""
        body, shape = self._bodies[lane], self._shapes[lane]
        assert body is not None and shape is not None
        self.space.remove(body, shape)
        self._rngs[lane] = None
        self.live[lane] = False
        if self.beam is not None:
            self._readings[lane] = self.config.sonar.max_range  # an empty lane reads its range
        self._contact_lane = np.where(self._contact_lane == lane, -1, self._contact_lane)

    def stop(self, lane: int) -> None:
        """Zero ``lane``'s velocity (end of trial, or an emergency)."""
        self.velocity[lane] = 0.0
        self.wheels[lane] = 0.0
        body = self._bodies[lane]
        if body is not None:
            body.velocity = (0.0, 0.0)

    def _reorder(self) -> None:
        """Read pymunk's body order after robots were added or taken out."""
        buf = self._buffer
        buf.clear()
        pb.get_space_bodies(self.space, pb.BodyFields.BODY_ID, buf)
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        known = self._lane_of_body
        # The batch calls visit every body, the static one included (lane -1).
        self._order, self._body_ids, self._body_lanes = _order_kernel(
            ids,
            np.fromiter(known.keys(), dtype=np.uintp, count=len(known)),
            np.fromiter(known.values(), dtype=np.intp, count=len(known)),
        )
        if self._rows.shape[0] != self._order.size:
            self._rows = np.zeros((self._order.size, 2))
            self._setter.set_float_buf(self._rows.reshape(-1))  # pymunk reads the array itself
        self._any = bool(self.live.any())

    # ---------------------------------------------------------------- sense, act

    def ranges(self, out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """``(size, S)`` sonar clearances from each robot's surface, capped at the
        sonar's range, noise added per robot (rows of empty lanes: the range); written
        into ``out`` (a C-contiguous float64 ``(size, S)`` array) when given."""
        if self.beam is None:
            if out is None:
                out = np.empty((self.size, self.config.sonar.count))
            elif not (
                out.shape == (self.size, self.config.sonar.count)
                and out.dtype == np.float64
                and out.flags.c_contiguous
                and out.flags.writeable
            ):
                raise ValueError("out must be a writable C-contiguous float64 (size, S) array")
            todo = self._todo
            todo[:] = self._lanes_in_order
            self.caster.cast_into(self.position, out, todo, self._cells)
            _clearance_kernel(out, self.config.radius, self.config.sonar.max_range, self.live)
            return out
        if out is None:
            out = np.empty((self.size, self.config.sonar.count))
        return self._beam_readings(slice(0, self.size), out)

    def ranges_of(self, lane: int) -> NDArray[np.float64]:
        """``(S,)``: :meth:`ranges` of one robot (the same numbers, the same noise draws)."""
        if self.beam is None:
            hits = self.caster.cast_many(self.position[lane : lane + 1])
            return self._clearances(hits, lane)[0]
        out = np.empty((1, self.config.sonar.count))
        return self._beam_readings(slice(lane, lane + 1), out)[0]

    def _clearances(self, hits: NDArray[np.float64], first: int) -> NDArray[np.float64]:
        """The ideal ring's hit distances ``hits`` of lanes ``first, first + 1, …`` as
        clearances, in place."""
        live = self.live[first : first + hits.shape[0]]
        _clearance_kernel(hits, self.config.radius, self.config.sonar.max_range, live)
        return hits

    def _beam_readings(self, lanes: slice, out: NDArray[np.float64]) -> NDArray[np.float64]:
        """The sonar model's readings of ``lanes`` into ``out``: each group of the ring
        pinged by the live lanes whose turn it is (:func:`_ping_plan`), the other sensors
        as they last read."""
        beam = self.beam
        assert beam is not None
        plan, counts = self._plan, self._plan_counts
        _ping_plan(self.live, self.steps, lanes.start, lanes.stop, plan, counts)
        for g, caster in enumerate(self._group_casters):
            n = int(counts[g])
            if n == 0:
                continue
            now = plan[g, :n]
            if n == lanes.stop - lanes.start:  # every lane: their rows as they are
                where = self.position[lanes]
            else:
                where = np.take(self.position, now, axis=0, out=self._where[:n])
            hits, incidence = self._hits[g][:n], self._incidence[g][:n]
            caster.cast_many(where, hits, incidence)
            beam.read(g, hits, incidence, now, self._keys, self.steps, self._readings)
        out[...] = self._readings[lanes]
        return out

    def act(self, command: NDArray[np.float64]) -> None:
        """Command every live robot's velocity (m/s, odometry frame): columns 0 and 1 of
        ``command`` ``(size, ≥2)``; advance the whole fleet one step."""
        cfg = self.config
        rows = self._rows
        if not (command.dtype == np.float64 and command.flags.c_contiguous):
            command = np.ascontiguousarray(command, dtype=np.float64)
        if self._differential:
            _wheel_kernel(
                command,
                self.odometry,
                self.live,
                self._drive,
                self.wheels,
                self.heading,
                self.velocity,
                self._contact_lane,
                self._contact_normal,
                self._out,
                self._order,
                rows,
            )
        else:
            if self._turns:
                _turn_kernel(command, self.error, self._world_command)
                command = self._world_command
            _command_kernel(
                command,
                self.velocity,
                self.live,
                cfg.max_accel * cfg.dt,
                self._contact_lane,
                self._contact_normal,
                self._out,
                self._order,
                rows,
            )
        if self._any:
            pb.set_space_bodies(self.space, _VELOCITY, self._setter)
        self.space.step(cfg.dt)
        self._read_back()

    def _read_back(self) -> None:
        """New positions into the odometry; the contacts the next command must respect."""
        buf, order, moved = self._buffer, self._order, self._moved
        if not self._any:
            return
        buf.clear()
        pb.get_space_bodies(self.space, _POSITION, buf)
        got = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, 2)
        noise = self.config.odometry_noise
        if noise == 0.0 and not self._drifts:
            _moved_odometry_kernel(
                got, order, self.position, self.live, self.path_length, self.steps, moved,
                self.odometry,
            )
            self._read_contacts()
            return
        _moved_kernel(got, order, self.position, self.live, self.path_length, self.steps, moved)
        if noise > 0.0:
            for lane in np.flatnonzero(self.live & (moved[:, 2] > 0.0)):
                rng = self._rngs[lane]
                assert rng is not None
                moved[lane, :2] *= 1.0 + float(rng.normal(0.0, noise))
        if self._drifts:
            _drift_kernel(
                moved,
                self.velocity,
                self._out,
                self.live,
                self.config.wheel_slip * self.config.dt,
                self.scale,
                self.bias,
                self.heading,
                self.error,
                self.odometry,
            )
        else:
            _odometry_kernel(moved, self.odometry)
        self._read_contacts()

    def _read_contacts(self) -> None:
        """The contacts pymunk holds now, as each robot's (:func:`_contacts_kernel`)."""
        buf = self._buffer
        buf.clear()
        pb.get_space_arbiters(self.space, _CONTACT_FIELDS, buf)
        normals = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, 2)
        if normals.shape[0] == 0:
            self._contact_lane = _NO_CONTACTS
            return
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp).reshape(-1, 2)
        self._contact_lane, self._contact_normal = _contacts_kernel(
            ids, normals, self._body_ids, self._body_lanes
        )
