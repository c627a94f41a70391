"""Configuration: parsed once at the boundary into frozen, typed objects.

Every model rejects unknown keys at every depth; :func:`load_config` turns pydantic's
errors into one line naming the file, the key path and a "did you mean" suggestion.
Every constant of the paper is here with the paper's value as default.
"""

from __future__ import annotations

import difflib
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from sins.errors import InputError
from sins.params import DEFAULT_RANGES, PARAM_NAMES, SchemaParams, ranges_array

CONFIG_VERSION = 1

M = TypeVar("M", bound=BaseModel)


class Frozen(BaseModel):
    """Base: immutable, unknown keys rejected."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class SonarConfig(Frozen):
    """The range-sensor ring (Denning: 24 Polaroid transducers, every 15°)."""

    count: int = Field(24, ge=4, le=360)
    max_range: float = Field(8.0, gt=0.0)
    noise_sd: float = Field(0.0, ge=0.0)
    """Gaussian range noise, metres (0 = ideal)."""


class RobotConfig(Frozen):
    """A Denning MRV-III class robot: 0.68 m diameter, holonomic (synchro drive).

    ``v_max`` is the navigator's speed limit; ``dt`` the fixed control / physics step.
    """

    radius: float = Field(0.34, gt=0.0)
    v_max: float = Field(0.5, gt=0.0)
    dt: float = Field(0.1, gt=0.0, le=1.0)
    max_accel: float = Field(2.0, gt=0.0)
    """m/s²: the velocity command is slewed at this rate (wheels are not ideal)."""
    odometry_noise: float = Field(0.0, ge=0.0)
    """Relative sd of shaft-encoder distance error per step (0 = perfect odometry)."""
    sonar: SonarConfig = SonarConfig()


class NavigatorConfig(Frozen):
    """The AuRA motor schemas (paper 3.1; docs/design.md)."""

    sphere_of_influence: float = Field(1.5, gt=0.0)
    """s: obstacles whose clearance exceeds this are ignored (m)."""
    safety_margin: float = Field(0.15, ge=0.0)
    """m: clearance at or below which repulsion is 'very large' (and a virtual collision)."""
    margin_magnitude: float = Field(100.0, gt=0.0)
    """The 'very large' repulsion magnitude inside the safety margin (units of v_max)."""
    aggregation: Literal["sum", "max"] = "sum"
    """How echoes combine: ``sum`` adds one repulsion per echo (AuRA/MissionLab style; a
    wall seen by several transducers repels more), ``max`` keeps only the strongest."""

    @model_validator(mode="after")
    def _margin_inside_sphere(self) -> NavigatorConfig:
        if self.safety_margin >= self.sphere_of_influence:
            raise ValueError("safety_margin must be smaller than sphere_of_influence")
        return self


class ParamsConfig(Frozen):
    """Fixed schema parameters (the static navigator, and the CBR's starting point).

    The defaults are the midpoints of the default ranges: a deliberately untuned
    starting point, not the best gains for any world."""

    obstacle_gain: float = Field(0.5, ge=0.0)
    goal_gain: float = Field(1.25, ge=0.0)
    noise_gain: float = Field(0.5, ge=0.0)
    noise_persistence: float = Field(10.5, ge=1.0)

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
        if self.noise_persistence[0] < 1.0:
            raise ValueError("noise_persistence range must start at >= 1 step")
        return self

    def as_array(self) -> Any:
        return ranges_array({n: getattr(self, n) for n in PARAM_NAMES})


class CBRConfig(Frozen):
    """Continuous case-based reasoning (paper 4; docs/design.md); paper values as defaults."""

    max_cases: int = Field(20, ge=1, le=100_000)
    max_case_size: int = Field(10, ge=2, le=1000)
    representation: Literal["high", "low"] = "high"
    adaptation: Literal["stochastic", "select-best"] = "stochastic"
    reward: Literal["external", "none"] = "external"
    control_interval: float = Field(1.0, gt=0.0)
    """T, seconds of robot time between CBR cycles."""
    history_depth: int = Field(20, ge=1, le=1000)
    """How many associations the environment history E holds."""
    alpha: float = Field(0.5, ge=0.0)
    beta: float = Field(1.0, ge=0.0)
    learning_rate: float = Field(0.9, gt=0.0, le=1.0)
    """λ of reinforcement."""
    temperature: float = Field(0.1, gt=0.0)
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
    motion: Literal["towards-goal", "speed"] = "towards-goal"
    """What ρ's 'velocity' means: progress towards the goal (default) or raw speed (the
    paper's literal reading, which does not learn: see docs/design.md)."""
    obstacle_density_radius: float = Field(2.0, gt=0.0)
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
    memory: Literal["learn", "reset", "frozen"] = "learn"
    """What the library carries from trial to trial: ``learn`` — everything (the full
    learner); ``reset`` — nothing, the library is emptied at every trial start
    (within-trial adaptation only); ``frozen`` — it learns for the first
    ``freeze_after`` trials of experience, then only retrieves and adapts."""
    freeze_after: int = Field(0, ge=0, le=1_000_000)
    """With ``memory: frozen``: trials of experience after which learning stops."""

    @model_validator(mode="after")
    def _sizes(self) -> CBRConfig:
        if self.history_depth < 2:
            raise ValueError("history_depth must be at least 2")
        return self


class TrialConfig(Frozen):
    time_limit: float = Field(300.0, gt=0.0)
    goal_tolerance: float = Field(0.5, gt=0.0)
    """The goal is reached when the robot's centre is this close (m)."""


class SinsConfig(Frozen):
    """Everything that shapes a run. ``sins run --config FILE`` reads this from YAML."""

    version: int = CONFIG_VERSION
    robot: RobotConfig = RobotConfig()
    navigator: NavigatorConfig = NavigatorConfig()
    params: ParamsConfig = ParamsConfig()
    ranges: RangesConfig = RangesConfig()
    cbr: CBRConfig = CBRConfig()
    trial: TrialConfig = TrialConfig()

    @model_validator(mode="after")
    def _version(self) -> SinsConfig:
        if self.version > CONFIG_VERSION:
            raise ValueError(
                f"config version {self.version} is newer than this sins ({CONFIG_VERSION})"
            )
        return self


def read_yaml(path: Path) -> Any:
    """Read a YAML file safely; every failure becomes a one-line ``InputError``."""
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a directory, expected a YAML file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read ({err})") from None
    try:
        return yaml.load(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise InputError(f"{path}: malformed YAML{where}: {problem}") from None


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


def preset_names() -> list[str]:
    """The names of the shipped configurations (``paper``, …)."""
    return sorted(p.stem for p in PRESETS_DIR.glob("*.yaml"))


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
            f"{source}: preset: unknown configuration {name!r} (known: {', '.join(names)})"
        )
    preset = read_yaml(PRESETS_DIR / f"{name}.yaml")
    rest = {k: v for k, v in data.items() if k != "preset"}
    return _deep_merge(preset if isinstance(preset, dict) else {}, rest)


def load_config(path: Path | str | None) -> SinsConfig:
    """Load a run configuration: ``None`` gives the defaults; a shipped configuration's
    name (``"paper"``) gives it; anything else is a YAML file, which may start from a
    shipped configuration with ``preset: NAME``."""
    if path is None:
        return SinsConfig()
    text = str(path)
    if text in preset_names() and not Path(text).suffix and not Path(text).exists():
        return parse_model(SinsConfig, read_yaml(PRESETS_DIR / f"{text}.yaml"), text)
    source = Path(path)
    if not source.exists() and not source.suffix:
        raise InputError(
            f"{text}: no such file, nor a shipped configuration "
            f"(shipped: {', '.join(preset_names())})"
        )
    return parse_model(SinsConfig, resolve_preset(read_yaml(source), text), text)
