"""Who sets the navigator's gains: the learner contract and the one registry of learners.

* :class:`~sins.agent.learner.Learner` — the contract (begin a trial, receive finished
  control intervals and return gains, end the trial); the trial loop does the interval
  bookkeeping (:mod:`sins.agent.intervals`);
* :func:`register`, :func:`entry`, :func:`entries`, :func:`learner_kinds` — the registry;
* :func:`make_learner` — the learner a configuration names (``learner.kind``);
* :func:`with_learner` — a configuration with another learner.

The registered learners (``learner.kind``; ``trials.csv``'s ``mode``):

* ``sins`` — continuous case-based reasoning (paper 4; :mod:`sins.cbr`), the default;
  its case library persists (``--library``);
* ``momentum`` — Learning Momentum (:mod:`sins.momentum`);
* ``fixed`` — fixed gains at ``params``: the non-learning navigator
  (:mod:`sins.learners.fixed`).

Adding a learner is one module (its settings model and its class) and one
:func:`register` call (docs/api.md, *Writing a learner*); ``sins run --learner``, sweeps,
the API, the Gym policy and the robot then know it.
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

from sins.agent.learner import IntervalSpec, Learner, PersistentLearner
from sins.config.base import LearnerSettings
from sins.errors import InputError

if TYPE_CHECKING:
    from sins.config.schema import SinsConfig

__all__ = [
    "IntervalSpec",
    "Learner",
    "LearnerEntry",
    "LearnerSettings",
    "PersistentLearner",
    "entries",
    "entry",
    "learner_kinds",
    "make_learner",
    "parse_settings",
    "register",
    "with_learner",
]


@dataclass(frozen=True)
class LearnerEntry:
    """One registered learner.

    ``learner`` and ``state`` name their code as ``"module:attribute"`` so that the
    registry (read by every configuration) imports no learner's implementation."""

    kind: str
    """The name: ``learner.kind``, ``--learner``, ``trials.csv``'s ``mode``."""
    settings: type[LearnerSettings]
    """Its settings model (``kind`` is a ``Literal`` of the name, with it as default)."""
    learner: str
    """``"module:Class"``: built as ``Class(config)``, or ``Class(config, state)``."""
    label: str
    """How messages name it (``"SINS"``, ``"fixed gains"``)."""
    state: str | None = None
    """``"module:function"`` reading a saved state, ``function(path, config)`` (a
    :class:`~sins.errors.InputError` for a bad file); ``None``: it keeps none between
    invocations (``--library`` is refused)."""
    learns: bool = True
    """Whether it carries anything from one trial to the next (``False``: each trial
    depends on its seed alone, so an interrupted run continues without a saved state)."""

    def defaults(self) -> LearnerSettings:
        """Its settings, every key at its default."""
        return self.settings.model_validate({"kind": self.kind})

    def load_class(self) -> type[Learner]:
        """The learner's class (imported now)."""
        cls: type[Learner] = _attribute(self.learner)
        return cls

    def load_state(self, path: Path, config: SinsConfig) -> Any:
        """The state saved at ``path``, for ``config``."""
        if self.state is None:
            raise InputError(f"{self.label} keeps no state between runs")
        return _attribute(self.state)(path, config)

    @property
    def persists(self) -> bool:
        """Whether its state can be saved and continued (``--library``)."""
        return self.state is not None


def _attribute(spec: str) -> Any:
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)


_REGISTRY: dict[str, LearnerEntry] = {}


def register(new: LearnerEntry) -> None:
    """Make a learner known by its ``kind``. Its settings' ``kind`` must default to it;
    registering another learner under a taken name is refused (the same entry again is
    a no-op)."""
    default = new.settings.model_fields["kind"].default
    if default != new.kind:
        raise ValueError(f"{new.settings.__name__}.kind defaults to {default!r}, not {new.kind!r}")
    held = _REGISTRY.get(new.kind)
    if held is not None and held != new:
        raise ValueError(f"a learner {new.kind!r} is registered already ({held.learner})")
    _REGISTRY[new.kind] = new


def entries() -> Mapping[str, LearnerEntry]:
    """Every registered learner, by kind, in registration order."""
    return dict(_REGISTRY)


def learner_kinds() -> tuple[str, ...]:
    """The registered names, in registration order (``sins, momentum, fixed``, …)."""
    return tuple(_REGISTRY)


def entry(kind: str) -> LearnerEntry:
    """The learner registered as ``kind``; an unknown name is a one-line
    :class:`~sins.errors.InputError` with the known ones and a "did you mean"."""
    found = _REGISTRY.get(kind) if isinstance(kind, str) else None
    if found is None:
        raise InputError(unknown_learner(kind))
    return found


def unknown_learner(kind: object) -> str:
    """The message for an unknown learner name."""
    known = list(_REGISTRY)
    close = difflib.get_close_matches(kind, known, n=1) if isinstance(kind, str) else []
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return f"unknown learner {kind!r}{hint}; the learners are {', '.join(_REGISTRY)}"


def parse_settings(value: Any) -> LearnerSettings:
    """A ``learner:`` section (a mapping, a learner's name for its defaults, or settings
    already built) as the settings of the learner its ``kind`` names (``sins`` when it
    names none). Raises ``ValueError``
    with one line: an unknown learner, or a key of another learner (naming it), or a bad
    value (``learner.KEY: …``)."""
    if isinstance(value, LearnerSettings):
        entry(value.kind)  # an unregistered settings class is refused
        if not isinstance(value, entry(value.kind).settings):
            raise ValueError(f"learner: settings of type {type(value).__name__} for {value.kind!r}")
        return value
    if value is None:
        value = {}
    if isinstance(value, str):  # `learner: fixed`: the learner with its defaults
        value = {"kind": value}
    if not isinstance(value, dict):
        raise ValueError(
            f"expected a learner's name ({' | '.join(_REGISTRY)}) or a mapping of its kind "
            f"and settings, got {type(value).__name__}"
        )
    kind = value.get("kind", DEFAULT_KIND)
    found = _REGISTRY.get(kind) if isinstance(kind, str) else None
    if found is None:
        raise ValueError(f"learner.kind: {unknown_learner(kind)}")
    try:
        return found.settings.model_validate(value)
    except ValidationError as err:
        raise ValueError(_settings_error(err, found)) from None


def _settings_error(err: ValidationError, found: LearnerEntry) -> str:
    """One line for the first problem in ``found``'s settings (an unknown key first)."""
    errors = err.errors()
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    key = ".".join(str(p) for p in first["loc"])
    if first["type"] == "extra_forbidden":
        owners = [e.kind for e in _REGISTRY.values() if key in e.settings.model_fields]
        own = [f for f in found.settings.model_fields if f != "kind"]
        if owners:
            return (
                f"learner.{key}: a setting of {', '.join(owners)}, not of {found.kind} "
                f"({found.kind}'s settings: {', '.join(own) or 'none'})"
            )
        close = difflib.get_close_matches(key, own, n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"{found.kind}'s settings: "
        hint += "" if close else (", ".join(own) or "none")
        return f"learner.{key}: unknown key ({hint})"
    msg = str(first["msg"]).removeprefix("Value error, ")
    return f"learner.{key}: {msg}" if key else f"learner: {msg}"


def make_learner(config: SinsConfig, state: Any = None) -> Learner:
    """A new learner of the kind ``config.learner`` names, built from ``config``, and
    from ``state`` (what :meth:`LearnerEntry.load_state` read) when given."""
    found = entry(config.learner.kind)
    cls: Any = found.load_class()
    if state is None:
        learner: Learner = cls(config)
    elif not found.persists:
        raise InputError(f"{found.label} keeps no state between runs")
    else:
        learner = cls(config, state)
    return learner


def with_learner(config: SinsConfig, kind: str) -> SinsConfig:
    """``config`` with the learner ``kind``: unchanged when it already has it, else with
    that learner's default settings (another learner's settings are not its)."""
    if config.learner.kind == kind:
        return config
    return config.model_copy(update={"learner": entry(kind).defaults()})


DEFAULT_KIND = "sins"
"""The learner of a configuration that names none."""


def _register_builtins() -> None:
    from sins.cbr.settings import SinsSettings
    from sins.learners.fixed import FixedSettings
    from sins.momentum.settings import MomentumSettings

    register(
        LearnerEntry(
            "sins",
            SinsSettings,
            "sins.cbr.learner:SinsLearner",
            "SINS",
            state="sins.cbr.library:load_for",
        )
    )
    register(
        LearnerEntry("momentum", MomentumSettings, "sins.momentum.learner:MomentumLearner",
                     "Learning Momentum")
    )
    register(
        LearnerEntry(
            "fixed", FixedSettings, "sins.learners.fixed:FixedGains", "fixed gains", learns=False
        )
    )


_register_builtins()
