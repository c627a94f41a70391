"""The case library: cases, their statistics, and the versioned ``.npz`` file format.

In memory, arrays are allocated at capacity (``max_cases``) so learning never
reallocates; on disk only the ``n_cases`` used rows are stored.

File format (version 2) — a zip of ``.npy`` arrays, loadable with
``numpy.load(path, allow_pickle=False)``:

=================  ===========================  =========================================
array              shape / dtype                meaning
=================  ===========================  =========================================
``format``         () str                       ``"sins-library"``
``version``        () int64                     format version (2)
``meta``           () str                       JSON: the config that shaped the library
                                                (max_cases, max_case_size, representation,
                                                input and parameter names, parameter
                                                ranges, reward bins) and ``sins`` version
``experience``     () int64                     trials of experience the library holds
``cases``          (n, S, D) float64            associations, forward time, normalised
``lengths``        (n,) int64                   associations used in each case
``match_used``     (n,) int64                   times retrieved as the best case
``match_mean``     (n,) float64                 mean similarity of those matches
``match_var``      (n,) float64                 their variance
``pred_used``      (n,) int64                   predictions judged (for extension)
``pred_mean``      (n,) float64                 mean predictive similarity
``pred_var``       (n,) float64                 its variance
``rewards``        (n, P, K, bins) float64      expected reward of each parameter bin, per
                                                case (P = 1, ``reward_scope: case``) or
                                                per case position (P = S, ``position``)
``dead_ends_place``  () str                     JSON: where the dead ends below are (the
                                                world's digest, the avoid-past memory's
                                                cell and side); ``""``: none (version 2)
``dead_ends_origin`` (0,) or (2,) float64       the memory grid's corner (odometry, m)
``dead_ends_cells``  (m, 2) int16               row and column of each cell kept
``dead_ends_time``   (m,) float32               seconds kept in each
=================  ===========================  =========================================

The ``dead_ends_*`` members are what a learner's avoid-past memory keeps between trials
(``navigator.avoid_past.keep: dead-ends``; :class:`sins.agent.avoid_past.DeadEnds`), so that a
run continued from the library continues them too. They are of one world: a library
used in another starts that world's afresh (:meth:`CaseLibrary.dead_ends_at`).

Files are written byte-stably (fixed zip timestamps, fixed array order): save → load →
save gives identical bytes. Older versions are upgraded on load by the functions in
``MIGRATIONS`` (version ``v`` → ``v + 1``); a newer version is refused.
"""

from __future__ import annotations

import functools
import io
import json
import math
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import ValidationError

from sins import __version__
from sins.agent.avoid_past import DeadEnds
from sins.agent.params import PARAM_NAMES
from sins.agent.perception import INPUT_NAMES, J
from sins.cbr.settings import SinsSettings
from sins.config import (
    MAX_LIBRARY_MEMORY,
    MAX_PAST_CELLS,
    RangesConfig,
    SinsConfig,
    format_validation_error,
)
from sins.errors import InputError, param
from sins.fileio import atomic_write_bytes, check_regular_file, npz_bytes

LIBRARY_FORMAT = "sins-library"
LIBRARY_VERSION = 2
K = len(PARAM_NAMES)
D = J + K

ARRAYS: tuple[str, ...] = (
    "cases",
    "lengths",
    "match_used",
    "match_mean",
    "match_var",
    "pred_used",
    "pred_mean",
    "pred_var",
    "rewards",
)

Migration = Callable[[dict[str, Any]], dict[str, Any]]
DEAD_END_ARRAYS: tuple[str, ...] = ("dead_ends_origin", "dead_ends_cells", "dead_ends_time")
"""The array members of a library's dead ends (version 2)."""


def _no_dead_ends(arrays: dict[str, Any]) -> dict[str, Any]:
    """Version 1 → 2: the dead ends, none."""
    return {**arrays, **_dead_end_arrays("", DeadEnds())}


MIGRATIONS: dict[int, Migration] = {1: _no_dead_ends}
"""``MIGRATIONS[v]`` turns the arrays of a version-``v`` file into version ``v + 1``
(a test loads a file of every older version written by the code of its time)."""


@dataclass(frozen=True)
class LibraryShape:
    """What shapes a library; it must match the run's configuration to be reused."""

    max_cases: int
    max_case_size: int
    representation: str
    reward_bins: int
    reward_scope: str
    ranges: tuple[tuple[float, float], ...]

    @classmethod
    def from_config(cls, settings: SinsSettings, ranges: RangesConfig) -> LibraryShape:
        """The shape a SINS learner with ``settings`` and ``ranges`` builds (one reward
        table per case: ``reward_scope`` ``case``, the only one since configuration
        version 4; files keep the field)."""
        return cls(
            max_cases=settings.max_cases,
            max_case_size=settings.max_case_size,
            representation=settings.representation,
            reward_bins=settings.reward_bins,
            reward_scope="case",
            ranges=tuple(tuple(float(v) for v in getattr(ranges, n)) for n in PARAM_NAMES),  # type: ignore[misc]
        )

    @property
    def reward_positions(self) -> int:
        """P: how many reward tables a case has (1, or one per position)."""
        return self.max_case_size if self.reward_scope == "position" else 1

    def meta(self) -> dict[str, Any]:
        return {
            "max_cases": self.max_cases,
            "max_case_size": self.max_case_size,
            "representation": self.representation,
            "reward_bins": self.reward_bins,
            "reward_scope": self.reward_scope,
            "inputs": list(INPUT_NAMES[self.representation]),
            "params": list(PARAM_NAMES),
            "ranges": {n: list(r) for n, r in zip(PARAM_NAMES, self.ranges, strict=True)},
        }


class CaseLibrary:
    """Cases and their statistics, allocated at capacity.

    Attributes (``C = max_cases``, ``S = max_case_size``, ``D = 8``, ``K = 4``):
        cases: ``(C, S, D)``; case ``n`` is ``cases[n, :lengths[n]]``, oldest first.
        lengths: ``(C,)``. match_used / match_mean / match_var: retrieval statistics.
        pred_used / pred_mean / pred_var: predictive-similarity statistics.
        rewards: ``(C, P, K, bins)`` expected reward per case (or position), parameter
            and bin.
        n_cases: cases in use; experience: trials of experience held.
    """

    def __init__(self, shape: LibraryShape, reward_prior: float = 0.5) -> None:
        self.shape = shape
        c, s, b = shape.max_cases, shape.max_case_size, shape.reward_bins
        self.reward_prior = reward_prior
        self.cases = np.zeros((c, s, D))
        self.lengths = np.zeros(c, dtype=np.int64)
        self.match_used = np.zeros(c, dtype=np.int64)
        self.match_mean = np.zeros(c)
        self.match_var = np.zeros(c)
        self.pred_used = np.zeros(c, dtype=np.int64)
        self.pred_mean = np.zeros(c)
        self.pred_var = np.zeros(c)
        self.rewards = np.full((c, shape.reward_positions, K, b), reward_prior)
        self.n_cases = 0
        self.experience = 0
        self.dead_ends = DeadEnds()
        """What the learner's avoid-past memory keeps between trials (module docstring)."""
        self.dead_ends_place = ""
        """Where :attr:`dead_ends` are (:func:`sins.agent.trials.dead_end_place`; ``""``: none)."""

    @classmethod
    def empty(cls, config: SinsConfig) -> CaseLibrary:
        """An empty library for the SINS learner of ``config`` (``config.learner``'s
        shape and reward prior; another learner's configuration: SINS' defaults)."""
        settings = _sins_settings(config)
        return cls(LibraryShape.from_config(settings, config.ranges), settings.reward_prior)

    @classmethod
    def load(cls, path: str | Path, config: SinsConfig | None = None) -> CaseLibrary:
        """Load and validate a library file, as ``sins run --library`` does; with
        ``config``, a library shaped otherwise than its SINS learner builds is refused
        (one line naming the setting). Pickled objects are refused; nothing in the file
        is executed."""
        if config is None:
            return load_library(Path(path), reward_prior=SinsSettings().reward_prior)
        return load_for(Path(path), config)

    def save(self, path: str | Path) -> None:
        """Write the library to ``path`` atomically (temp file + rename), byte-stably:
        save → load → save gives identical bytes."""
        save_library(self, Path(path))

    def check_shape(self, wanted: LibraryShape) -> None:
        """Refuse to be used where ``wanted`` is the shape (one line naming what differs)."""
        if self.shape.reward_scope == "position" != wanted.reward_scope:
            raise InputError(f"the case library {POSITION_TABLES}; start a new one")
        for name in ("representation", "max_cases", "max_case_size", "reward_bins",
                     "reward_scope", "ranges"):
            have, want = getattr(self.shape, name), getattr(wanted, name)
            if have != want:
                raise InputError(
                    f"the case library was built with {name}={have!r} but the config has "
                    f"{name}={want!r}"
                )

    def dead_ends_at(self, place: str) -> DeadEnds:
        """The dead ends of ``place`` (:func:`sins.agent.trials.dead_end_place`): those held if
        they are of ``place``, else new empty ones, which replace them."""
        if place != self.dead_ends_place:
            self.dead_ends, self.dead_ends_place = DeadEnds(), place
        return self.dead_ends

    @property
    def full(self) -> bool:
        """Whether the library holds ``max_cases`` cases (no case can be created)."""
        return self.n_cases >= self.shape.max_cases

    @property
    def mean_length(self) -> float:
        """Mean number of associations per case (0 for an empty library)."""
        return float(self.lengths[: self.n_cases].mean()) if self.n_cases else 0.0

    def add_case(self, associations: NDArray[np.float64]) -> int:
        """Append a case ``(l, D)``; returns its index. The caller checks ``full``."""
        n = self.n_cases
        length = associations.shape[0]
        self.cases[n, :length] = associations
        self.cases[n, length:] = 0.0
        self.lengths[n] = length
        self.match_used[n] = 0
        self.match_mean[n] = self.match_var[n] = 0.0
        self.pred_used[n] = 0
        self.pred_mean[n] = self.pred_var[n] = 0.0
        self.rewards[n] = self.reward_prior
        self.n_cases += 1
        return n

    # ------------------------------------------------------------- persistence

    def to_arrays(self, copy: bool = True) -> dict[str, NDArray[Any]]:
        """The library as the named arrays of its ``.npz`` file (the module docstring's
        table), the cases in use only: copies, or with ``copy=False`` views of the
        library's own arrays where they can be (to be read before it learns again)."""
        n = self.n_cases

        def rows(a: NDArray[Any]) -> NDArray[Any]:
            return a[:n].copy() if copy else a[:n]

        return {
            "format": np.array(LIBRARY_FORMAT),
            "version": np.array(LIBRARY_VERSION, dtype=np.int64),
            "meta": np.array(_meta_json(self.shape)),
            "experience": np.array(self.experience, dtype=np.int64),
            "cases": rows(self.cases),
            "lengths": rows(self.lengths),
            "match_used": rows(self.match_used),
            "match_mean": rows(self.match_mean),
            "match_var": rows(self.match_var),
            "pred_used": rows(self.pred_used),
            "pred_mean": rows(self.pred_mean),
            "pred_var": rows(self.pred_var),
            "rewards": rows(self.rewards),
            **_dead_end_arrays(
                self.dead_ends_place if self.dead_ends.origin is not None else "",
                self.dead_ends,
            ),
        }


@functools.lru_cache(maxsize=64)
def _meta_json(shape: LibraryShape) -> str:
    """The ``meta`` member of a library of ``shape``, written by this version of sins."""
    return json.dumps({**shape.meta(), "sins_version": __version__}, sort_keys=True)


def _dead_end_arrays(place: str, kept: DeadEnds) -> dict[str, NDArray[Any]]:
    return {
        "dead_ends_place": np.array(place),
        "dead_ends_origin": np.zeros(0) if kept.origin is None else kept.origin.copy(),
        "dead_ends_cells": np.asarray(kept.cells, dtype=np.int16).reshape(-1, 2),
        "dead_ends_time": np.asarray(kept.time, dtype=np.float32).reshape(-1),
    }


def library_bytes(library: CaseLibrary) -> bytes:
    """The ``.npz`` bytes of ``library``: deterministic (fixed timestamps and order)."""
    return npz_bytes(library.to_arrays())


_SNAPSHOT_KINDS = frozenset("fiU")
"""Array kinds a snapshot may hold (floats, integers, text): never objects."""


_RAGGED = "ragged"
"""The fourth field of a snapshot's ``cases`` entry when it holds each case's positions in
use only, one case after another (``(sum(lengths), D)``): a case's other positions are
zeros (a new case's, and an extension only writes the position it adds)."""


def library_snapshot(library: CaseLibrary) -> bytes:
    """``library``'s arrays packed for a sweep's checkpoint: a JSON line of each member's
    name, dtype and shape, then their bytes in C order. It holds what the ``.npz`` file
    holds, at a tenth of the cost of :func:`library_bytes` (a sweep takes one after every
    trial of every learner); :func:`library_from_snapshot` reads it back through the
    ``.npz`` file's own checks. The cases are held ragged (:data:`_RAGGED`: each case's
    positions in use) when their other positions are zeros, as a learner's are: a
    tenth to a half of the bytes a sweep's worker sends and its parent writes."""
    arrays = {
        name: np.asarray(a, order="C") for name, a in library.to_arrays(copy=False).items()
    }
    cases, lengths = arrays["cases"], arrays["lengths"]
    in_use = cases[np.arange(cases.shape[1]) < lengths[:, None]]
    ragged = np.count_nonzero(in_use) == np.count_nonzero(cases)  # zeros past the lengths
    if ragged:
        arrays["cases"] = in_use
    head = [
        [name, a.dtype.str, list(a.shape), *([_RAGGED] if ragged and name == "cases" else [])]
        for name, a in arrays.items()
    ]
    line = (json.dumps(head, separators=(",", ":")) + "\n").encode("utf-8")
    return line + b"".join(a.tobytes() for a in arrays.values())


def library_from_snapshot(
    data: bytes, config: SinsConfig, name: str = "library"
) -> CaseLibrary:
    """The library a :func:`library_snapshot` holds, checked as :func:`load_for` checks a
    file (its shape must be ``config``'s); :class:`InputError` naming ``name`` for
    anything that is not a snapshot of a library."""
    bad = InputError(f"{name}: not a case library snapshot")
    line, sep, body = data.partition(b"\n")
    if not sep or len(line) > _NPY_HEADER * len(MEMBERS):
        raise bad
    try:
        head = json.loads(line)
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise bad from None
    if not isinstance(head, list) or len(head) > len(MEMBERS):
        raise bad
    arrays: dict[str, NDArray[Any]] = {}
    at = 0
    ragged = False
    for entry in head:
        try:
            member, dtype_str, shape, *flag = entry
            dtype = np.dtype(dtype_str)
            shape = tuple(int(n) for n in shape)
        except (TypeError, ValueError):
            raise bad from None
        if flag:
            if flag != [_RAGGED] or member != "cases":
                raise bad
            ragged = True
        if f"{member}.npy" not in MEMBERS or member in arrays or dtype.kind not in _SNAPSHOT_KINDS:
            raise bad
        if len(shape) > 4 or any(n < 0 for n in shape):
            raise bad
        count = math.prod(shape)  # Python integers: no overflow, whatever the shape claims
        size = count * dtype.itemsize
        if at + size > len(body):
            raise bad
        arrays[member] = np.frombuffer(body, dtype, count, at).reshape(shape)
        at += size
    if at != len(body):
        raise bad
    if ragged:
        arrays["cases"] = _unragged(arrays["cases"], arrays.get("lengths"), config, bad)
    return library_from_bytes(npz_bytes(arrays), config, name)


def _unragged(
    rows: NDArray[Any], lengths: NDArray[Any] | None, config: SinsConfig, bad: InputError
) -> NDArray[Any]:
    """A snapshot's ragged cases (:data:`_RAGGED`) as the ``(n, max_case_size, D)`` array
    of the file, zeros past each case's length; the lengths are checked against
    ``config`` before anything is allocated (the file's checks come after)."""
    settings = _sins_settings(config)
    size = settings.max_case_size
    if lengths is None or lengths.ndim != 1 or lengths.dtype.kind != "i" or rows.ndim != 2:
        raise bad
    if rows.dtype.kind != "f":
        raise bad
    if rows.shape[1] != D or lengths.shape[0] > settings.max_cases:
        raise bad
    if ((lengths < 0) | (lengths > size)).any() or int(lengths.sum()) != rows.shape[0]:
        raise bad
    cases = np.zeros((lengths.shape[0], size, D), dtype=rows.dtype)
    cases[np.arange(size) < lengths[:, None]] = rows
    return cases


def save_library(library: CaseLibrary, path: Path) -> None:
    """Write ``library`` to ``path`` atomically (temp file + rename)."""
    atomic_write_bytes(path, library_bytes(library))


# Limits (docs/reliability.md, *Limits*). Together with the configuration's own limits on
# max_cases, max_case_size and reward_bins (sins.config.MAX_LIBRARY_MEMORY), they bound
# what loading a library can cost, whatever the file claims.
MAX_EXPERIENCE = 10**9
"""Most trials of experience a library may hold (a trial a second for 30 years)."""
MAX_COUNT = 2**53
"""Largest use count of a case (counts stay exact as float64 in running means)."""
MAX_META_BYTES = 64 * 2**10
"""Largest ``meta`` member (JSON text, stored as UTF-32)."""
MAX_SCALAR_BYTES = 4 * 2**10
"""Largest ``format``, ``version`` or ``experience`` member."""
MAX_LIBRARY_FILE_BYTES = MAX_LIBRARY_MEMORY + 8 * MAX_PAST_CELLS + 2**20
"""Largest library file: its arrays at capacity and the most dead ends, plus room for zip
and .npy headers."""
_NPY_HEADER = 2**12
"""Room for one member's .npy header (numpy writes 128 bytes, or a multiple)."""
MAX_DEAD_END_TIME = 1e9
"""Most seconds a dead end's cell may hold (a trial a second for 30 years)."""
MAX_PLACE_CHARS = 512
"""Longest ``dead_ends_place`` (JSON text)."""
SCALARS: tuple[str, ...] = ("format", "version", "meta", "experience", "dead_ends_place")
MEMBERS = frozenset(f"{name}.npy" for name in (*SCALARS, *ARRAYS, *DEAD_END_ARRAYS))
"""The members of a case library's zip; anything else is refused."""


def _not_a_library(path: Path) -> InputError:
    with open(path, "rb") as fh:
        head = fh.read(4)
    if head.startswith(b"PK"):  # a zip's signature, but no readable directory at its end
        return InputError(f"{path}: corrupt case library (damaged or truncated zip file)")
    return InputError(f"{path}: not a case library (not an .npz file)")


def _member_limits(zf: zipfile.ZipFile, path: Path) -> dict[str, int]:
    """Each member's name (``cases``) and uncompressed size, after refusing a member that
    is not a library's or is listed twice."""
    sizes: dict[str, int] = {}
    if "format.npy" not in zf.namelist():
        raise InputError(f"{path}: not a case library (no 'format' array)")
    for info in zf.infolist():
        if info.filename not in MEMBERS:
            raise InputError(
                f"{path}: not a case library (unexpected member {info.filename[:80]!r})"
            )
        name = info.filename.removesuffix(".npy")
        if name in sizes:
            raise InputError(f"{path}: corrupt case library (member {name!r} twice)")
        sizes[name] = info.file_size
    return sizes


def _read_member(zf: zipfile.ZipFile, name: str, path: Path, max_bytes: int) -> NDArray[Any]:
    """One ``.npy`` member, read only if its declared size is at most ``max_bytes`` and
    its header's shape and dtype account for exactly that size; never unpickled."""
    info = zf.getinfo(f"{name}.npy")
    if info.file_size > max_bytes:
        raise InputError(
            f"{path}: '{name}' holds {info.file_size} bytes, more than its "
            f"metadata allows ({max_bytes})"
        )
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise ValueError(f"unsupported .npy version {version}")
        if dtype.hasobject:
            raise InputError(f"{path}: refused: the file holds pickled objects")
        if dtype.kind not in "iufU":
            raise InputError(f"{path}: '{name}' has dtype {dtype}, expected numbers or text")
        size = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
        if size > max_bytes:
            raise InputError(f"{path}: '{name}' claims shape {shape}, more than its file holds")
        data = fh.read(size + 1)
    if len(data) != size:
        raise ValueError(f"'{name}' holds {len(data)} data bytes, its header says {size}")
    array = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    return array.copy()


def _read_scalars(zf: zipfile.ZipFile, path: Path) -> dict[str, NDArray[Any]]:
    names = _member_limits(zf, path)
    return {
        name: _read_member(zf, name, path, MAX_META_BYTES if name == "meta" else MAX_SCALAR_BYTES)
        for name in SCALARS
        if name in names
    }


def _array_limits(shape: LibraryShape) -> dict[str, int]:
    """Largest size of each array member a library of ``shape`` can have, in bytes."""
    c = shape.max_cases
    rows = {
        "cases": shape.max_case_size * D,
        "rewards": shape.reward_positions * K * shape.reward_bins,
    }
    limits = {name: _NPY_HEADER + 8 * c * rows.get(name, 1) for name in ARRAYS}
    limits["dead_ends_origin"] = _NPY_HEADER + 16
    limits["dead_ends_cells"] = _NPY_HEADER + 4 * MAX_PAST_CELLS
    limits["dead_ends_time"] = _NPY_HEADER + 4 * MAX_PAST_CELLS
    return limits


def _read_library(
    path: Path,
    read_shape: Callable[[dict[str, NDArray[Any]]], LibraryShape],
    data: bytes | None = None,
) -> tuple[dict[str, NDArray[Any]], LibraryShape]:
    """The scalars, then (bounded by the shape ``read_shape`` finds in them) the arrays,
    of the file ``path`` (or of its bytes ``data``, ``path`` naming them in messages)."""
    if data is None:
        if not path.exists():
            raise InputError(f"{path}: no such case library")
        check_regular_file(path, "a case library (.npz)", MAX_LIBRARY_FILE_BYTES)
    elif len(data) > MAX_LIBRARY_FILE_BYTES:
        raise InputError(f"{path}: a case library of more than {MAX_LIBRARY_FILE_BYTES} bytes")
    try:
        with zipfile.ZipFile(path if data is None else io.BytesIO(data)) as zf:
            arrays = _read_scalars(zf, path)
            shape = read_shape(arrays)
            present = {i.filename.removesuffix(".npy") for i in zf.infolist()}
            for name, limit in _array_limits(shape).items():
                if name in present:
                    arrays[name] = _read_member(zf, name, path, limit)
            return arrays, shape
    except zipfile.BadZipFile as err:
        if "CRC" in str(err) or "Bad magic" in str(err):
            raise InputError(f"{path}: corrupt case library ({err})") from None
        raise _not_a_library(path) from None
    except InputError:
        raise
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror or err})") from None
    except Exception as err:  # EOFError, zlib.error, .npy header errors …
        raise InputError(f"{path}: corrupt case library ({type(err).__name__}: {err})") from None


def _scalar(arrays: dict[str, NDArray[Any]], name: str, path: Path) -> Any:
    if name not in arrays:
        raise InputError(f"{path}: not a case library (no '{name}' array)")
    value = arrays[name]
    if value.shape != ():
        raise InputError(f"{path}: '{name}' should be a scalar, has shape {value.shape}")
    return value.item()


def _integer(arrays: dict[str, NDArray[Any]], name: str, path: Path) -> int:
    value = _scalar(arrays, name, path)
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise InputError(f"{path}: '{name}' should be an integer, got {value!r}")
    return int(value)


INTEGER_ARRAYS = frozenset({"lengths", "match_used", "pred_used"})


def load_library(
    path: Path,
    shape: LibraryShape | None = None,
    reward_prior: float = 0.5,
    data: bytes | None = None,
) -> CaseLibrary:
    """Load and validate a case library: the file ``path``, or the ``.npz`` bytes ``data``
    (``path`` then names them in messages).

    With ``shape`` (the run's configuration), a library shaped differently is refused with
    a line saying which setting differs. Every problem is a one-line ``InputError``.
    """
    arrays, stored = _read_library(path, lambda scalars: _stored_shape(scalars, path), data)
    version = _integer(arrays, "version", path)
    if version < 2 and any(name.startswith("dead_ends") for name in arrays):
        raise InputError(f"{path}: a version-{version} case library cannot hold dead ends")
    while version < LIBRARY_VERSION:
        arrays = MIGRATIONS[version](arrays)
        version += 1
    if shape is not None:
        _check_compatible(path, stored, shape)
    for name in ARRAYS:
        if name not in arrays:
            raise InputError(f"{path}: case library is missing the '{name}' array")
    n = arrays["cases"].shape[0] if arrays["cases"].ndim == 3 else -1
    expected = {
        "cases": (n, stored.max_case_size, D),
        "lengths": (n,),
        "match_used": (n,),
        "match_mean": (n,),
        "match_var": (n,),
        "pred_used": (n,),
        "pred_mean": (n,),
        "pred_var": (n,),
        "rewards": (n, stored.reward_positions, K, stored.reward_bins),
    }
    for name, want in expected.items():
        kind = arrays[name].dtype.kind
        if name in INTEGER_ARRAYS and kind not in "iu":
            raise InputError(
                f"{path}: '{name}' should hold integers, has dtype {arrays[name].dtype}"
            )
        if name not in INTEGER_ARRAYS and kind not in "fiu":
            raise InputError(
                f"{path}: '{name}' should hold numbers, has dtype {arrays[name].dtype}"
            )
        if arrays[name].shape != want:
            raise InputError(f"{path}: '{name}' has shape {arrays[name].shape}, expected {want}")
        if not np.all(np.isfinite(arrays[name])):
            raise InputError(f"{path}: '{name}' holds non-finite values")
    for name in INTEGER_ARRAYS:
        if n and arrays[name].min() < 0:
            raise InputError(f"{path}: '{name}' holds negative counts")
        if n and arrays[name].max() > MAX_COUNT:
            raise InputError(f"{path}: '{name}' holds counts above the limit {MAX_COUNT}")
    if n > stored.max_cases:
        raise InputError(f"{path}: holds {n} cases, more than its max_cases {stored.max_cases}")
    lengths = arrays["lengths"]
    if n and (lengths.min() < 1 or lengths.max() > stored.max_case_size):
        raise InputError(f"{path}: case lengths outside 1..{stored.max_case_size}")
    used_rows = np.arange(stored.max_case_size) < lengths[:, None]
    if n and (arrays["cases"][used_rows].min() < 0.0 or arrays["cases"][used_rows].max() > 1.0):
        raise InputError(f"{path}: 'cases' holds values outside [0, 1] (all are normalised)")
    if n and (arrays["rewards"].min() < 0.0 or arrays["rewards"].max() > 1.0):
        raise InputError(f"{path}: 'rewards' holds expected rewards outside [0, 1]")
    experience = _integer(arrays, "experience", path)
    if not 0 <= experience <= MAX_EXPERIENCE:
        raise InputError(
            f"{path}: experience {experience} is outside 0..{MAX_EXPERIENCE} (the limit)"
        )

    place, kept = _dead_ends(arrays, path)

    library = CaseLibrary(stored, reward_prior)
    library.n_cases = n
    library.experience = experience
    library.dead_ends, library.dead_ends_place = kept, place
    for name in ARRAYS:
        getattr(library, name)[:n] = arrays[name]
    return library


def _dead_ends(arrays: dict[str, NDArray[Any]], path: Path) -> tuple[str, DeadEnds]:
    """The dead ends a library holds, checked: a place this sins could have written, and
    cells inside its grid holding finite, bounded times."""
    for name in DEAD_END_ARRAYS:
        if name not in arrays:
            raise InputError(f"{path}: case library is missing the '{name}' array")
    place = str(_scalar(arrays, "dead_ends_place", path))
    origin, cells, time = (arrays[name] for name in DEAD_END_ARRAYS)
    if not place:
        if origin.size or cells.size or time.size:
            raise InputError(f"{path}: dead ends without a place ('dead_ends_place' is empty)")
        return "", DeadEnds()
    if len(place) > MAX_PLACE_CHARS:
        raise InputError(f"{path}: 'dead_ends_place' is longer than {MAX_PLACE_CHARS} characters")
    try:
        side = _meta_int(json.loads(place), "side")
    except (ValueError, KeyError, TypeError, RecursionError) as err:
        raise InputError(f"{path}: 'dead_ends_place' is unreadable ({err})") from None
    if not (1 <= side and side * side <= MAX_PAST_CELLS):
        raise InputError(f"{path}: dead ends of a {side}×{side} grid, more than the limit")
    m = cells.shape[0] if cells.ndim == 2 else -1
    if origin.shape != (2,) or cells.shape != (m, 2) or time.shape != (m,):
        raise InputError(
            f"{path}: dead ends of shapes {origin.shape}, {cells.shape} and {time.shape}, "
            "expected (2,), (m, 2) and (m,)"
        )
    if cells.dtype.kind not in "iu" or origin.dtype.kind != "f" or time.dtype.kind != "f":
        raise InputError(f"{path}: dead ends of dtypes {cells.dtype}, {origin.dtype}, {time.dtype}")
    if not (np.all(np.isfinite(origin)) and np.abs(origin).max() <= 1e7):
        raise InputError(f"{path}: 'dead_ends_origin' is not finite or out of range")
    if m and (cells.min() < 0 or cells.max() >= side):
        raise InputError(f"{path}: 'dead_ends_cells' holds cells outside its {side}×{side} grid")
    if m and np.unique(cells[:, 0].astype(np.int64) * side + cells[:, 1]).size != m:
        raise InputError(f"{path}: 'dead_ends_cells' holds a cell twice")
    if m and not (np.all(np.isfinite(time)) and time.min() > 0 and time.max() <= MAX_DEAD_END_TIME):
        raise InputError(
            f"{path}: 'dead_ends_time' holds times outside (0, {MAX_DEAD_END_TIME:g}] s"
        )
    kept = DeadEnds(
        origin=origin.astype(np.float64),
        cells=cells.astype(np.int16),
        time=time.astype(np.float32),
    )
    return place, kept


def _stored_shape(scalars: dict[str, NDArray[Any]], path: Path) -> LibraryShape:
    """The shape a library's scalars declare, checked against this sins's format and the
    configuration's limits (a library no valid configuration could make is refused)."""
    if str(_scalar(scalars, "format", path)) != LIBRARY_FORMAT:
        shown = str(scalars["format"])[:80]
        raise InputError(f"{path}: not a sins case library (format {shown!r})")
    version = _integer(scalars, "version", path)
    if version > LIBRARY_VERSION:
        raise InputError(
            f"{path}: case library version {version} is newer than this sins supports "
            f"({LIBRARY_VERSION}); upgrade sins"
        )
    if version < 1:
        raise InputError(f"{path}: invalid case library version {version}")
    try:
        meta = json.loads(str(_scalar(scalars, "meta", path)))
        stored = LibraryShape(
            max_cases=_meta_int(meta, "max_cases"),
            max_case_size=_meta_int(meta, "max_case_size"),
            representation=str(meta["representation"]),
            reward_bins=_meta_int(meta, "reward_bins"),
            reward_scope=str(meta["reward_scope"]),
            ranges=tuple(tuple(float(v) for v in meta["ranges"][n]) for n in PARAM_NAMES),  # type: ignore[misc]
        )
    except (ValueError, KeyError, TypeError, RecursionError) as err:
        raise InputError(f"{path}: case library metadata is unreadable ({err})") from None
    if stored.reward_scope not in ("case", "position"):
        scope = stored.reward_scope
        raise InputError(f"{path}: case library metadata: unknown reward_scope {scope!r}")
    fields = ("max_cases", "max_case_size", "representation", "reward_bins")
    try:
        SinsSettings.model_validate({f: getattr(stored, f) for f in fields})
        RangesConfig.model_validate(dict(zip(PARAM_NAMES, stored.ranges, strict=True)))
    except ValidationError as err:
        problem = format_validation_error(err, str(path), SinsSettings).split(": ", 1)[1]
        raise InputError(f"{path}: case library metadata out of limits: {problem}") from None
    return stored


def _meta_int(meta: Any, key: str) -> int:
    value = meta[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{key} should be an integer, got {value!r}")
    return value


POSITION_TABLES = (
    "holds a reward table per case position (reward_scope: position), which configuration "
    "version 4 removed"
)


def _check_compatible(path: Path, stored: LibraryShape, wanted: LibraryShape) -> None:
    if stored.reward_scope == "position" != wanted.reward_scope:
        raise InputError(
            f"{path}: {POSITION_TABLES}; start a new library ({param('fresh')}), or keep "
            "running it with sins 0.1"
        )
    fields = (
        "representation",
        "max_cases",
        "max_case_size",
        "reward_bins",
        "reward_scope",
        "ranges",
    )
    for field in fields:
        have, want = getattr(stored, field), getattr(wanted, field)
        if have != want:
            raise InputError(
                f"{path}: library was built with {field}={have!r} but this run's config "
                f"has {field}={want!r} (use a matching {param('config')}, or {param('fresh')} "
                "to start over)"
            )


def _sins_settings(config: SinsConfig) -> SinsSettings:
    """``config``'s SINS settings (SINS' defaults for another learner's configuration)."""
    settings = config.learner
    return settings if isinstance(settings, SinsSettings) else SinsSettings()


def load_for(path: Path, config: SinsConfig) -> CaseLibrary:
    """The library at ``path`` for the SINS learner of ``config``: shaped as it builds
    one (else refused, one line naming the setting), new cases taking its reward prior.
    The state loader of the registered ``sins`` learner (:mod:`sins.learners`)."""
    settings = _sins_settings(config)
    shape = LibraryShape.from_config(settings, config.ranges)
    return load_library(path, shape, settings.reward_prior)


def library_from_bytes(data: bytes, config: SinsConfig, name: str = "library") -> CaseLibrary:
    """:func:`load_for` of a library held as ``.npz`` bytes (a sweep's checkpoint)."""
    settings = _sins_settings(config)
    shape = LibraryShape.from_config(settings, config.ranges)
    return load_library(Path(name), shape, settings.reward_prior, data)
