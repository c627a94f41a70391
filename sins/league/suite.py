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
      worlds: [../worlds/turtlebot3.yaml]          # or world files (judging worlds;
                                                   # BARN's Gazebo .world files too)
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

import hashlib
import json
import re
from dataclasses import dataclass, replace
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


class MixedGenerator(Frozen):
    """Mixed worlds (``sins world generate --kind mixed``): sparse clutter at the start,
    a dense band, an open field and a canyon before the goal."""

    kind: Literal["mixed"]
    sparse_clutter: float | None = Field(None, ge=0.0, lt=0.6)
    band_clutter: float | None = Field(None, gt=0.0, lt=0.6)
    band_depth: float | None = Field(None, gt=0.0, le=1000.0)
    canyon_width: float | None = Field(None, gt=0.0, le=1000.0)
    canyon_depth: float | None = Field(None, gt=0.0, le=1000.0)

    def make(self, seed: int) -> World:
        from sins.sim.mixed import generate_mixed

        given = self.model_dump(exclude={"kind"}, exclude_none=True)
        return generate_mixed(seed, **given)


GENERATORS: dict[str, type[ClutterGenerator] | type[TrapsGenerator] | type[MixedGenerator]] = {
    "clutter": ClutterGenerator,
    "traps": TrapsGenerator,
    "mixed": MixedGenerator,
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


class BudgetFile(Frozen):
    """What one offline search may spend (:class:`sins.policy.search.SearchBudget`):
    ``generations`` × ``population`` candidates, each driving ``episodes`` episodes in
    every development world, then ``evaluation`` episodes of the result."""

    generations: int = Field(30, ge=1, le=10_000)
    population: int = Field(8, ge=2, le=1024)
    episodes: int = Field(4, ge=1, le=1024)
    evaluation: int = Field(8, ge=1, le=1024)


class HeadroomFile(Frozen):
    """The offline searches on each family's development worlds that define its headroom:
    the best fixed gains (``tuned``) and the best situation-dependent policy (``policy``),
    each then an arm of the family."""

    tuned: BudgetFile | None = None
    policy: BudgetFile | None = None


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
    headroom: HeadroomFile | None = None
    """Smaller offline searches (the suite's otherwise)."""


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
    headroom: HeadroomFile | None = None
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
class Recipe:
    """How one world of a family is made: a generator and a seed, or a file."""

    name: str
    generator: Any = None
    seed: int = 0
    path: Path | None = None

    @property
    def key(self) -> str:
        """What the world depends on, hashed (the name of its cached copy)."""
        held = {"generator": self.generator.model_dump(mode="json"), "seed": self.seed}
        digest = hashlib.sha256(json.dumps(held, sort_keys=True).encode()).hexdigest()[:20]
        return f"{self.name}-{digest}"

    def build(self, cache: Path | None = None) -> LeagueWorld:
        """The world: generated (or its copy in ``cache``, a folder of generated worlds),
        or read; a one-line :class:`InputError` for a bad file or an impossible request."""
        if self.path is not None:
            return _world_file(self.path)
        cached = None if cache is None else cache / f"{self.key}.yaml"
        if cached is not None and cached.is_file():
            try:
                text = cached.read_text(encoding="utf-8")
                return LeagueWorld(self.name, world_from_dict(yaml.safe_load(text), str(cached),
                                                              name=self.name), text)
            except (OSError, ValueError, InputError, yaml.YAMLError):
                pass  # a damaged copy: made again
        try:
            made = self.generator.make(self.seed)
        except InputError as err:
            raise InputError(f"seed {self.seed}: {err}") from None
        text = world_to_yaml(made)
        return LeagueWorld(self.name, world_from_dict(yaml.safe_load(text), self.name,
                                                      name=self.name), text)


@dataclass(frozen=True)
class Family:
    """A family: its judging worlds built, its development worlds as recipes (made when
    an offline search needs them)."""

    name: str
    development: tuple[Recipe, ...]
    judging: tuple[LeagueWorld, ...]
    recipes: tuple[Recipe, ...]
    """How the judging worlds were made (their cache keys)."""
    time_limit: float
    config: dict[str, Any]
    arms: tuple[Arm, ...] = ()
    """The arms run in it: the suite's, and those of its offline searches once found."""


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
    headroom: HeadroomFile | None = None
    """The offline searches to run (``None``: no headroom)."""

    def family_config(self, family: Family) -> dict[str, Any]:
        """The partial configuration under every arm in ``family`` (its grid's ``base``):
        the suite's ``base`` and the family's ``config``, each with its ``preset`` applied
        first, and the family's time limit."""
        parts = [resolve_preset(p, str(self.source)) for p in (self.base, family.config)]
        merged = deep_merge(parts[0], parts[1])
        merged["trial"] = {**merged.get("trial", {}), "time_limit": family.time_limit}
        return merged

    def arm_config(self, arm: Arm) -> dict[str, Any]:
        """An arm's partial configuration over a family's (its ``preset`` applied first):
        a family's robot (``preset: turtlebot3``) and an arm's learner (``preset: paper``)
        combine; a learner named (``learner: sins``) keeps the preset's settings of its
        kind (:func:`~sins.config.resolve_preset`)."""
        return resolve_preset(arm.data, str(self.source))

    def config(self, family: Family, arm: Arm) -> dict[str, Any]:
        """The partial configuration of ``arm`` in ``family``."""
        return deep_merge(self.family_config(family), self.arm_config(arm))

    @property
    def n_trials(self) -> int:
        cells = sum(len(f.judging) * len(f.arms or self.arms) for f in self.families)
        return cells * self.learners * self.trials


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-").lower() or "x"


def slug(text: str) -> str:
    """A file-name form of a family name or an arm label (``SINS (paper)`` → ``sins-paper``)."""
    return _slug(text)


def _world_file(path: Path) -> LeagueWorld:
    """A world file, or a BARN Gazebo world (``.world``) imported with the challenge's
    start and goal (:func:`sins.maps.barn.import_barn`)."""
    if path.suffix.lower() in (".world", ".sdf"):
        from sins.maps.barn import import_barn

        text = world_to_yaml(import_barn(path))
        return LeagueWorld(path.stem, world_from_dict(yaml.safe_load(text), str(path),
                                                      name=path.stem), text)
    world = load_world(path)
    return LeagueWorld(world.name, world, path.read_text(encoding="utf-8"))


def _family(spec: FamilyFile, base: Path, source: str, i: int, suite: SuiteFile,
            judging: int | None, cache: Path | None) -> Family:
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
        dev = tuple(Recipe(f"{spec.name}-s{s}", generator, s) for s in spec.development)
        seeds = spec.judging[:judging] if judging else spec.judging
        recipes = tuple(Recipe(f"{spec.name}-s{s}", generator, s) for s in seeds)
    else:
        def file(entry: str) -> Path:
            return Path(entry) if Path(entry).is_absolute() else base / entry

        dev = tuple(Recipe(Path(e).stem, path=file(e)) for e in spec.development_worlds)
        files = spec.worlds[:judging] if judging else spec.worlds
        recipes = tuple(Recipe(Path(e).stem, path=file(e)) for e in files)
        for e in spec.development_worlds:
            if not file(e).exists():
                raise InputError(f"{source}: {where}: development_worlds: {file(e)}: no such "
                                 "world file")
    worlds = []
    for recipe in recipes:
        try:
            worlds.append(recipe.build(cache))
        except InputError as err:
            raise InputError(f"{source}: {where}: {err}") from None
    names = [w.name for w in worlds] + [r.name for r in dev]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"{source}: {where}: two worlds are named {twice[0]!r}")
    return Family(spec.name, dev, tuple(worlds), recipes, spec.time_limit or suite.time_limit,
                  spec.config)


def _check_budgets(headroom: HeadroomFile, source: str) -> None:
    """Each search's budget within :class:`sins.policy.search.SearchBudget`'s limits."""
    from sins.policy.search import SearchBudget

    for name in ("tuned", "policy"):
        budget = getattr(headroom, name)
        if budget is not None:
            try:
                SearchBudget(**budget.model_dump()).check(1)
            except InputError as err:
                raise InputError(f"{source}: headroom.{name}: {err}") from None


def load_suite(path: Path, quick: bool = False, cache: Path | None = None) -> Suite:
    """Read and validate a suite file, and build its judging worlds (``quick``: what its
    ``quick`` section says instead; ``cache``: a folder of worlds generated before, by
    :attr:`Recipe.key`). Every arm's configuration is checked in every family. Raises a
    one-line :class:`InputError` for anything wrong; nothing is written."""
    source = str(path)
    raw = read_yaml(path)
    spec = parse_model(SuiteFile, raw, source)
    if spec.early + spec.late > spec.trials and not quick:
        raise InputError(f"{source}: early + late ({spec.early} + {spec.late}) trials exceed "
                         f"the {spec.trials} trials of a learner")
    q = spec.quick if quick else QuickFile()
    trials = q.trials or spec.trials
    families = [
        _family(f, path.parent, source, i, spec, q.judging, cache)
        for i, f in enumerate(spec.families)
        if q.families is None or f.name in q.families
    ]
    arms = [
        Arm(a.label, {**a.config, "learner": a.learner})
        for a in spec.arms
        if q.arms is None or a.label in q.arms or a.label == spec.reference
    ]
    headroom = (q.headroom or spec.headroom) if quick else spec.headroom
    if headroom is not None:
        _check_budgets(headroom, source)
    suite = Suite(
        source=path, seed=spec.seed, trials=trials, learners=q.learners or spec.learners,
        early=min(spec.early, max(1, trials // 2)), late=min(spec.late, max(1, trials // 2)),
        reference=spec.reference, base=spec.base,
        families=tuple(replace(f, arms=tuple(arms)) for f in families),
        arms=tuple(arms), quick=quick, headroom=headroom,
    )
    for family in suite.families:
        for i, arm in enumerate(suite.arms):
            where = f"{source}: arms[{i}] ({arm.label}) in {family.name}"
            parse_model(SinsConfig, suite.config(family, arm), where)
    if suite.n_trials > MAX_LEAGUE_TRIALS:
        raise InputError(f"{source}: {suite.n_trials} trials, more than a league runs "
                         f"({MAX_LEAGUE_TRIALS})")
    return suite
