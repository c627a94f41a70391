"""Who sets the navigator's gains: one place that builds the tuner a configuration asks for.

* ``cbr.enabled: false`` — nobody: the fixed navigator at ``params``
  (:class:`~sins.agent.trial.StaticTuner`, ``mode`` ``static``);
* ``tuner: sins`` (the default) — SINS, continuous case-based reasoning
  (:class:`~sins.cbr.tuner.SinsTuner`, ``mode`` ``learning``), optionally from a library;
* ``tuner: momentum`` — Learning Momentum (:class:`~sins.momentum.MomentumTuner`,
  ``mode`` ``momentum``), which keeps no library.

``sins run``, sweeps, the Python API, the Gym policy and the robot session all build
their tuner here, so a new tuner is one branch of :func:`make_tuner`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from sins.agent.trial import Tuner
from sins.agent.trials import static_tuner
from sins.config import SinsConfig
from sins.errors import InputError, param

if TYPE_CHECKING:
    from sins.cbr.library import CaseLibrary

TunerKind = Literal["static", "sins", "momentum"]

MODES: dict[str, str] = {"static": "static", "sins": "learning", "momentum": "momentum"}
"""The ``trials.csv`` ``mode`` of each kind of tuner."""

LABELS: dict[str, str] = {
    "static": "the fixed navigator (cbr.enabled: false)",
    "sins": "SINS",
    "momentum": "Learning Momentum (tuner: momentum)",
}


def tuner_kind(config: SinsConfig) -> TunerKind:
    """``static`` when ``cbr.enabled`` is false, else ``config.tuner``."""
    if not config.cbr.enabled:
        return "static"
    return config.tuner


def tuner_mode(config: SinsConfig) -> str:
    """The ``mode`` column of the trials of the tuner ``config`` asks for."""
    return MODES[tuner_kind(config)]


def check_library_use(kind: TunerKind) -> None:
    """Refuse a case library for a tuner that keeps none (one line naming the parameter)."""
    if kind != "sins":
        raise InputError(
            f"{LABELS[kind]} neither loads nor saves a case library: drop {param('library')}"
        )


def make_tuner(config: SinsConfig, library: CaseLibrary | None = None) -> Tuner:
    """A fresh tuner of the kind ``config`` asks for (:func:`tuner_kind`); SINS starts
    from ``library`` (learnt in place) when given, else from an empty one. A library for
    another kind of tuner is refused (:func:`check_library_use`)."""
    kind = tuner_kind(config)
    if library is not None:
        check_library_use(kind)
    if kind == "static":
        return static_tuner(config)
    if kind == "momentum":
        from sins.momentum.tuner import MomentumTuner

        return MomentumTuner(config)
    from sins.cbr.tuner import SinsTuner

    return SinsTuner(config, library)
