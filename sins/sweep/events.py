"""A local pool's events (a finished trial) from its workers to the sweep: a Unix socket each.

The parent listens on a socket in a private temporary directory. A worker connects at its
first event (again when a later call of a persistent pool listens elsewhere), sends the
key the parent gave it, then each event as one pickled message
(``multiprocessing.connection``'s framing). Sending is a write into the socket's buffer:
the worker goes on at once, where a manager queue's ``put`` waited on a round trip through
a third process (ad hoc, 15 KB events: 23 µs a send against 130 µs).

The parent waits on the sockets and on the tasks' results at once (:meth:`LocalEvents.watch`:
a finished task rings a bell, one end of a socket pair), and :meth:`LocalEvents.drain`
reads every event waiting; a worker writes a task's events before it returns the task, so
they are read before its result is handed on. Nothing from a connection is unpickled
before it has shown the key. A worker killed in the middle of a message closes its end:
that message is dropped, the ones before it were read whole.
"""

from __future__ import annotations

import contextlib
import functools
import hmac
import os
import secrets
import shutil
import socket
import tempfile
from collections.abc import Callable
from concurrent.futures import Future
from multiprocessing.connection import Connection, wait
from typing import Any

KEY_BYTES = 32
"""Length of the key a worker shows before its first event."""

_link: tuple[str, bytes, Connection] | None = None
"""This worker's connection: the address and key it was made for, and the connection."""


def send_event(address: str, key: bytes, event: Any) -> None:
    """In a worker: send ``event`` to the sweep listening at ``address`` (connecting, and
    showing ``key``, at the first event for that sweep)."""
    global _link
    if _link is None or _link[:2] != (address, key):
        if _link is not None:
            with contextlib.suppress(OSError):
                _link[2].close()
            _link = None
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            sock.connect(address)
        except OSError:
            sock.close()
            raise
        conn = Connection(sock.detach())
        conn.send_bytes(key)
        _link = (address, key, conn)
    _link[2].send(event)


class LocalEvents:
    """The parent's end: :attr:`send` goes to the workers with each task."""

    def __init__(self, backlog: int) -> None:
        self._key = secrets.token_bytes(KEY_BYTES)
        self._dir = tempfile.mkdtemp(prefix="sins-events-")  # mode 0700: this user's only
        address = os.path.join(self._dir, "socket")
        self._server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._server.bind(address)
        self._server.listen(backlog)
        self._server.setblocking(False)
        self._bell, self._ring = socket.socketpair()
        self._bell.setblocking(False)
        self._ring.setblocking(False)
        self._strangers: list[Connection] = []
        """Connected, key not yet shown."""
        self._workers: list[Connection] = []
        self.send: Callable[[Any], None] = functools.partial(send_event, address, self._key)

    def watch(self, future: Future[Any]) -> None:
        """Ring the bell when ``future`` is done (it wakes :meth:`wait`)."""
        future.add_done_callback(self._rang)

    def _rang(self, _future: Future[Any]) -> None:
        with contextlib.suppress(OSError):  # full: it is ringing already; closed: over
            self._ring.send(b"\0")

    def wait(self, timeout: float) -> None:
        """Until an event or a watched result is waiting, or ``timeout`` seconds."""
        wait([self._bell, self._server, *self._strangers, *self._workers], timeout)

    def hush(self) -> None:
        """Forget the rings so far: a result finished from now on rings again. (Call it
        before looking at which results are done, then :meth:`drain`.)"""
        with contextlib.suppress(OSError):
            while self._bell.recv(4096):
                pass

    def drain(self, on_event: Callable[[Any], None]) -> None:
        """Hand every event waiting to ``on_event``, in each worker's order."""
        while True:
            ready = wait([self._server, *self._strangers, *self._workers], 0)
            if not ready:
                return
            for source in ready:
                if source is self._server:
                    self._accept()
                elif source in self._strangers:
                    self._admit(source)
                else:
                    self._read(source, on_event)  # type: ignore[arg-type]

    def _accept(self) -> None:
        with contextlib.suppress(BlockingIOError, InterruptedError):
            sock, _ = self._server.accept()
            sock.setblocking(True)
            self._strangers.append(Connection(sock.detach()))

    def _admit(self, conn: Connection) -> None:
        self._strangers.remove(conn)
        try:
            shown = conn.recv_bytes(KEY_BYTES)
        except (EOFError, OSError):
            shown = b""
        if hmac.compare_digest(shown, self._key):
            self._workers.append(conn)
        else:
            conn.close()

    def _read(self, conn: Connection, on_event: Callable[[Any], None]) -> None:
        try:
            event = conn.recv()
        except (EOFError, OSError):  # the worker ended (or was killed mid-message)
            self._workers.remove(conn)
            conn.close()
            return
        on_event(event)

    def close(self) -> None:
        for conn in (*self._strangers, *self._workers):
            conn.close()
        self._strangers.clear()
        self._workers.clear()
        for end in (self._server, self._bell, self._ring):
            end.close()
        shutil.rmtree(self._dir, ignore_errors=True)
