"""``sins.fileio``: writes through symbolic links, stale temp files, the advisory lock."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import pytest

from sins.errors import LockBusy
from sins.fileio import (
    atomic_write_text,
    file_lock,
    lock_file_for,
    remove_stale_temps,
    write_target,
)


def test_a_symlink_is_written_through_and_stays_a_link(tmp_path: Path) -> None:
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "data.txt"
    target.write_text("old")
    link = tmp_path / "data.txt"
    link.symlink_to(Path("real") / "data.txt")
    atomic_write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    assert sorted(os.listdir(tmp_path / "real")) == ["data.txt"]  # the temp was made there


def test_a_dangling_symlink_creates_its_target(tmp_path: Path) -> None:
    link = tmp_path / "out.csv"
    link.symlink_to(tmp_path / "elsewhere" / "out.csv")
    atomic_write_text(link, "x")
    assert link.is_symlink() and (tmp_path / "elsewhere" / "out.csv").read_text() == "x"
    assert write_target(link) == (tmp_path / "elsewhere" / "out.csv").resolve()


def test_remove_stale_temps_takes_only_temp_files(tmp_path: Path) -> None:
    names = [
        ".lib.npz.ab12_xyz.tmp",  # a temp of lib.npz
        ".trials.csv.q9w8e7r6.tmp",  # a temp of trials.csv
        ".lib.npz.lock",
        "lib.npz",
        "notes.tmp",
        ".lib.npz.toolongname.tmp",
    ]
    for name in names:
        (tmp_path / name).write_text("x")
    assert remove_stale_temps(tmp_path / "lib.npz") == 1
    assert not (tmp_path / ".lib.npz.ab12_xyz.tmp").exists()
    assert remove_stale_temps(tmp_path) == 1  # a directory: temps of every file in it
    assert sorted(os.listdir(tmp_path)) == sorted(
        [".lib.npz.lock", "lib.npz", "notes.tmp", ".lib.npz.toolongname.tmp"]
    )


def test_a_held_lock_refuses_with_the_holder_and_is_removed_on_release(tmp_path: Path) -> None:
    lock = lock_file_for(tmp_path / "lib.npz")
    assert lock == tmp_path.resolve() / ".lib.npz.lock"
    with file_lock(lock, "lib.npz: in use"):
        assert lock.read_text() == f"{os.getpid()}\n"
        with pytest.raises(LockBusy, match=rf"lib.npz: in use \(process {os.getpid()}\)"):
            with file_lock(lock, "lib.npz: in use"):
                pass  # pragma: no cover
    assert not lock.exists()
    lock.write_text("12345\n")  # left by a killed holder: reused
    with file_lock(lock, "busy"):
        assert lock.read_text() == f"{os.getpid()}\n"


def test_wait_blocks_until_the_holder_releases(tmp_path: Path) -> None:
    lock = tmp_path / ".x.lock"
    waited: list[str] = []
    acquired = threading.Event()

    def second() -> None:
        with file_lock(lock, "x: in use", wait=True, on_wait=waited.append):
            acquired.set()

    with file_lock(lock, "x: in use"):
        thread = threading.Thread(target=second)
        thread.start()
        time.sleep(0.3)
        assert not acquired.is_set()
    thread.join(5)
    assert acquired.is_set()
    assert waited == [f"x: in use (process {os.getpid()})"]
    assert not lock.exists()
