"""The registry of learners a configuration may name (``learner.kind``).

Entries name their code as ``"module:attribute"`` strings, imported when first needed
(Gymnasium's registry does the same for environments): reading a configuration imports
no learner, and this module imports none at all. :mod:`sins.learners` is its public face
(with :func:`~sins.learners.make_learner`); the learners sins ships are registered here,
those of other packages come in by the entry-point group :data:`PLUGIN_GROUP`.
"""

from __future__ import annotations

import difflib
import functools
import importlib
import logging
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from sins.config.base import LearnerSettings
from sins.errors import InputError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LearnerEntry:
    """One registered learner.

    ``learner``, ``state`` (and ``settings``, for the learners sins ships) name their
    code as ``"module:attribute"`` so that the registry, read by every configuration,
    imports no learner."""

    kind: str
    """The name: ``learner.kind``, ``--learner``, ``trials.csv``'s ``mode``."""
    settings: type[LearnerSettings] | str
    """Its settings model (``kind`` is a ``Literal`` of the name, with it as default), or
    ``"module:Class"`` naming it (imported when first needed: :attr:`settings_model`)."""
    learner: str
    """``"module:Class"``: built as ``Class(config)``, or ``Class(config, state)``."""
    label: str
    """How messages name it (``"SINS"``, ``"fixed gains"``)."""
    state: str | None = None
    """``"module:function"`` reading a saved state, ``function(path, config)`` (a
    :class:`~sins.errors.InputError` for a bad file); ``None``: it keeps none between
    invocations (``--library`` is refused)."""
    restore: str | None = None
    """``"module:function"`` reading the state from what the learner's ``snapshot()``
    returned, ``function(data, config, name)`` (a sweep's checkpoint; ``name`` names it in
    messages); required with :attr:`state`."""
    learns: bool = True
    """Whether it carries anything from one trial to the next (``False``: each trial
    depends on its seed alone, so an interrupted run continues without a saved state)."""

    @property
    def settings_model(self) -> type[LearnerSettings]:
        """Its settings model (imported now, when :attr:`settings` names it)."""
        return _settings_model(self.settings, self.kind)

    def defaults(self) -> LearnerSettings:
        """Its settings, every key at its default."""
        return self.settings_model.model_validate({"kind": self.kind})

    def load_class(self) -> Any:
        """The learner's class (imported now): a :class:`sins.learners.Learner`."""
        return _attribute(self.learner)

    def load_state(self, path: Path, config: Any) -> Any:
        """The state saved at ``path``, for the run configuration ``config``."""
        if self.state is None:
            raise InputError(f"{self.label} keeps no state between runs")
        return _attribute(self.state)(path, config)

    def restore_state(self, data: bytes, config: Any, name: str) -> Any:
        """The state a ``snapshot()`` of this learner returned, for ``config``."""
        if self.restore is None:
            raise InputError(f"{self.label} keeps no state between runs")
        return _attribute(self.restore)(data, config, name)

    @property
    def persists(self) -> bool:
        """Whether its state can be saved and continued (``--library``)."""
        return self.state is not None


def _attribute(spec: str) -> Any:
    module, _, name = spec.partition(":")
    return getattr(importlib.import_module(module), name)


@functools.cache
def _settings_model(settings: type[LearnerSettings] | str, kind: str) -> type[LearnerSettings]:
    model = _attribute(settings) if isinstance(settings, str) else settings
    if not (isinstance(model, type) and issubclass(model, LearnerSettings)):
        raise TypeError(f"{settings!r} is not a LearnerSettings model")
    default = model.model_fields["kind"].default
    if default != kind:
        raise ValueError(f"{model.__name__}.kind defaults to {default!r}, not {kind!r}")
    return model


_REGISTRY: dict[str, LearnerEntry] = {}


def register(new: LearnerEntry) -> None:
    """Make a learner known by its ``kind``. Its settings' ``kind`` must default to it
    (checked now for a model, when first imported for a name); registering another
    learner under a taken name is refused (the same entry again is a no-op)."""
    if not isinstance(new.settings, str):
        _settings_model(new.settings, new.kind)
    if (new.state is None) != (new.restore is None):
        raise ValueError(f"learner {new.kind!r}: give both state and restore, or neither")
    held = _REGISTRY.get(new.kind)
    if held is not None and held != new:
        raise ValueError(f"a learner {new.kind!r} is registered already ({held.learner})")
    _REGISTRY[new.kind] = new


def unregister(kind: str) -> None:
    """Forget the learner ``kind`` (a registration for a session, a test's); the learners
    sins ships cannot be unregistered."""
    if kind in BUILTIN:
        raise ValueError(f"{kind!r} ships with sins and cannot be unregistered")
    _REGISTRY.pop(kind, None)


def entries() -> Mapping[str, LearnerEntry]:
    """Every registered learner, by kind, in registration order."""
    _load_plugins()
    return dict(_REGISTRY)


def learner_kinds() -> tuple[str, ...]:
    """The registered names, in registration order (``sins, momentum, fixed``, …)."""
    _load_plugins()
    return tuple(_REGISTRY)


def entry(kind: str) -> LearnerEntry:
    """The learner registered as ``kind``; an unknown name is a one-line
    :class:`~sins.errors.InputError` with the known ones and a "did you mean"."""
    _load_plugins()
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
        if not isinstance(value, entry(value.kind).settings_model):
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
    _load_plugins()
    found = _REGISTRY.get(kind) if isinstance(kind, str) else None
    if found is None:
        raise ValueError(f"learner.kind: {unknown_learner(kind)}")
    try:
        return found.settings_model.model_validate(value)
    except ValidationError as err:
        raise ValueError(_settings_error(err, found)) from None


def _settings_error(err: ValidationError, found: LearnerEntry) -> str:
    """One line for the first problem in ``found``'s settings (an unknown key first)."""
    errors = err.errors()
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    key = ".".join(str(p) for p in first["loc"])
    if first["type"] == "extra_forbidden":
        owners = [e.kind for e in _REGISTRY.values() if key in e.settings_model.model_fields]
        own = [f for f in found.settings_model.model_fields if f != "kind"]
        if owners:
            return (
                f"learner.{key}: a setting of {', '.join(owners)}, not of {found.kind}: drop "
                f"it, or set learner.kind: {owners[0]} (the {found.kind} learner's settings: "
                f"{', '.join(own) or 'none'})"
            )
        from sins.config.versions import removed_hint

        removed = removed_hint(f"learner.{key}")
        if removed is not None:
            return f"unknown key 'learner.{key}': {removed}"
        close = difflib.get_close_matches(key, own, n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"the {found.kind} learner's settings: "
        hint += "" if close else (", ".join(own) or "none")
        return f"unknown key 'learner.{key}' ({hint})"
    msg = str(first["msg"]).removeprefix("Value error, ")
    return f"learner.{key}: {msg}" if key else f"learner: {msg}"


DEFAULT_KIND = "sins"
"""The learner of a configuration that names none."""

BUILTIN = frozenset({"sins", "momentum", "fixed", "tpe", "cmaes", "tuned", "policy"})
"""The learners sins ships."""


def _register_builtins() -> None:
    register(
        LearnerEntry(
            "sins",
            "sins.cbr.settings:SinsSettings",
            "sins.cbr.learner:SinsLearner",
            "SINS",
            state="sins.cbr.library:load_for",
            restore="sins.cbr.library:library_from_snapshot",
        )
    )
    register(
        LearnerEntry(
            "momentum",
            "sins.momentum.settings:MomentumSettings",
            "sins.momentum.learner:MomentumLearner",
            "Learning Momentum",
        )
    )
    register(
        LearnerEntry(
            "fixed",
            "sins.learners.fixed:FixedSettings",
            "sins.learners.fixed:FixedGains",
            "fixed gains",
            learns=False,
        )
    )
    for kind, label in (("tpe", "TPE"), ("cmaes", "CMA-ES")):
        register(
            LearnerEntry(
                kind,
                f"sins.tuners.settings:{kind.capitalize()}Settings",
                f"sins.tuners.learner:{kind.capitalize()}Tuner",
                label,
                state="sins.tuners.learner:load_for",
                restore="sins.tuners.learner:restore",
            )
        )
    register(
        LearnerEntry(
            "tuned",
            "sins.policy.settings:TunedSettings",
            "sins.policy.learner:TunedGains",
            "tuned fixed gains",
            learns=False,
        )
    )
    register(
        LearnerEntry(
            "policy",
            "sins.policy.settings:PolicySettings",
            "sins.policy.learner:PolicyLearner",
            "the trained policy",
            learns=False,
        )
    )


PLUGIN_GROUP = "sins.learners"
"""The entry-point group of learners from other packages (each names a LearnerEntry)."""


_plugins_loaded = False
_plugins_lock = threading.RLock()


def _load_plugins() -> None:
    """Register the plugins' learners once, at the first look-up (not at import: a plugin
    imports sins). Other threads looking up meanwhile wait for it; a plugin that looks up
    while it is being imported sees the learners registered so far."""
    global _plugins_loaded
    with _plugins_lock:
        if _plugins_loaded:
            return
        _plugins_loaded = True
        _register_plugins()


def _register_plugins() -> None:
    """Register the learners other installed packages declare (a broken one is logged and
    left out: it must not stop sins)."""
    from importlib.metadata import entry_points

    for point in entry_points(group=PLUGIN_GROUP):
        try:
            found = point.load()
            if not isinstance(found, LearnerEntry):
                raise TypeError(f"{point.value} is a {type(found).__name__}, not a LearnerEntry")
            register(found)
        except Exception as err:  # a plugin's failure is its own
            log.warning("learner plugin %r left out: %s", point.name, err)


_register_builtins()
