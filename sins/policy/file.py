"""The policy file: a learner found offline, as a small versioned ``.npz``.

File format (version 1) — a zip of ``.npy`` arrays, loadable with
``numpy.load(path, allow_pickle=False)``:

============  ================  ==============================================================
array         shape / dtype     meaning
============  ================  ==============================================================
``format``    () str            ``"sins-policy"``
``version``   () int64          format version (1)
``kind``      () str            ``"linear"`` (gains = σ(W·x + b) every interval: the ``policy``
                                learner) or ``"fixed"`` (W = 0, the gains σ(b) every step: the
                                ``tuned`` learner)
``weights``   (K, J) float64    W: gain k's weight of input j (``PARAM_NAMES`` × the task's
                                ``inputs``); all 0 for ``fixed``
``bias``      (K,) float64      b
``ranges``    (K, 2) float64    each gain's [low, high]: σ = 0 is low, σ = 1 high
``task``      () str            JSON: what x is — ``representation``, ``inputs`` (their names),
                                ``control_interval`` (s), ``obstacle_radius`` (m), ``params``
``training``  () str            JSON: how it was found (development worlds' names and digests,
                                seed, budget, the search's own figures, ``sins_version``)
============  ================  ==============================================================

Every number is finite and at most :data:`MAX_PARAMETER` in size. Files are written
atomically and byte-stably (fixed zip timestamps and member order: save → load → save gives
identical bytes), read without unpickling, and refused in one line when foreign, corrupt,
of another shape or of a newer version (as case libraries are, :mod:`sins.cbr.library`).
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import ValidationError

from sins import __version__
from sins.agent.contract import IntervalSpec
from sins.agent.params import PARAM_NAMES, denormalise
from sins.agent.perception import INPUT_NAMES
from sins.cbr.settings import SinsSettings
from sins.config import RangesConfig, SinsConfig, check_field
from sins.errors import InputError
from sins.fileio import atomic_write_bytes, read_regular_file
from sins.policy.linear import J, K, linear_units

POLICY_FORMAT = "sins-policy"
POLICY_VERSION = 1
KINDS: tuple[str, ...] = ("linear", "fixed")
"""``linear``: the ``policy`` learner's file; ``fixed``: the ``tuned`` learner's."""
LEARNER_OF: dict[str, str] = {"linear": "policy", "fixed": "tuned"}
"""The learner that deploys each kind of file."""
MAX_PARAMETER = 1000.0
"""Largest |W| or |b| a file holds (σ saturates long before it:
:data:`sins.policy.linear.MAX_LOGIT`)."""
MAX_POLICY_FILE_BYTES = 256 * 2**10
"""Largest policy file read (its arrays take a few hundred bytes; the rest is JSON)."""
MAX_JSON_BYTES = 128 * 2**10
"""Largest ``task`` or ``training`` member (JSON text, stored as UTF-32)."""
MEMBERS: tuple[str, ...] = (
    "format", "version", "kind", "weights", "bias", "ranges", "task", "training",
)
"""The members of a policy file, in the order they are written; anything else is refused."""
_FILENAMES = frozenset(f"{name}.npy" for name in MEMBERS)
_NPY_HEADER = 2**12


@dataclass(frozen=True)
class PolicyFile:
    """A policy found offline: normalised gains σ(W·x + b) over ``ranges``, x the inputs
    of ``task`` (see the module docstring for the fields)."""

    kind: Literal["linear", "fixed"]
    weights: NDArray[np.float64]
    """W ``(K, J)``; zeros for ``fixed``."""
    bias: NDArray[np.float64]
    """b ``(K,)``."""
    ranges: NDArray[np.float64]
    """``(K, 2)`` [low, high] of each gain."""
    task: IntervalSpec
    """What x is: the control interval (s), the representation and Obstacle-Density's radius."""
    training: dict[str, Any] = field(default_factory=dict)
    """How it was found (JSON-safe values only)."""

    @property
    def learner(self) -> str:
        """The learner that deploys it: ``policy`` (linear) or ``tuned`` (fixed)."""
        return LEARNER_OF[self.kind]

    def units(self, inputs: NDArray[np.float64]) -> NDArray[np.float64]:
        """The normalised gains ``(K,)`` for the inputs ``(J,)`` of one interval."""
        return linear_units(self.weights[None], self.bias[None], inputs[None])[0]

    def gains(self, inputs: NDArray[np.float64]) -> NDArray[np.float64]:
        """The gains ``(K,)`` in physical units for the inputs ``(J,)`` (as the vector env
        maps an action onto the ranges: :func:`sins.agent.params.denormalise`)."""
        return denormalise(self.units(inputs), self.ranges)

    def to_arrays(self) -> dict[str, NDArray[Any]]:
        """The file's members (the module docstring's table), in order."""
        task = {
            "representation": self.task.representation,
            "inputs": list(INPUT_NAMES[self.task.representation]),
            "control_interval": self.task.seconds,
            "obstacle_radius": self.task.obstacle_radius,
            "params": list(PARAM_NAMES),
        }
        training = {**self.training, "sins_version": __version__}
        return {
            "format": np.array(POLICY_FORMAT),
            "version": np.array(POLICY_VERSION, dtype=np.int64),
            "kind": np.array(self.kind),
            "weights": np.asarray(self.weights, dtype=np.float64),
            "bias": np.asarray(self.bias, dtype=np.float64),
            "ranges": np.asarray(self.ranges, dtype=np.float64),
            "task": np.array(json.dumps(task, sort_keys=True)),
            "training": np.array(json.dumps(training, sort_keys=True)),
        }


def policy_bytes(policy: PolicyFile) -> bytes:
    """The ``.npz`` bytes of ``policy``: deterministic (fixed timestamps and order)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, array in policy.to_arrays().items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            with zf.open(info, "w") as fh:
                np.lib.format.write_array(fh, np.asarray(array, order="C"), allow_pickle=False)
    return buf.getvalue()


def save_policy(policy: PolicyFile, path: Path) -> None:
    """Write ``policy`` to ``path`` atomically (temp file + rename), byte-stably. The
    policy is checked as :func:`load_policy` checks a file, first: nothing unreadable is
    ever written."""
    data = policy_bytes(policy)
    policy_from_bytes(data, Path(path))
    atomic_write_bytes(Path(path), data)


def load_policy(path: Path, kind: str | None = None) -> PolicyFile:
    """The policy file at ``path``, validated (every problem one line: an
    :class:`~sins.errors.InputError`); with ``kind``, a file of the other kind is refused,
    naming the learner that deploys it. Nothing in the file is executed."""
    data = read_regular_file(path, "a policy file (.npz)", MAX_POLICY_FILE_BYTES)
    policy = policy_from_bytes(data, Path(path))
    if kind is not None and policy.kind != kind:
        raise InputError(
            f"{path}: holds {_describe(policy.kind)}, not {_describe(kind)}; the "
            f"{policy.learner} learner deploys it (learner.kind: {policy.learner})"
        )
    return policy


def _describe(kind: str) -> str:
    return "a situation-dependent policy (linear)" if kind == "linear" else "fixed gains"


def check_ranges(policy: PolicyFile, config: SinsConfig, path: Path | str) -> None:
    """Refuse to deploy ``policy`` under a configuration whose gain ranges differ: its
    σ were found over its own ranges, and ``ranges`` bound what any learner sets."""
    wanted = config.ranges.as_array()
    if not np.array_equal(policy.ranges, wanted):
        have = {n: list(r) for n, r in zip(PARAM_NAMES, policy.ranges.tolist(), strict=True)}
        want = {n: list(r) for n, r in zip(PARAM_NAMES, wanted.tolist(), strict=True)}
        raise InputError(
            f"{path}: the policy was found with ranges {have} but the config has ranges {want}"
        )


# ---------------------------------------------------------------- reading


def policy_from_bytes(data: bytes, path: Path) -> PolicyFile:
    """The policy an ``.npz`` file's bytes ``data`` hold (``path`` names it in messages),
    every member checked."""
    arrays = _read_members(data, path)
    _check_header(arrays, path)
    kind = _text(arrays, "kind", path)
    if kind not in KINDS:
        raise InputError(f"{path}: unknown policy kind {kind[:40]!r} (the kinds: linear, fixed)")
    task = _task(arrays, path)
    weights = _numbers(arrays, "weights", (K, len(INPUT_NAMES[task.representation])), path)
    bias = _numbers(arrays, "bias", (K,), path)
    ranges = _numbers(arrays, "ranges", (K, 2), path)
    if kind == "fixed" and np.any(weights != 0.0):
        raise InputError(f"{path}: a policy of fixed gains with weights other than 0")
    try:
        RangesConfig.model_validate(
            {n: tuple(r) for n, r in zip(PARAM_NAMES, ranges.tolist(), strict=True)}
        )
    except ValidationError as err:
        first = err.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        msg = str(first["msg"]).removeprefix("Value error, ")
        raise InputError(f"{path}: 'ranges'{' ' + where if where else ''}: {msg}") from None
    training = _json(arrays, "training", path)
    if not isinstance(training, dict):
        raise InputError(f"{path}: 'training' is not a JSON object")
    return PolicyFile(kind, weights, bias, ranges, task, training)  # type: ignore[arg-type]


def _read_members(data: bytes, path: Path) -> dict[str, NDArray[Any]]:
    """Every member of the zip, each read only if its declared size is within its bound
    and loaded with ``allow_pickle=False``."""
    if not data.startswith(b"PK"):
        raise InputError(f"{path}: not a policy file (not an .npz file)")
    arrays: dict[str, NDArray[Any]] = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            names = [info.filename for info in zf.infolist()]
            if "format.npy" not in names:
                raise InputError(f"{path}: not a policy file (no 'format' array)")
            _refuse_foreign(names, path)
            for info in zf.infolist():
                name = info.filename.removesuffix(".npy")
                if name in arrays:
                    raise InputError(f"{path}: corrupt policy file (member {name!r} twice)")
                limit = MAX_JSON_BYTES if name in ("task", "training") else _NPY_HEADER + 8 * K * J
                if info.file_size > limit:
                    raise InputError(f"{path}: '{name}' holds {info.file_size} bytes, more "
                                     f"than a policy file's {limit}")
                array = np.load(io.BytesIO(zf.read(info)), allow_pickle=False)
                if array.dtype.kind not in "iufU":
                    raise InputError(f"{path}: '{name}' has dtype {array.dtype}, expected "
                                     "numbers or text")
                arrays[name] = array
    except InputError:
        raise
    except zipfile.BadZipFile as err:
        raise InputError(f"{path}: corrupt policy file ({err})") from None
    except ValueError as err:  # numpy's refusal of a pickled member, a bad .npy header
        if "pickle" in str(err):
            raise InputError(f"{path}: refused: the file holds pickled objects") from None
        raise InputError(f"{path}: corrupt policy file ({err})") from None
    except Exception as err:  # EOFError, zlib.error, …
        raise InputError(f"{path}: corrupt policy file ({type(err).__name__}: {err})") from None
    missing = [name for name in MEMBERS if name not in arrays]
    if missing:
        raise InputError(f"{path}: policy file is missing the '{missing[0]}' array")
    return arrays


def _refuse_foreign(names: list[str], path: Path) -> None:
    """A case library is named as one; any other member is refused."""
    extra = [name for name in names if name not in _FILENAMES]
    if not extra:
        return
    if "cases.npy" in names:
        raise InputError(f"{path}: is a case library, not a policy file")
    raise InputError(f"{path}: not a policy file (unexpected member {extra[0][:80]!r})")


def _check_header(arrays: dict[str, NDArray[Any]], path: Path) -> None:
    fmt = _text(arrays, "format", path)
    if fmt != POLICY_FORMAT:
        raise InputError(f"{path}: not a sins policy file (format {fmt[:80]!r})")
    version = _scalar(arrays, "version", path)
    if isinstance(version, bool) or not isinstance(version, int):
        raise InputError(f"{path}: 'version' should be an integer, got {version!r}")
    if version > POLICY_VERSION:
        raise InputError(f"{path}: policy file version {version} is newer than this sins "
                         f"supports ({POLICY_VERSION}); upgrade sins")
    if version < 1:
        raise InputError(f"{path}: invalid policy file version {version}")


def _scalar(arrays: dict[str, NDArray[Any]], name: str, path: Path) -> Any:
    value = arrays[name]
    if value.shape != ():
        raise InputError(f"{path}: '{name}' should be a scalar, has shape {value.shape}")
    return value.item()


def _text(arrays: dict[str, NDArray[Any]], name: str, path: Path) -> str:
    value = _scalar(arrays, name, path)
    if not isinstance(value, str):
        raise InputError(f"{path}: '{name}' should be text, got {value!r}")
    return value


def _json(arrays: dict[str, NDArray[Any]], name: str, path: Path) -> Any:
    try:
        return json.loads(_text(arrays, name, path))
    except (json.JSONDecodeError, RecursionError) as err:
        raise InputError(f"{path}: '{name}' is unreadable JSON ({err})") from None


def _numbers(
    arrays: dict[str, NDArray[Any]], name: str, shape: tuple[int, ...], path: Path
) -> NDArray[np.float64]:
    value = arrays[name]
    if value.dtype.kind not in "iuf":
        raise InputError(f"{path}: '{name}' should hold numbers, has dtype {value.dtype}")
    if value.shape != shape:
        raise InputError(f"{path}: '{name}' has shape {value.shape}, expected {shape} "
                         f"({_shape_words(name)})")
    out = value.astype(np.float64)
    if not np.all(np.isfinite(out)):
        raise InputError(f"{path}: '{name}' holds non-finite values")
    if name != "ranges" and np.abs(out).max() > MAX_PARAMETER:
        raise InputError(f"{path}: '{name}' holds values beyond ±{MAX_PARAMETER:g}")
    return out


def _shape_words(name: str) -> str:
    return {"weights": "gains × inputs", "bias": "one per gain",
            "ranges": "[low, high] per gain"}[name]


def _task(arrays: dict[str, NDArray[Any]], path: Path) -> IntervalSpec:
    """The task a file's ``task`` member describes, checked against what this sins
    perceives (the inputs and gains by name, in order) and SINS' settings' limits."""
    task = _json(arrays, "task", path)
    if not isinstance(task, dict):
        raise InputError(f"{path}: 'task' is not a JSON object")
    representation = task.get("representation")
    if representation not in INPUT_NAMES:
        raise InputError(f"{path}: task: unknown representation {str(representation)[:40]!r}")
    if task.get("inputs") != list(INPUT_NAMES[representation]):
        raise InputError(f"{path}: task: inputs {task.get('inputs')!r}, expected "
                         f"{list(INPUT_NAMES[representation])}")
    if task.get("params") != list(PARAM_NAMES):
        raise InputError(f"{path}: task: gains {task.get('params')!r}, expected "
                         f"{list(PARAM_NAMES)}")
    seconds, radius = task.get("control_interval"), task.get("obstacle_radius")
    for key, value, setting in (
        ("control_interval", seconds, "control_interval"),
        ("obstacle_radius", radius, "obstacle_density_radius"),
    ):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
            value
        ):
            raise InputError(f"{path}: task: {key} should be a finite number, got {value!r}")
        check_field(SinsSettings, setting, value, f"{path}: task: {key}")
    return IntervalSpec(float(seconds), representation, float(radius))  # type: ignore[arg-type]
