"""Who sets the navigator's gains: the learner contract and the one registry of learners.

* :class:`~sins.agent.contract.Learner` — the contract (begin a trial, receive finished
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
the API, the Gym policy and the robot then know it. A learner in another package is
registered by an entry point in the group ``sins.learners`` naming its
:class:`LearnerEntry` (``clutter = "mypkg.clutter:ENTRY"``), loaded with the registry.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sins.agent.contract import IntervalSpec, Learner, PersistentLearner
from sins.config.base import LearnerSettings
from sins.config.registry import (
    BUILTIN,
    DEFAULT_KIND,
    PLUGIN_GROUP,
    LearnerEntry,
    entries,
    entry,
    learner_kinds,
    parse_settings,
    register,
    unknown_learner,
    unregister,
)
from sins.errors import InputError

if TYPE_CHECKING:
    from sins.config.schema import SinsConfig

__all__ = [
    "BUILTIN",
    "DEFAULT_KIND",
    "PLUGIN_GROUP",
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
    "unknown_learner",
    "unregister",
    "with_learner",
]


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
