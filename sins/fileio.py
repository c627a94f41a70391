"""Atomic file writes (a temp file in the target directory, fsync, then rename) and the
advisory lock that keeps two processes from writing the same output at once.

A reader never sees a half-written file and an existing file is replaced only by a
complete new one; if anything fails the old file stays as it was. A symbolic link is
written through: the file it points to is replaced and the link stays a link.

Reading, :func:`check_regular_file` and :func:`read_regular_file` refuse what is not a
regular file (a directory, a FIFO that would block, ``/dev/zero`` that never ends) and
a file over a size bound, before reading a byte.

A process killed during a write (``kill -9``) leaves its temp file behind
(``.NAME.XXXXXXXX.tmp`` beside ``NAME``); :func:`remove_stale_temps` deletes such files,
and must only be called while holding the lock of what is written there
(:func:`file_lock`), so that no live writer's temp file is taken away.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from sins.errors import InputError, LockBusy, RunFailure

TEMP_NAME = re.compile(r"^\.(?P<name>.+)\.[a-z0-9_]{8}\.tmp$")
"""A temp file of :func:`atomic_open`: ``.NAME.`` + mkstemp's 8 random characters + ``.tmp``."""


def check_regular_file(path: str | os.PathLike[str], what: str, max_bytes: int) -> int:
    """The size of ``path`` if it is a regular file (a link to one is followed) of at most
    ``max_bytes``; otherwise a one-line :class:`InputError` saying what it is instead."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror or err})") from None
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"{path}: is a directory, expected {what}")
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{path}: not a regular file (a device, FIFO or socket), expected {what}")
    if info.st_size > max_bytes:
        raise InputError(
            f"{path}: {info.st_size} bytes, more than the {_size_text(max_bytes)} limit for {what}"
        )
    return info.st_size


def read_regular_file(path: str | os.PathLike[str], what: str, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (see :func:`check_regular_file`);
    never more than ``max_bytes`` are read, even from a file that grows meanwhile."""
    check_regular_file(path, what, max_bytes)
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror or err})") from None
    if len(data) > max_bytes:
        raise InputError(f"{path}: more than the {_size_text(max_bytes)} limit for {what}")
    return data


def _size_text(n: int) -> str:
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:g} {unit}"
    return f"{n} bytes"


def write_target(path: str | os.PathLike[str]) -> Path:
    """Where a write to ``path`` lands: ``path`` with every symbolic link resolved, so a
    link (even a dangling one) is written through to its target instead of replaced."""
    return Path(os.path.realpath(path))


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO[Any]]:
    """Open a temporary sibling of ``path`` for writing; rename it over ``path`` on success.

    A symbolic link ``path`` is written through to the file it points to (see
    :func:`write_target`); the temp file is made beside that file.

    Raises:
        WriteFailed: the system refused the write (a full disk, a file-size limit, a
            read-only file system, …); ``path`` is as it was before.
    """
    if Path(path).is_dir():
        raise InputError(f"{path}: is a directory, expected a file name to write")
    target = write_target(path)
    ensure_directory(target.parent)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as err:
        raise WriteFailed(path, err) from err
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError):
            raise WriteFailed(path, err) from err
        raise


class WriteFailed(RunFailure, OSError):
    """Writing a file failed at run time (exit 1): one line naming the file and the
    system's reason; the file is as it was before the write. Still an ``OSError`` (with
    the system's ``errno``; ``path`` the file asked for, ``reason`` the system's words),
    for callers that catch those."""

    def __init__(self, path: str | os.PathLike[str], err: OSError) -> None:
        reason = err.strerror or type(err).__name__
        super().__init__(f"{path}: could not be written ({reason}); the file is as it was before")
        self.path = Path(path)
        self.errno = err.errno  # (strerror and filename unset: they would change str())
        self.reason = reason


def check_writable_directory(path: str | os.PathLike[str], label: str = "") -> None:
    """Fail early (``InputError``) unless ``path`` is, or can be created as, a writable
    directory: its nearest existing ancestor must be a writable directory."""
    target = Path(path)
    name = f"{label} {target}" if label else str(target)
    probe = target
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise InputError(f"{name}: {probe} exists and is not a directory")
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"{name}: {probe} is not writable")


def ensure_directory(path: str | os.PathLike[str]) -> None:
    """``mkdir -p``; a path blocked by a file or permissions is an ``InputError``."""
    check_writable_directory(path)
    try:
        Path(path).mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"{path}: cannot create directory ({err.strerror})") from None


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def remove_stale_temps(path: str | os.PathLike[str]) -> int:
    """Delete the temp files interrupted atomic writes left behind: those of the file
    ``path`` (beside its :func:`write_target`), or, for a directory, of every file in it.
    Call only while holding the lock of what is written there. Returns how many."""
    given = Path(path)
    if given.is_dir():
        folder, name = given, None
    else:
        target = write_target(given)
        folder, name = target.parent, target.name
    if not folder.is_dir():
        return 0
    removed = 0
    for entry in folder.iterdir():
        match = TEMP_NAME.match(entry.name)
        if match is None or (name is not None and match.group("name") != name):
            continue
        with contextlib.suppress(FileNotFoundError, IsADirectoryError):
            entry.unlink()
            removed += 1
    return removed


def missing_directories(path: str | os.PathLike[str]) -> list[Path]:
    """``path`` and its ancestors that do not exist yet, deepest first (what creating the
    directory ``path`` would make)."""
    missing = []
    probe = Path(os.path.abspath(path))
    while not probe.exists() and probe.parent != probe:
        missing.append(probe)
        probe = probe.parent
    return missing


def remove_empty_directories(paths: list[Path]) -> None:
    """``rmdir`` each of ``paths`` that is empty (deepest first); leave the rest."""
    for path in sorted(set(paths), key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):
            path.rmdir()


def lock_file_for(path: str | os.PathLike[str]) -> Path:
    """The lock file guarding writes to ``path``: ``.NAME.lock`` beside its
    :func:`write_target`, so a link and the file it points to share one lock."""
    target = write_target(path)
    return target.parent / f".{target.name}.lock"


_BUSY = frozenset({errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES})


@contextlib.contextmanager
def file_lock(
    lock_file: str | os.PathLike[str],
    busy: str,
    *,
    wait: bool = False,
    on_wait: Callable[[str], None] | None = None,
) -> Iterator[None]:
    """Hold an exclusive advisory lock (``fcntl.flock``) on ``lock_file`` while the body runs.

    The file is created if needed (with its directory), holds the holder's pid while
    locked, and is removed on release. The OS releases the lock when its process ends in
    any way (``kill -9`` included); a lock file left behind is simply reused.

    When another process holds the lock: raise :class:`~sins.errors.LockBusy` with
    ``busy`` and the holder's pid, or, with ``wait``, call ``on_wait`` with that text and
    block until the lock is free. On a system without ``fcntl`` there is no lock.
    """
    try:
        import fcntl
    except ImportError:  # not POSIX: no cross-process lock
        yield
        return
    path = Path(lock_file)
    ensure_directory(path.parent)
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as err:
            raise InputError(f"{path}: cannot create the lock file ({err.strerror})") from None
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as err:
                if err.errno not in _BUSY:
                    raise InputError(f"{path}: cannot lock ({err.strerror})") from None
                text = f"{busy} (process {_holder(fd)})"
                if not wait:
                    raise LockBusy(text) from None
                if on_wait is not None:
                    on_wait(text)
                fcntl.flock(fd, fcntl.LOCK_EX)
            # A holder removes the file before it lets go: the file locked must still be
            # the one at ``path``, or a newcomer may be locking a new file there now.
            try:
                current = os.stat(path)
            except FileNotFoundError:
                current = None
            if current is not None and os.path.samestat(os.fstat(fd), current):
                break
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)
    try:
        with contextlib.suppress(OSError):
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)
        os.close(fd)


def _holder(fd: int) -> str:
    """The pid a lock file holds (what its holder wrote), or ``?``."""
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return "?"
    return text if text.isdigit() else "?"


MAX_NPZ_MEMBERS = 64
"""Members a small ``.npz`` document (:func:`read_npz`) may hold."""


def npz_bytes(arrays: dict[str, Any]) -> bytes:
    """``arrays`` as the bytes of an uncompressed ``.npz`` file, byte-stable: the members
    in the order given, fixed timestamps, never pickled (``numpy.load(…,
    allow_pickle=False)`` reads it)."""
    import io
    import zipfile

    import numpy as np

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asarray(array, order="C"), allow_pickle=False)
    return buf.getvalue()


def read_npz(
    path: str | os.PathLike[str], what: str, max_bytes: int, data: bytes | None = None
) -> dict[str, Any]:
    """The arrays of the small ``.npz`` document at ``path`` (or of its bytes ``data``,
    ``path`` naming them in messages): at most ``max_bytes`` and :data:`MAX_NPZ_MEMBERS`
    members, each of booleans, numbers or text whose header accounts for its size —
    never unpickled. Anything else is a one-line :class:`InputError` calling the file
    ``what`` (``"a policy file (.npz)"``)."""
    import io
    import zipfile

    import numpy as np

    if data is None:
        if not Path(path).exists():
            raise InputError(f"{path}: no such file")
        data = read_regular_file(path, what, max_bytes)
    elif len(data) > max_bytes:
        raise InputError(f"{path}: {what} of more than {max_bytes} bytes")
    arrays: dict[str, Any] = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            infos = zf.infolist()
            if len(infos) > MAX_NPZ_MEMBERS:
                raise InputError(f"{path}: not {what} ({len(infos)} members)")
            for info in infos:
                if not info.filename.endswith(".npy") or info.file_size > max_bytes:
                    raise InputError(f"{path}: not {what} (member {info.filename!r})")
                with zf.open(info) as fh:
                    version = np.lib.format.read_magic(fh)
                    header = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, fortran, dtype = header(fh)
                    if dtype.hasobject:
                        raise InputError(f"{path}: refused: the file holds pickled objects")
                    if dtype.kind not in "biufU":
                        raise InputError(f"{path}: not {what} (a member of dtype {dtype})")
                    size = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
                    raw = fh.read(size + 1)
                if len(raw) != size:
                    raise InputError(f"{path}: corrupt {what} (a member's size)")
                array = np.frombuffer(raw, dtype=dtype)
                array = array.reshape(shape, order="F" if fortran else "C")
                arrays[info.filename.removesuffix(".npy")] = array.copy()
    except InputError:
        raise
    except zipfile.BadZipFile:
        raise InputError(f"{path}: not {what}") from None
    except Exception as err:  # EOFError, zlib.error, .npy header errors …
        raise InputError(f"{path}: corrupt {what} ({type(err).__name__}: {err})") from None
    return arrays
