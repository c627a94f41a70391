"""A local pool's events (``sins.sweep.events``): each task's events reach the parent whole,
in order and before the task's result, from any number of workers and across the calls of
a persistent pool; a connection that does not show the key is closed unread, one cut off
in the middle of a message is dropped."""

from __future__ import annotations

import pickle
import socket
import struct
import time
from collections.abc import Callable
from typing import Any

from sins.sweep import LocalPool
from sins.sweep.events import KEY_BYTES, LocalEvents

BIG = 1 << 20
"""An event larger than a socket's buffer (the worker's write waits for the parent)."""


def _chatty(task: tuple[int, int, int], send: Callable[[Any], None]) -> int:
    """Send ``count`` events for task ``name`` (each of ``size`` bytes), then return it."""
    name, count, size = task
    for k in range(count):
        send((name, k, bytes(size)))
    return name


def test_every_event_comes_whole_and_before_its_task() -> None:
    tasks = [(name, 1 + name % 4, BIG if name == 3 else 100 * name) for name in range(12)]
    got: list[tuple[int, int]] = []
    seen_at_result: dict[int, list[tuple[int, int]]] = {}

    def on_event(event: tuple[int, int, bytes]) -> None:
        name, k, payload = event
        assert len(payload) == tasks[name][2]
        got.append((name, k))

    pool = LocalPool(2)
    for name in pool.imap_unordered(_chatty, tasks, on_event=on_event):
        seen_at_result[name] = [e for e in got if e[0] == name]
    for name, count, _ in tasks:  # all of a task's events, in its order, before it
        assert seen_at_result[name] == [(name, k) for k in range(count)]
    assert len(got) == sum(count for _, count, _ in tasks)


def test_a_persistent_pool_sends_each_call_its_own_events() -> None:
    pool = LocalPool(1, persistent=True)
    try:
        for call in range(3):  # the worker connects again to each call's socket
            got: list[Any] = []
            done = list(pool.imap_unordered(_chatty, [(call, 2, 10)], on_event=got.append))
            assert done == [call] and [(n, k) for n, k, _ in got] == [(call, 0), (call, 1)]
    finally:
        pool.close()


class _Tripwire:
    """Unpickling it would set :data:`TRIPPED`."""

    def __reduce__(self) -> tuple[Any, ...]:
        return (_trip, ())


TRIPPED: list[bool] = []


def _trip() -> None:
    TRIPPED.append(True)


def _frame(data: bytes) -> bytes:
    """One message as ``multiprocessing.connection`` frames it."""
    return struct.pack("!i", len(data)) + data


def _connect(events: LocalEvents) -> socket.socket:
    address = events.send.args[0]  # type: ignore[attr-defined]
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    sock.connect(address)
    return sock


def _drain_until(
    events: LocalEvents, on_event: Callable[[Any], None], done: Callable[[], bool]
) -> None:
    deadline = time.monotonic() + 10.0
    while not done() and time.monotonic() < deadline:
        events.wait(0.1)
        events.drain(on_event)


def test_a_stranger_is_closed_unread_and_a_cut_message_dropped() -> None:
    events = LocalEvents(4)
    got: list[Any] = []
    try:
        # a wrong key, then an event that would run code if it were unpickled
        stranger = _connect(events)
        stranger.sendall(_frame(b"x" * KEY_BYTES) + _frame(pickle.dumps(_Tripwire())))
        # a key far too long: refused without reading it all
        greedy = _connect(events)
        greedy.sendall(_frame(b"k" * (KEY_BYTES + 1)))
        # a worker killed in the middle of its second message
        cut = _connect(events)
        key = events.send.args[1]  # type: ignore[attr-defined]
        whole = pickle.dumps("whole")
        cut.sendall(_frame(key) + _frame(whole) + _frame(pickle.dumps("cut"))[:-3])
        cut.close()
        # and a worker that goes on
        events.send("after")
        _drain_until(events, got.append, lambda: "after" in got)
        time.sleep(0.2)  # the stranger's bytes have long arrived
        events.drain(got.append)
        assert got == ["whole", "after"] or got == ["after", "whole"]
        assert not TRIPPED
        for sock in (stranger, greedy):  # the parent closed them (unread bytes: a reset)
            sock.settimeout(5.0)
            try:
                assert sock.recv(1) == b""
            except ConnectionResetError:
                pass
            sock.close()
    finally:
        events.close()
