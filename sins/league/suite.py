"""Suite files: what ``sins compare`` runs, validated once — before any world is
generated or any trial run.

A suite is YAML::

    version: 1
    seed: 1                      # root seed: every learner's seed derives from it
    trials: 30                   # trials per learner
    learners: 3                  # independent learners per arm and judging world
    time_limit: 300              # s per trial (a family may set its own)
    early: 5                     # trials 1–5 are "early"; the last `late` are "late"
    late: 10
    reference: SINS              # the arm every other is compared against
    base: {}                     # a partial configuration under every arm ({preset: …})
    families:
    - name: clutter15
      generate: {kind: clutter, clutter: 0.15}     # a generator and its arguments …
      development: [1, 2, 3]                       # … seeds for the offline searches
      judging: [101, 102, 103, 104]                # … seeds the league is judged on
    - name: turtlebot3
      worlds: [../worlds/turtlebot3.yaml]          # or world files (judging worlds)
    arms:
    - {label: SINS, learner: sins}
    - {label: LM, learner: {kind: momentum, strategy: ballooning}}
    - {label: SINS (paper), learner: sins, config: {preset: paper}}
    quick: {trials: 10, learners: 1, judging: 2}   # what --quick runs instead

Development and judging seeds of a family never overlap (a setting found on a world is
not judged on it). Every problem is a one-line :class:`~sins.errors.InputError` naming
the file and the key.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import Field, model_validator

from sins.config import (
    MAX_SEED,
    MAX_TIME_LIMIT,
    MAX_TRIALS,
    Frozen,
    SinsConfig,
    deep_merge,
    parse_model,
    read_yaml,
    resolve_preset,
)
from sins.errors import InputError
from sins.sim.world import World, load_world, world_from_dict, world_to_yaml

SUITE_VERSION = 1
MAX_FAMILIES = 50
MAX_ARMS = 50
MAX_FAMILY_WORLDS = 1000
"""Most development or judging worlds of one family."""
MAX_LEAGUE_TRIALS = 2_000_000
"""Most trials one suite may ask for (families × arms × worlds × learners × trials)."""

LABEL = r"^[A-Za-z0-9][A-Za-z0-9 _.()+-]{0,59}$"
"""What a family name or an arm label may be: it names files and table rows."""

Seed = Annotated[int, Field(ge=0, le=MAX_SEED)]


class ClutterGenerator(Frozen):
    """Random clutter (``sins world generate --kind clutter``): discs covering ``clutter``
    of the arena, at least ``min_gap`` apart."""

    kind: Literal["clutter"]
    clutter: float = Field(gt=0.0, lt=0.6)
    width: float = Field(30.0, gt=0.0, le=1000.0)
    height: float = Field(30.0, gt=0.0, le=1000.0)
    r_min: float = Field(0.4, gt=0.0, le=100.0)
    r_max: float = Field(1.2, gt=0.0, le=100.0)
    min_gap: float = Field(1.0, ge=0.0, le=100.0)

    def make(self, seed: int) -> World:
        from sins.sim.generate import generate_clutter

        start = (min(3.0, self.width / 10), min(3.0, self.height / 10))
        return generate_clutter(
            self.clutter, seed, width=self.width, height=self.height, start=start,
            goal=(self.width - start[0], self.height - start[1]), r_min=self.r_min,
            r_max=self.r_max, min_gap=self.min_gap,
        )


class TrapsGenerator(Frozen):
    """Trap worlds (``sins world generate --kind traps``): traps across the start–goal
    line in light clutter."""

    kind: Literal["traps"]
    traps: int | None = Field(None, ge=1, le=3)
    trap_kind: str = "mixed"
    clutter: float = Field(0.05, ge=0.0, lt=0.6)
    width: float = Field(30.0, gt=0.0, le=1000.0)
    height: float = Field(30.0, gt=0.0, le=1000.0)

    def make(self, seed: int) -> World:
        from sins.sim.traps import generate_traps

        return generate_traps(
            seed, traps=self.traps, trap_kind=self.trap_kind, clutter=self.clutter,
            width=self.width, height=self.height,
        )


GENERATORS: dict[str, type[ClutterGenerator] | type[TrapsGenerator]] = {
    "clutter": ClutterGenerator,
    "traps": TrapsGenerator,
}
"""The generators a family may name (``generate: {kind: …}``), by kind."""


class FamilyFile(Frozen):
    """One family of worlds: a generator with development and judging seeds, or world
    files (judging worlds; ``development_worlds`` for the offline searches)."""

    name: str = Field(pattern=LABEL)
    generate: dict[str, Any] | None = None
    """A generator and its arguments (:data:`GENERATORS`; checked by :func:`load_suite`)."""
    development: list[Seed] = Field(default_factory=list, max_length=MAX_FAMILY_WORLDS)
    judging: list[Seed] = Field(default_factory=list, max_length=MAX_FAMILY_WORLDS)
    worlds: list[str] = Field(default_factory=list, max_length=MAX_FAMILY_WORLDS)
    development_worlds: list[str] = Field(default_factory=list, max_length=MAX_FAMILY_WORLDS)
    time_limit: float | None = Field(None, gt=0.0, le=MAX_TIME_LIMIT)
    """Its own time limit (s; the suite's otherwise)."""
    config: dict[str, Any] = Field(default_factory=dict)
    """A partial configuration over the suite's ``base`` for this family (a robot preset)."""

    @model_validator(mode="after")
    def _one_source(self) -> FamilyFile:
        if (self.generate is None) == (not self.worlds):
            raise ValueError("give a generator (generate: {kind: …}) or world files (worlds), "
                             "one of them")
        if self.generate is not None:
            if not self.judging:
                raise ValueError("judging: give the seeds of the worlds the league is judged on")
            if len(set(self.judging)) != len(self.judging):
                raise ValueError("judging: a seed is listed twice")
            both = sorted(set(self.development) & set(self.judging))
            if both:
                raise ValueError(
                    f"judging seeds overlap development seeds ({', '.join(map(str, both))}): "
                    "a setting found on a world must not be judged on it"
                )
        elif self.development or self.judging:
            raise ValueError("development/judging seeds need a generator; files go in worlds "
                             "and development_worlds")
        if set(self.worlds) & set(self.development_worlds):
            raise ValueError("a world file is both a development and a judging world")
        return self


class ArmFile(Frozen):
    """One arm: a learner with its settings, and a label."""

    label: str = Field(pattern=LABEL)
    learner: Any = "sins"
    """The ``learner:`` section: a learner's name, or its kind and settings."""
    config: dict[str, Any] = Field(default_factory=dict)
    """A partial configuration over the suite's ``base`` (``{preset: paper}``)."""


class QuickFile(Frozen):
    """What ``--quick`` runs instead: fewer trials, learners and judging worlds."""

    trials: int | None = Field(None, ge=1, le=MAX_TRIALS)
    learners: int | None = Field(None, ge=1, le=1000)
    judging: int | None = Field(None, ge=1, le=MAX_FAMILY_WORLDS)
    """The first this-many judging worlds of each family."""
    families: list[str] | None = None
    """Only these families."""
    arms: list[str] | None = None
    """Only these arms (the reference always runs)."""


class SuiteFile(Frozen):
    """The suite file as written."""

    version: int = Field(SUITE_VERSION, ge=1)
    seed: Seed = 0
    trials: int = Field(30, ge=1, le=MAX_TRIALS)
    learners: int = Field(3, ge=1, le=1000)
    time_limit: float = Field(300.0, gt=0.0, le=MAX_TIME_LIMIT)
    early: int = Field(5, ge=1, le=MAX_TRIALS)
    late: int = Field(10, ge=1, le=MAX_TRIALS)
    reference: str
    base: dict[str, Any] = Field(default_factory=dict)
    families: list[FamilyFile] = Field(min_length=1, max_length=MAX_FAMILIES)
    arms: list[ArmFile] = Field(min_length=2, max_length=MAX_ARMS)
    quick: QuickFile = QuickFile()

    @model_validator(mode="after")
    def _check(self) -> SuiteFile:
        if self.version > SUITE_VERSION:
            raise ValueError(
                f"suite version {self.version} is newer than this sins supports ({SUITE_VERSION})"
            )
        for what, names in (("family", [f.name for f in self.families]),
                            ("arm", [a.label for a in self.arms])):
            twice = sorted({n for n in names if names.count(n) > 1})
            if twice:
                raise ValueError(f"{what} {twice[0]!r} is named twice")
        labels = [a.label for a in self.arms]
        if self.reference not in labels:
            raise ValueError(f"reference: {self.reference!r} is not an arm ({', '.join(labels)})")
        quick: list[tuple[str, list[str] | None, list[str]]] = [
            ("quick.families", self.quick.families, [f.name for f in self.families]),
            ("quick.arms", self.quick.arms, labels),
        ]
        for key, given, known in quick:
            for name in given or ():
                if name not in known:
                    raise ValueError(f"{key}: {name!r} is not in the suite")
        return self


@dataclass(frozen=True)
class LeagueWorld:
    """One world of a family: its name (``clutter15-s101``, a file's stem), the world as
    parsed back from ``text`` (the YAML written into the results)."""

    name: str
    world: World
    text: str


@dataclass(frozen=True)
class Family:
    """A family, its worlds built."""

    name: str
    development: tuple[LeagueWorld, ...]
    judging: tuple[LeagueWorld, ...]
    time_limit: float
    config: dict[str, Any]


@dataclass(frozen=True)
class Arm:
    """An arm: its label and its configuration over a family's (:meth:`Suite.config`)."""

    label: str
    data: dict[str, Any]
    """The arm's partial configuration, its ``learner`` included."""

    @property
    def kind(self) -> str:
        learner = self.data.get("learner", "sins")
        return str(learner if isinstance(learner, str) else learner.get("kind", "sins"))


@dataclass(frozen=True)
class Suite:
    """A validated suite (``quick`` applied when asked)."""

    source: Path
    seed: int
    trials: int
    learners: int
    early: int
    late: int
    reference: str
    base: dict[str, Any]
    families: tuple[Family, ...]
    arms: tuple[Arm, ...]
    quick: bool

    def config(self, family: Family, arm: Arm) -> dict[str, Any]:
        """The partial configuration of ``arm`` in ``family`` (a grid's ``base``)."""
        merged = deep_merge(deep_merge(self.base, family.config), arm.data)
        merged.setdefault("trial", {})
        merged["trial"] = {**merged["trial"], "time_limit": family.time_limit}
        return merged

    @property
    def n_trials(self) -> int:
        worlds = sum(len(f.judging) for f in self.families)
        return worlds * len(self.arms) * self.learners * self.trials


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-").lower() or "x"


def slug(text: str) -> str:
    """A file-name form of a family name or an arm label (``SINS (paper)`` → ``sins-paper``)."""
    return _slug(text)


def _world_file(entry: str, base: Path, source: str, where: str) -> LeagueWorld:
    path = Path(entry) if Path(entry).is_absolute() else base / entry
    try:
        world = load_world(path)
        text = path.read_text(encoding="utf-8")
    except InputError as err:
        raise InputError(f"{source}: {where}: {err}") from None
    return LeagueWorld(world.name, world, text)


def _generated(spec: Any, seed: int, name: str, source: str, where: str) -> LeagueWorld:
    try:
        made = spec.make(seed)
    except InputError as err:
        raise InputError(f"{source}: {where} (seed {seed}): {err}") from None
    text = world_to_yaml(made)
    return LeagueWorld(name, world_from_dict(yaml.safe_load(text), source, name=name), text)


def _family(spec: FamilyFile, base: Path, source: str, i: int, suite: SuiteFile,
            judging: int | None) -> Family:
    where = f"families[{i}] ({spec.name})"
    if spec.generate is not None:
        kind = spec.generate.get("kind")
        model = GENERATORS.get(kind) if isinstance(kind, str) else None
        if model is None:
            raise InputError(
                f"{source}: families[{i}].generate.kind: unknown generator {kind!r} "
                f"(the generators: {', '.join(GENERATORS)})"
            )
        generator = parse_model(model, spec.generate, source, ("families", i, "generate"))
        dev = tuple(_generated(generator, s, f"{spec.name}-s{s}", source, where)
                    for s in spec.development)
        seeds = spec.judging[:judging] if judging else spec.judging
        judge = tuple(_generated(generator, s, f"{spec.name}-s{s}", source, where)
                      for s in seeds)
    else:
        dev = tuple(_world_file(e, base, source, f"{where}: development_worlds")
                    for e in spec.development_worlds)
        files = spec.worlds[:judging] if judging else spec.worlds
        judge = tuple(_world_file(e, base, source, f"{where}: worlds") for e in files)
    names = [w.name for w in (*dev, *judge)]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"{source}: {where}: two worlds are named {twice[0]!r}")
    return Family(spec.name, dev, judge, spec.time_limit or suite.time_limit, spec.config)


def load_suite(path: Path, quick: bool = False) -> Suite:
    """Read and validate a suite file, and build its worlds (``quick``: what its
    ``quick`` section says instead). Every arm's configuration is checked in every
    family. Raises a one-line :class:`InputError` for anything wrong; nothing is written."""
    source = str(path)
    raw = read_yaml(path)
    spec = parse_model(SuiteFile, raw, source)
    if spec.early + spec.late > spec.trials and not quick:
        raise InputError(f"{source}: early + late ({spec.early} + {spec.late}) trials exceed "
                         f"the {spec.trials} trials of a learner")
    q = spec.quick if quick else QuickFile()
    trials = q.trials or spec.trials
    families = [
        _family(f, path.parent, source, i, spec, q.judging)
        for i, f in enumerate(spec.families)
        if q.families is None or f.name in q.families
    ]
    arms = [
        Arm(a.label, {**a.config, "learner": a.learner})
        for a in spec.arms
        if q.arms is None or a.label in q.arms or a.label == spec.reference
    ]
    suite = Suite(
        source=path, seed=spec.seed, trials=trials, learners=q.learners or spec.learners,
        early=min(spec.early, max(1, trials // 2)), late=min(spec.late, max(1, trials // 2)),
        reference=spec.reference, base=spec.base, families=tuple(families),
        arms=tuple(arms), quick=quick,
    )
    for family in suite.families:
        for i, arm in enumerate(suite.arms):
            where = f"{source}: arms[{i}] ({arm.label}) in {family.name}"
            data = resolve_preset(suite.config(family, arm), where)
            parse_model(SinsConfig, data, where)
    if suite.n_trials > MAX_LEAGUE_TRIALS:
        raise InputError(f"{source}: {suite.n_trials} trials, more than a league runs "
                         f"({MAX_LEAGUE_TRIALS})")
    return suite
