"""Configuration: parsed once at the boundary into frozen, typed objects.

Every model rejects unknown keys at every depth; :func:`load_config` turns pydantic's
errors into one line naming the file, the key path and a "did you mean" suggestion.
Every constant of the paper is here with the paper's value as default.
"""

from __future__ import annotations

import difflib
import json
import math
import numbers
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar

import annotated_types
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from sins.agent.params import DEFAULT_RANGES, PARAM_NAMES, SchemaParams, ranges_array
from sins.errors import InputError
from sins.fileio import read_regular_file

CONFIG_VERSION = 3
"""The configuration format. Version 2 turned the avoid-past schema and the stuck outcome
on by default; version 3 keeps the dead ends from trial to trial
(``navigator.avoid_past.keep: dead-ends``). An older document that does not mention a
key it predates gets that key's old default, as it ran when it was written
(:data:`CHANGED_DEFAULTS`)."""

def _whole(value: Any) -> int | None:
    """``value`` as the whole number the ``version`` field reads it as (``1``, ``1.0``,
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


CHANGED_DEFAULTS: dict[int, dict[tuple[str, ...], Any]] = {
    2: {
        ("navigator", "avoid_past", "gain"): 0.0,
        ("cbr", "stuck_window"): 0,
    },
    3: {
        ("navigator", "avoid_past", "keep"): "trial",
    },
}
"""For each version, the defaults it changed, by key path, with the value they had
before it: a document of version ``v`` gets those of every version above ``v``."""

M = TypeVar("M", bound=BaseModel)

# Limits (docs/reliability.md, *Limits*). Each is stated once, here or beside the data it
# bounds (worlds: sins.sim.world; libraries: sins.cbr.library; sweeps: sins.sweep.grid).
MAX_SEED = 2**63 - 1
"""Largest root seed (seeds are written to CSV files as 64-bit integers)."""
MAX_TRIALS = 100_000
"""Most trials in one ``sins run`` / ``sins robot`` invocation, or per sweep learner."""
MAX_TIME_LIMIT = 86_400.0
"""Longest trial, simulated (or robot) seconds: one day."""
MAX_GOAL_TOLERANCE = 5.0
"""Largest goal tolerance, metres (it must also be below the start–goal distance)."""
MAX_ROBOT_RADIUS = 2.0
ROBOT_RADIUS = 0.34
"""The robot's radius, m (a Denning MRV-III: 0.68 m across); ``robot.radius``'s default."""
"""Largest robot radius, metres."""
MAX_LIBRARY_MEMORY = 256 * 2**20
"""Bytes a case library may take in memory at capacity (``max_cases`` × case size and
reward tables): a configuration needing more is refused."""
MAX_GAIN = 100.0
"""Largest schema gain (obstacle, goal, noise) and bound of every parameter range."""
MAX_PERSISTENCE = 10_000.0
"""Largest noise persistence, steps."""
MAX_YAML_BYTES = 4 * 2**20
"""Largest YAML file read (configs, worlds, grids, calibrations)."""
MAX_YAML_DEPTH = 64
"""Deepest nesting of YAML mappings and lists read."""
MAX_YAML_NODES = 2**21
"""Most values (scalars, lists, mappings) a YAML document may hold, aliases expanded."""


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

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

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


class SonarConfig(Frozen):
    """The range-sensor ring (Denning: 24 Polaroid transducers, every 15°)."""

    count: int = Field(24, ge=4, le=360)
    max_range: float = Field(8.0, gt=0.0, le=100.0)
    noise_sd: float = Field(0.0, ge=0.0, le=10.0)
    """Gaussian range noise, metres (0 = ideal)."""


class RobotConfig(Frozen):
    """A Denning MRV-III class robot: 0.68 m diameter, holonomic (synchro drive).

    ``v_max`` is the navigator's speed limit; ``dt`` the fixed control / physics step.
    """

    radius: float = Field(ROBOT_RADIUS, gt=0.0, le=MAX_ROBOT_RADIUS)
    v_max: float = Field(0.5, gt=0.0, le=10.0)
    dt: float = Field(0.1, gt=0.0, le=1.0)
    max_accel: float = Field(2.0, gt=0.0, le=100.0)
    """m/s²: the velocity command is slewed at this rate (wheels are not ideal)."""
    odometry_noise: float = Field(0.0, ge=0.0, le=1.0)
    """Relative sd of shaft-encoder distance error per step (0 = perfect odometry)."""
    sonar: SonarConfig = SonarConfig()


MAX_PAST_CELLS = 180**2
"""Most cells of one robot's avoid-past memory (``(extent / cell)²``, e.g. a 90 m square of
0.5 m cells): at 4 bytes a cell and 4 a row (``sins.agent.avoid_past.PastMemory.nbytes``), a batch
of the most robots a fleet takes (4096) fits in ``sins.agent.avoid_past.MAX_PAST_BYTES``."""


class AvoidPastConfig(Frozen):
    """AVOID-PAST, a fourth motor schema that is not in the paper (Balch & Arkin 1993,
    *Avoiding the past: a simple but effective strategy for reactive navigation*;
    docs/design.md, "Traps"): a spatial memory of where the robot has been this trial
    (and of the dead ends of its earlier trials, ``keep``), pushing it away from the
    places it has spent most time in. ``gain: 0`` is the
    paper's navigator, with no memory at all (``--config paper``); the defaults were
    chosen on the development trap and clutter worlds (benchmarks/traps-variants.md)."""

    gain: float = Field(2.0, ge=0.0, le=MAX_GAIN)
    """G_p: the schema's largest magnitude (units of v_max)."""
    cell: float = Field(0.5, ge=0.05, le=10.0)
    """Side of a memory cell (m)."""
    radius: float = Field(4.0, gt=0.0, le=50.0)
    """Cells farther than this from the robot do not push (m); nearer ones push with
    weight ``1 - d / radius``."""
    saturation: float = Field(6.0, gt=0.0, le=1e5)
    """Length (s) of the weighted sum of the nearby cells' push vectors (time × weight
    along the unit vector from each cell to the robot; pushes from all sides cancel) at
    which the push reaches ``gain``."""
    goal_fade: float = Field(2.0, ge=0.0, le=1000.0)
    """Nearer the goal than this (m) the push fades, in proportion to the distance: the
    place the robot must reach is never one to avoid (without it, a robot that circles a
    goal tucked behind obstacles fills its memory there and is pushed away). 0: no fading."""
    extent: float = Field(64.0, gt=0.0, le=1000.0)
    """Side of the square remembered, centred on the start (m); time spent outside it is
    not remembered."""
    keep: Literal["trial", "dead-ends"] = "dead-ends"
    """What the memory keeps from one trial of a learner to its next (in the same world,
    from the same start). ``trial``: nothing, every trial begins with an empty memory.
    ``dead-ends`` (the default since configuration version 3): at the end of each trial
    the trial's route — its path with every loop cut out — is forgotten and the rest is
    kept: the time spent in dead ends and in loops, which pushes the next trial away from
    them before it enters
    (:class:`~sins.agent.avoid_past.DeadEnds`; benchmarks/traps-variants.md, "Dead ends kept
    across trials"). A learner keeps them (a SINS library saves them with its cases);
    fixed gains learn nothing, not even these. The Gym environments' episodes are
    independent: each begins with an empty memory, whatever this says."""

    @model_validator(mode="after")
    def _bounded(self) -> AvoidPastConfig:
        side = self.side
        if side * side > MAX_PAST_CELLS:
            raise ValueError(
                f"extent / cell gives {side}×{side} memory cells; at most "
                f"{MAX_PAST_CELLS} (a larger cell or a smaller extent)"
            )
        if self.radius < self.cell:
            raise ValueError("radius must be at least one cell")
        return self

    @property
    def side(self) -> int:
        """Cells along each side of the memory."""
        return math.ceil(self.extent / self.cell)


class NavigatorConfig(Frozen):
    """The AuRA motor schemas (paper 3.1; docs/design.md)."""

    sphere_of_influence: float = Field(1.5, gt=0.0, le=100.0)
    """s: obstacles whose clearance exceeds this are ignored (m)."""
    safety_margin: float = Field(0.15, ge=0.0, le=10.0)
    """m: clearance at or below which repulsion is 'very large' (and a virtual collision)."""
    margin_magnitude: float = Field(100.0, gt=0.0, le=1e6)
    """The 'very large' repulsion magnitude inside the safety margin (units of v_max)."""
    aggregation: Literal["sum", "max"] = "sum"
    """How echoes combine: ``sum`` adds one repulsion per echo (AuRA/MissionLab style; a
    wall seen by several transducers repels more), ``max`` keeps only the strongest."""
    avoid_past: AvoidPastConfig = AvoidPastConfig()
    """The avoid-past schema (not in the paper; ``gain: 0`` turns it off)."""
    noise: bool = True
    """The NOISE schema (paper 3.1). ``false``: its vector is not added to the sum (its
    gain and persistence are still drawn and learned, and do nothing): a variant for a
    navigator with ``avoid_past``, where the memory does NOISE's job of escaping local
    minima (benchmarks/traps-variants.md, "The noise schema beside the memory")."""

    @model_validator(mode="after")
    def _margin_inside_sphere(self) -> NavigatorConfig:
        if self.safety_margin >= self.sphere_of_influence:
            raise ValueError("safety_margin must be smaller than sphere_of_influence")
        return self


_DEFAULT_GAINS = SchemaParams()
"""The default gains are :class:`~sins.agent.params.SchemaParams`'s (declared once, there)."""


class ParamsConfig(Frozen):
    """Fixed schema parameters (the static navigator, and the CBR's starting point).

    The defaults are the midpoints of the default ranges: a deliberately untuned
    starting point, not the best gains for any world."""

    obstacle_gain: float = Field(_DEFAULT_GAINS.obstacle_gain, ge=0.0, le=MAX_GAIN)
    goal_gain: float = Field(_DEFAULT_GAINS.goal_gain, ge=0.0, le=MAX_GAIN)
    noise_gain: float = Field(_DEFAULT_GAINS.noise_gain, ge=0.0, le=MAX_GAIN)
    noise_persistence: float = Field(_DEFAULT_GAINS.noise_persistence, ge=1.0, le=MAX_PERSISTENCE)

    def to_params(self) -> SchemaParams:
        return SchemaParams(**self.model_dump())


class RangesConfig(Frozen):
    """Allowed range [low, high] of each schema parameter (normalisation to [0, 1])."""

    obstacle_gain: tuple[float, float] = DEFAULT_RANGES["obstacle_gain"]
    goal_gain: tuple[float, float] = DEFAULT_RANGES["goal_gain"]
    noise_gain: tuple[float, float] = DEFAULT_RANGES["noise_gain"]
    noise_persistence: tuple[float, float] = DEFAULT_RANGES["noise_persistence"]

    @model_validator(mode="after")
    def _ordered(self) -> RangesConfig:
        for name in PARAM_NAMES:
            low, high = getattr(self, name)
            if not high > low:
                raise ValueError(f"range of {name} must have high > low, got [{low}, {high}]")
            top = MAX_PERSISTENCE if name == "noise_persistence" else MAX_GAIN
            if low < 0.0 or high > top:
                raise ValueError(f"range of {name} must lie within [0, {top:g}]")
        if self.noise_persistence[0] < 1.0:
            raise ValueError("noise_persistence range must start at >= 1 step")
        return self

    def as_array(self) -> Any:
        return ranges_array({n: getattr(self, n) for n in PARAM_NAMES})


class CBRConfig(Frozen):
    """Continuous case-based reasoning (paper 4; docs/design.md); paper values as defaults."""

    max_cases: int = Field(20, ge=1, le=10_000)
    max_case_size: int = Field(10, ge=2, le=1000)
    representation: Literal["high", "low"] = "high"
    adaptation: Literal["stochastic", "select-best"] = "stochastic"
    reward: Literal["external", "none"] = "external"
    control_interval: float = Field(1.0, gt=0.0, le=3600.0)
    """T, seconds of robot time between CBR cycles."""
    history_depth: int = Field(20, ge=2, le=1000)
    """How many associations the environment history E holds."""
    alpha: float = Field(0.5, ge=0.0, le=1e6)
    beta: float = Field(1.0, ge=0.0, le=1e6)
    learning_rate: float = Field(0.9, gt=0.0, le=1.0)
    """λ of reinforcement."""
    temperature: float = Field(0.1, gt=0.0, le=1e6)
    """Boltzmann temperature of stochastic exploration (the paper's bare exp(R) is 1.0)."""
    reward_bins: int = Field(8, ge=2, le=100)
    """Bins over each parameter's range in the per-position expected-reward table."""
    reward_scope: Literal["case", "position"] = "case"
    """Where the expected-reward table lives: one per case (the situation class), or one
    per case position (sparser)."""
    reward_prior: float = Field(1.0, ge=0.0, le=1.0)
    """Initial expected reward of every bin. 1.0 (optimistic: a value not yet tried looks
    as good as the best outcome, so exploration tries it); the paper's reading is 0.5."""
    reward_rate: float = Field(0.3, gt=0.0, le=1.0)
    """Step size of the expected-reward update R ← R + rate·(r − R)."""
    good_threshold: float = Field(0.5, ge=0.0, le=1.0)
    """With ``good_outcome: threshold``: good when there was no collision and ρ is at
    most this (the reward 1 − ρ at least 1 − threshold)."""
    good_outcome: Literal["threshold", "expected"] = "threshold"
    """How a collision-free outcome is judged: against the fixed ``good_threshold``, or
    against the expected reward of the values used in this case (a relative criterion:
    an interval in a hard place is not bad for being slow)."""
    motion: Literal["towards-goal", "speed", "best"] = "towards-goal"
    """What ρ's 'velocity' means: progress towards the goal (default), raw speed (the
    paper's literal reading, which does not learn: see docs/design.md), or progress
    against the best distance to the goal reached so far in the trial (``best``)."""
    stuck_window: int = Field(10, ge=0, le=1000)
    """Intervals over which the robot counts as stuck when its best distance to the goal
    has hardly improved (``sins.cbr.outcome.Stuck``); while stuck, intervals are judged
    by their speed away from where it got stuck instead of ``motion``. 0: never (the
    paper's rule, ``--config paper``); the default 10 was chosen on the development trap
    worlds with the avoid-past schema (docs/design.md, "Escaping traps")."""
    stuck_hold: int = Field(1, ge=1, le=1000)
    """With ``stuck_window`` and ``exploration: trial``: intervals for which outputs
    explored while stuck stay on trial before they are judged (by the mean ρ over them).
    1: judged after one interval, like every trial."""
    stuck_table: Literal["case", "shared"] = "case"
    """With ``stuck_hold`` > 1: the expected rewards outputs held while stuck are drawn
    from and credited to — the case's table (``case``), or one table of escapes shared
    by every case for the learner's lifetime (``shared``; not saved in a library)."""
    obstacle_density_radius: float = Field(2.0, gt=0.0, le=100.0)
    """Obstacle-Density counts echoes closer than this (m)."""
    exploration: Literal["case", "trial"] = "trial"
    """Where explored outputs go after a bad interval: ``case`` — into the case at once
    (paper 4.4), to be used the next time the case recommends that position; ``trial``
    — installed for the next interval only, and written into the case only if that
    interval's outcome is good (a failed trial leaves the case as it was)."""
    commit: Literal["good", "better"] = "good"
    """With ``exploration: trial``: outputs on trial replace the case's when the outcome
    is good (``good``), or only when their reward also beats the expected reward of the
    case's own outputs (``better``)."""
    explore_after: int = Field(1, ge=1, le=100)
    """Consecutive bad intervals of one case before it explores (1: every bad one)."""
    reward_pooling: float = Field(0.0, ge=0.0, le=1.0)
    """Weight of the library-wide mean table in the expected rewards exploration draws
    from (0: the case's own table only)."""
    explore_step: Literal["rho", "confidence"] = "rho"
    """How far exploration moves the outputs: ``rho`` — by ρ (paper 4.4); ``confidence``
    — by ρ scaled down for a case with many good outcomes on a single bad interval, the
    full ρ from the third bad interval in a row (see ``learning.confident_step``)."""
    confidence_count: float = Field(10.0, gt=0.0, le=1e6)
    """Good outcomes at which a case's confidence reaches one half."""
    probe_rate: float = Field(0.0, ge=0.0, le=1.0)
    """With ``exploration: trial``: the probability that a good interval is followed by
    a trial of nearby outputs, kept only if they earn more than the interval before."""
    probe_step: float = Field(0.3, ge=0.0, le=1.0)
    """How far a probe moves the outputs towards values drawn from the reward table."""
    new_case_outputs: Literal["random", "current"] = "random"
    """What a new case's second association recommends: uniformly random outputs (paper
    2.2), or the outputs in use when it was created."""
    enabled: bool = True
    """``false`` switches the adaptation and learning module off: the reactive navigator
    drives with the fixed ``params`` throughout (paper Fig. 1 without its CBR box; what
    ``sins run --static`` runs). A sweep factor ``cbr.enabled: [true, false]`` sets the
    learner beside the fixed navigator it starts from."""
    memory: Literal["learn", "reset", "frozen"] = "learn"
    """What the library carries from trial to trial: ``learn`` — everything (the full
    learner); ``reset`` — nothing, the library is emptied at every trial start
    (within-trial adaptation only); ``frozen`` — it learns for the first
    ``freeze_after`` trials of experience, then only retrieves and adapts."""
    freeze_after: int = Field(0, ge=0, le=1_000_000)
    """With ``memory: frozen``: trials of experience after which learning stops."""

    @model_validator(mode="after")
    def _sizes(self) -> CBRConfig:
        need = library_memory(self)
        if need > MAX_LIBRARY_MEMORY:
            raise ValueError(
                f"a library of max_cases {self.max_cases} × max_case_size "
                f"{self.max_case_size} with {self.reward_bins} reward bins per "
                f"{self.reward_scope} needs {need / 2**20:.0f} MiB, more than the "
                f"{MAX_LIBRARY_MEMORY // 2**20} MiB limit"
            )
        return self


def library_memory(cbr: CBRConfig) -> int:
    """Bytes of a case library's arrays at capacity (``sins.cbr.library.CaseLibrary``):
    cases ``(C, S, 8)``, six per-case statistics, rewards ``(C, P, 4, bins)``, float64."""
    positions = cbr.max_case_size if cbr.reward_scope == "position" else 1
    per_case = cbr.max_case_size * 8 + 7 + positions * len(PARAM_NAMES) * cbr.reward_bins
    return 8 * cbr.max_cases * per_case


Delta = tuple[float, float]
"""``[low, high]``: a gain change drawn uniformly from this interval, as a fraction of the
gain's range (``ranges``)."""


class ParamDeltas(Frozen):
    """Learning Momentum: how each gain changes in one situation, per control interval
    (``[low, high]`` fractions of its range, ``-1 <= low <= high <= 1``)."""

    obstacle_gain: Delta
    goal_gain: Delta
    noise_gain: Delta
    noise_persistence: Delta

    @model_validator(mode="after")
    def _ordered(self) -> ParamDeltas:
        for name in PARAM_NAMES:
            low, high = getattr(self, name)
            if not -1.0 <= low <= high <= 1.0:
                raise ValueError(
                    f"delta of {name} must satisfy -1 <= low <= high <= 1, got [{low}, {high}]"
                )
        return self


class MomentumDeltas(Frozen):
    """Rows replacing those of the strategy's delta table (``sins.momentum.rules``), one
    per situation; a row left out keeps the strategy's."""

    no_movement: ParamDeltas | None = None
    progress: ParamDeltas | None = None
    blocked: ParamDeltas | None = None
    """No progress, obstacles near."""
    open: ParamDeltas | None = None
    """No progress, no obstacle near."""


class MomentumConfig(Frozen):
    """Learning Momentum (Clark, Arkin & Ram 1992; Lee & Arkin 2001): the gains move a
    little every control interval by the situation the robot is in (docs/design.md,
    *Learning Momentum*). Used when ``tuner: momentum``."""

    strategy: Literal["ballooning", "squeezing"] = "ballooning"
    """What the robot does when it makes no progress among obstacles: push them away
    (``ballooning``: obstacle gain up, out of a box canyon) or mind them less
    (``squeezing``: obstacle gain down, between close obstacles)."""
    control_interval: float = Field(1.0, gt=0.0, le=3600.0)
    """Seconds of robot time between adjustments."""
    movement_threshold: float = Field(0.1, ge=0.0, le=1.0)
    """No movement: net displacement over the interval below this fraction of ``v_max · T``."""
    progress_threshold: float = Field(0.1, ge=-1.0, le=1.0)
    """Progress: distance to the goal reduced by more than this fraction of ``v_max · T``."""
    obstacle_radius: float = Field(1.5, gt=0.0, le=100.0)
    """An echo closer than this is an obstacle near (m; the default sphere of influence)."""
    obstacle_threshold: float = Field(0.0, ge=0.0, lt=1.0)
    """Obstacles are near when the interval's mean fraction of echoes closer than
    ``obstacle_radius`` exceeds this (0: any echo in any step)."""
    deltas: MomentumDeltas = MomentumDeltas()


class TrialConfig(Frozen):
    time_limit: float = Field(300.0, gt=0.0, le=MAX_TIME_LIMIT)
    goal_tolerance: float = Field(0.5, gt=0.0, le=MAX_GOAL_TOLERANCE)
    """The goal is reached when the robot's centre is this close (m)."""


class SinsConfig(Frozen):
    """Everything that shapes a run. ``sins run --config FILE`` reads this from YAML."""

    version: int = Field(CONFIG_VERSION, ge=1)
    robot: RobotConfig = RobotConfig()
    navigator: NavigatorConfig = NavigatorConfig()
    params: ParamsConfig = ParamsConfig()
    ranges: RangesConfig = RangesConfig()
    cbr: CBRConfig = CBRConfig()
    trial: TrialConfig = TrialConfig()
    tuner: Literal["sins", "momentum"] = "sins"
    """Who tunes the gains: SINS (``cbr``) or Learning Momentum (``momentum``). With
    ``cbr.enabled: false`` neither does: the fixed navigator at ``params``."""
    momentum: MomentumConfig = MomentumConfig()

    @model_validator(mode="before")
    @classmethod
    def _older_defaults(cls, data: Any) -> Any:
        """An older document means what it meant when it was written: each default a
        later version changed keeps its old value where the document does not set the
        key itself."""
        if not isinstance(data, dict):
            return data
        version = _whole(data.get("version"))
        if version is None:
            return data  # the current version, or bad input left for validation
        old = {p: v for n, c in CHANGED_DEFAULTS.items() if n > version for p, v in c.items()}
        if not old:
            return data
        data = dict(data)
        for path, value in old.items():
            here = data
            for key in path[:-1]:
                below = here.get(key, {})
                if not isinstance(below, dict):
                    break  # a model instance or bad input: left for validation
                here[key] = below = dict(below)
                here = below
            else:
                here.setdefault(path[-1], value)
        return data

    @model_validator(mode="after")
    def _version(self) -> SinsConfig:
        if self.version > CONFIG_VERSION:
            raise ValueError(
                f"config version {self.version} is newer than this sins ({CONFIG_VERSION})"
            )
        return self

    @model_validator(mode="after")
    def _gains_in_ranges(self) -> SinsConfig:
        # The static navigator would use a gain outside its range as given and SINS would
        # clip it to the range: the same setting would mean two runs. Refuse it.
        for name in PARAM_NAMES:
            value = getattr(self.params, name)
            low, high = getattr(self.ranges, name)
            if not low <= value <= high:
                raise ValueError(
                    f"params.{name} {value:g} lies outside ranges.{name} [{low:g}, {high:g}]"
                )
        return self


NEUTRAL_ADDITIONS: tuple[tuple[str, ...], ...] = (
    ("tuner",),
    ("momentum",),
    ("cbr", "stuck_window"),
    ("cbr", "stuck_hold"),
    ("cbr", "stuck_table"),
    ("navigator", "avoid_past"),
    ("navigator", "noise"),
    ("navigator", "avoid_past", "keep"),
)
"""Fields added after configurations were first digested, each with a value that leaves a
run exactly as it was before the field existed (its default, or the value
:data:`NEUTRAL_WHEN` names). :func:`identity_dump` leaves them out while they hold that
value, so that a new feature that is off changes no digest and no learner's seed (sweep
seeds derive from the configuration; docs/reliability.md)."""

NEUTRAL_WHEN: dict[tuple[str, ...], Any] = {
    ("navigator", "avoid_past"): lambda value: value["gain"] == 0.0,
    ("cbr", "stuck_window"): lambda value: value == 0,
    ("navigator", "avoid_past", "keep"): lambda value: value == "trial",
}
"""The :data:`NEUTRAL_ADDITIONS` whose neutral value is not their default: a test of the
field's JSON value. ``navigator.avoid_past`` and ``cbr.stuck_window`` are on by default;
off (``gain: 0``, ``stuck_window: 0``, as ``--config paper`` has them) they are the
navigator and the learner from before they existed."""


def identity_dump(config: SinsConfig) -> dict[str, Any]:
    """``config`` as the JSON data its identity is computed from (config digests, sweep
    cell and grid identities): every field, except the :data:`NEUTRAL_ADDITIONS` that
    hold their neutral value (their default, or the one :data:`NEUTRAL_WHEN` names), with
    ``version`` always 1."""
    data = config.model_dump(mode="json")
    # The format's version is not behaviour (a version-1 document reads as the same
    # configuration written out as version 2): identities keep the 1 they began with.
    data["version"] = 1
    defaults = SinsConfig().model_dump(mode="json")
    for path in NEUTRAL_ADDITIONS:
        here, base = data, defaults
        for key in path[:-1]:
            here, base = here.get(key, {}), base[key]
        if path[-1] not in here:  # its parent, itself neutral, is already left out
            continue
        neutral = NEUTRAL_WHEN.get(path)
        value = here[path[-1]]
        if neutral(value) if neutral is not None else value == base[path[-1]]:
            del here[path[-1]]
    return data


class _BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses nesting deeper than :data:`MAX_YAML_DEPTH`
    (Python's recursion limit would end it with a ``RecursionError`` first) and documents
    that, with aliases (``*name``) expanded, hold more than :data:`MAX_YAML_NODES` values
    (a few lines of nested aliases expand to billions)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._sizes: dict[int, int] = {}
        """Expanded size of each composed node, by ``id``."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        mark: Any = self.peek_event().start_mark
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested deeper than {MAX_YAML_DEPTH} levels", mark
                )
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if id(node) not in self._sizes:
            self._sizes[id(node)] = 1 + sum(self._sizes.get(id(c), 1) for c in _children(node))
        if self._sizes[id(node)] > MAX_YAML_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"expands to more than {MAX_YAML_NODES:,} values (aliases)", mark
            )
        return node


def _children(node: Any) -> list[Any]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def parse_yaml(text: str, source: str) -> Any:
    """Parse YAML text safely (bounded depth and size); every failure is a one-line
    ``InputError`` naming ``source``."""
    try:
        loader = _BoundedLoader(text)  # a SafeLoader: plain data only, never objects
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise InputError(f"{source}: malformed YAML{where}: {problem}") from None
    except RecursionError:
        raise InputError(f"{source}: malformed YAML: nested too deeply") from None


def read_yaml(path: Path) -> Any:
    """Read a YAML file safely; every failure becomes a one-line ``InputError``.

    Only a regular file of at most :data:`MAX_YAML_BYTES` is read (see :func:`parse_yaml`
    for what the parser refuses)."""
    data = read_regular_file(path, "a YAML file", MAX_YAML_BYTES)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{path}: cannot read ({err})") from None
    return parse_yaml(text, str(path))


def _model_at(model: type[BaseModel], loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model that owns the last key of ``loc`` (for suggestions)."""
    current: type[BaseModel] = model
    for key in loc[:-1]:
        if isinstance(key, int):  # an index into a list: the list's model is already found
            continue
        field = current.model_fields.get(str(key))
        found = find_model(getattr(field, "annotation", None) if field else None)
        if found is None:
            return None
        current = found
    return current


def find_model(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model inside an annotation such as ``Model``, ``list[Model]`` or
    ``Model | None``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = find_model(arg)
        if found is not None:
            return found
    return None


def canonical_json(data: Any) -> str:
    """JSON with sorted keys and no whitespace: equal data ⇒ equal text (the basis of every
    digest: configurations, sweep cells, grids)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)


def format_validation_error(
    err: ValidationError, source: str, model: type[BaseModel], prefix: tuple[Any, ...] = ()
) -> str:
    """One line for the first problem in ``err``, with a 'did you mean' for unknown keys."""
    errors = err.errors()
    # An unknown key is the likeliest cause of everything else (a misspelt required key
    # also reports "Field required"), so name it first.
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    loc = tuple(first["loc"])
    path = ".".join(str(p) for p in (*prefix, *loc)) or "(top level)"
    if first["type"] == "extra_forbidden":
        owner = _model_at(model, loc)
        hint = ""
        if owner is not None:
            close = difflib.get_close_matches(str(loc[-1]), list(owner.model_fields), n=1)
            if close:
                hint = f" (did you mean '{close[0]}'?)"
            else:
                hint = f" (allowed: {', '.join(owner.model_fields)})"
        return f"{source}: unknown key '{path}'{hint}"
    msg = first["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    more = len(errors) - 1
    tail = f" (and {more} more problem{'s' if more > 1 else ''})" if more else ""
    if not loc and not prefix:  # a check of the whole model names its own fields
        return f"{source}: {msg}{tail}"
    return f"{source}: {path}: {msg}{tail}"


def parse_model(model: type[M], data: Any, source: str, prefix: tuple[Any, ...] = ()) -> M:
    """Validate ``data`` into ``model``; problems become a one-line ``InputError``."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(f"{source}: expected a mapping of keys, got {type(data).__name__}")
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise InputError(format_validation_error(err, source, model, prefix)) from None


PRESETS_DIR = Path(__file__).resolve().parent / "presets"
"""Named configurations shipped with sins: ``presets/NAME.yaml`` (see ``docs/design.md``)."""


DEFAULT_PRESET = "default"
"""The shipped name of the defaults (``presets/default.yaml``: no keys, :class:`SinsConfig`)."""


def preset_names() -> list[str]:
    """The names of the shipped configurations, ``default`` first, then the others
    alphabetically (``default, cautious, paper, turtlebot3``): the one list every command
    accepts for a configuration (``--config NAME``, ``preset: NAME``) and names in its help."""
    names = sorted(p.stem for p in PRESETS_DIR.glob("*.yaml"))
    return sorted(names, key=lambda name: name != DEFAULT_PRESET)


def preset_list() -> str:
    """:func:`preset_names` as text for a help or an error: ``default, cautious, …``."""
    return ", ".join(preset_names())


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def resolve_preset(data: Any, source: str) -> Any:
    """Apply a top-level ``preset: NAME`` key: the named configuration, overridden by the
    other keys of ``data``. Anything else is returned as it is."""
    if not isinstance(data, dict) or "preset" not in data:
        return data
    name = data["preset"]
    names = preset_names()
    if not isinstance(name, str) or name not in names:
        raise InputError(
            f"{source}: preset: unknown configuration {name!r} (known: {preset_list()})"
        )
    preset = read_yaml(PRESETS_DIR / f"{name}.yaml")
    rest = {k: v for k, v in data.items() if k != "preset"}
    return _deep_merge(preset if isinstance(preset, dict) else {}, rest)


def load_config(path: Path | str | None) -> SinsConfig:
    """Load a run configuration: ``None`` gives the defaults; a shipped configuration's
    name (:func:`preset_names`: ``"default"``, ``"paper"``, …) gives it; anything else is
    a YAML file, which may start from a shipped configuration with ``preset: NAME``."""
    if path is None:
        return SinsConfig()
    text = str(path)
    if text in preset_names() and not Path(text).suffix and not Path(text).exists():
        return parse_model(SinsConfig, read_yaml(PRESETS_DIR / f"{text}.yaml"), text)
    source = Path(path)
    if not source.exists() and not source.suffix:
        raise InputError(
            f"{text}: no such file, nor a shipped configuration (shipped: {preset_list()})"
        )
    return parse_model(SinsConfig, resolve_preset(read_yaml(source), text), text)
