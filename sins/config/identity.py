"""What a configuration is, as data: canonical JSON, its digest and its YAML file.

The identity of a configuration is every field of it (:meth:`SinsConfig.model_dump`
in JSON form), written canonically: equal configurations give equal digests and equal
sweep seeds, and any changed value changes them. A key added with a new version changes
every identity once, at that version's boundary; a key added within a version (the
sensor and drive models of version 4, SINS' ``momentum``: :data:`LATER_KEYS`) is left
out while it holds its default, which leaves what it adds to out of every configuration
that was already there:
their digests, their sweeps' seeds and every number published from them stay.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import yaml

from sins.config.schema import SinsConfig


def canonical_json(data: Any) -> str:
    """JSON with sorted keys and no whitespace: equal data ⇒ equal text (the basis of every
    digest: configurations, sweep cells, grids)."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)


LATER_KEYS = (
    "robot.odometry_scale_sd",
    "robot.odometry_heading_sd",
    "robot.wheel_slip",
    "robot.drive",
    "robot.wheelbase",
    "robot.wheel_speed",
    "robot.sonar.noise_range",
    "robot.sonar.beam_width",
    "robot.sonar.beam_rays",
    "robot.sonar.critical_angle",
    "robot.sonar.dropout",
    "robot.sonar.blanking",
    "robot.sonar.sweep_steps",
    "learner.momentum",
    "learner.momentum_sum",
)
"""Keys added within configuration version 4: part of an identity only when set away
from their defaults (a learner's key only where the learner has it)."""


def identity_dump(config: SinsConfig) -> dict[str, Any]:
    """``config`` as the JSON data its identity is computed from (config digests, sweep
    cell and grid identities): every field, the learner's as its settings' ``identity()``
    gives them (a file a setting names by its content), but :data:`LATER_KEYS` at their
    defaults."""
    data: dict[str, Any] = config.model_dump(mode="json")
    data["learner"] = config.learner.identity()
    for path in LATER_KEYS:
        *parents, leaf = path.split(".")
        here, default = data, _DEFAULTS
        for part in parents:
            here, default = here[part], default[part]
        if leaf in here and here[leaf] == default[leaf]:
            del here[leaf]
    return data


_DEFAULTS: dict[str, Any] = SinsConfig().model_dump(mode="json")


def config_digest(config: SinsConfig) -> str:
    """A short fingerprint of everything in ``config``: the first 12 hex digits of the
    SHA-256 of the canonical JSON (sorted keys, no whitespace) of
    :func:`identity_dump`. Equal configurations give equal digests; any changed value
    changes it (with overwhelming probability)."""
    text = canonical_json(identity_dump(config))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def config_yaml(config: SinsConfig, note: str = "") -> str:
    """``config`` as a YAML file that :func:`sins.config.load_config` reads back to an
    equal configuration (every field written, in declaration order; same digest), after
    a comment line with its digest and ``note``."""
    head = f"# sins configuration, config_digest {config_digest(config)}\n"
    if note:
        head += "".join(f"# {line}\n" for line in note.splitlines())
    return head + yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False)
