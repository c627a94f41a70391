"""Where learners run: one interface, a local process pool or a Dask cluster.

An :class:`Executor` maps a picklable task function over tasks and yields the results as
they finish (in any order). Both implementations keep a bounded window of tasks in
flight (twice the worker slots), so neither the parent nor the scheduler holds more
than a few learners' results at a time, and both stop everything still running when the
caller stops iterating (Ctrl-C, an error).

Given ``on_event``, a task function is called as ``fn(task, send)``: whatever picklable
event it passes to ``send`` (a finished trial) reaches ``on_event`` in the parent, in the
thread that iterates the results, before the task's own result. Through a Unix socket
per worker for the local pool (:mod:`sins.sweep.events`), a ``distributed.Queue`` on a
Dask cluster. Events carry progress only: results never pass through them.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import multiprocessing
import os
import re
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from itertools import islice
from typing import Any, Protocol, TypeVar

from sins.config import check_number
from sins.errors import InputError, RunFailure, param
from sins.sweep.events import LocalEvents

log = logging.getLogger(__name__)

T = TypeVar("T")
R = TypeVar("R")

CONNECT_TIMEOUT = 5.0
"""Seconds to wait for a Dask scheduler to answer before giving up (exit 2)."""
WORKER_TIMEOUT = 30.0
"""Seconds to wait for a Dask cluster with no workers to get one."""

MAX_WORKERS = 256
"""Most local worker processes (each holds a simulator and a library)."""

SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
"""Protocols a Dask scheduler listens on (``http`` is its dashboard, not a scheduler)."""

EVENT_PERIOD = 0.1
"""Seconds between two looks at a Dask task's events while its results are awaited (and
the longest a local pool's parent waits without one, its events and results waking it)."""

EventCallback = Callable[[Any], None]
"""Receives, in the parent, each event a task sent (see the module docstring)."""

_ADDRESS = re.compile(r"^(?P<scheme>[a-z][a-z0-9+]*)://\[?[A-Za-z0-9_.:-]+\]?:(?P<port>\d{1,5})$")


class TaskError(Exception):
    """A task raised: ``task`` is the input it failed on, ``__cause__`` the error."""

    def __init__(self, task: Any, error: BaseException) -> None:
        super().__init__(f"{type(error).__name__}: {error}")
        self.task = task


class Executor(Protocol):
    """Runs tasks; :meth:`imap_unordered` yields each result as soon as it is ready."""

    @property
    def description(self) -> str:
        """One line for the manifest and the progress bar (``local pool, 2 workers``)."""
        ...

    @property
    def slots(self) -> int:
        """How many tasks run at once."""
        ...

    def imap_unordered(
        self,
        fn: Callable[..., R],
        tasks: Iterable[T],
        on_event: EventCallback | None = None,
    ) -> Iterator[R]:
        """Results of ``fn`` over ``tasks`` in completion order; raises :class:`TaskError`
        for a task that raised, :class:`~sins.errors.RunFailure` when a worker is lost
        for good. With ``on_event``, ``fn(task, send)``: see the module docstring."""
        ...

    def close(self) -> None:
        """Release the workers or the connection (idempotent)."""
        ...


def _cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS tells, else all)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def _ignore_sigint(sweep_pid: int) -> None:
    """Pool worker initialiser: Ctrl-C is the parent's to handle (it stops the pool).

    A worker also exits by itself when the sweep process dies (``kill -9``), so no
    orphan keeps computing a learner nobody will collect. (With forkserver a worker's
    parent is the fork server, not the sweep: watch the sweep's pid itself.)
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while True:
            time.sleep(0.5)
            try:
                os.kill(sweep_pid, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:  # alive, owned by someone else: not ours to judge
                pass

    threading.Thread(target=watch, name="sins-parent-watch", daemon=True).start()


def _context() -> multiprocessing.context.BaseContext:
    # Never fork: the parent may hold threads (rich's refresh, a Dask client).
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def stop_pool(pool: ProcessPoolExecutor, graceful: bool) -> None:
    """Shut ``pool`` down: ``graceful``, after its tasks; otherwise (stopped early: Ctrl-C,
    SIGTERM, a failure) without waiting for the tasks still running — their processes are
    terminated (killed if SIGTERM has not ended one within 5 s), so none is left running
    on its own."""
    if graceful:
        pool.shutdown(wait=True)
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for stop in ("terminate", "kill"):
        alive = [p for p in processes if _alive(p)]
        for process in alive:
            with contextlib.suppress(Exception):
                getattr(process, stop)()
        # Not Process.join: once the pool is shut down its manager thread may close a
        # worker's sentinel, and join then returns at once. is_alive reaps by pid.
        deadline = time.monotonic() + STOP_WAIT
        while any(_alive(p) for p in alive) and time.monotonic() < deadline:
            time.sleep(0.01)


STOP_WAIT = 5.0
"""Seconds :func:`stop_pool` waits for SIGTERM to end a worker before it kills it (and
again after the kill)."""


def _alive(process: Any) -> bool:
    try:
        return bool(process.is_alive())
    except Exception:  # a process object already closed
        return False


class LocalPool:
    """A ``ProcessPoolExecutor`` of ``workers`` processes (default: every core), started
    with forkserver (spawn where there is none) on the first :meth:`imap_unordered`.

    ``persistent``: keep the worker processes after a call that finished, for the next
    (several sweeps in a row pay for starting them once); :meth:`close` stops them. A call
    that raised or was interrupted stops them either way."""

    def __init__(self, workers: int | None = None, *, persistent: bool = False) -> None:
        if workers is not None:
            check_number(workers, param("workers"), 1, MAX_WORKERS, integer=True)
        self.workers = workers or _cores()
        self.persistent = persistent
        self._pool: ProcessPoolExecutor | None = None

    @property
    def description(self) -> str:
        return f"local pool, {self.workers} worker{'s' if self.workers != 1 else ''}"

    @property
    def slots(self) -> int:
        return self.workers

    def imap_unordered(
        self,
        fn: Callable[..., R],
        tasks: Iterable[T],
        on_event: EventCallback | None = None,
    ) -> Iterator[R]:
        events = LocalEvents(self.workers) if on_event is not None else None
        pool = self._pool
        if pool is None:
            pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=_context(),
                initializer=_ignore_sigint,
                initargs=(os.getpid(),),
            )
            self._pool = pool
        source = iter(tasks)
        pending: dict[Future[R], T] = {}

        def submit(n: int) -> None:
            for task in islice(source, n):
                if events is None:
                    future = pool.submit(fn, task)
                else:
                    future = pool.submit(fn, task, events.send)
                    events.watch(future)
                pending[future] = task

        finished = False
        try:
            submit(2 * self.workers)
            while pending:
                if events is None or on_event is None:
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                else:
                    events.wait(EVENT_PERIOD)  # an event, or a result (its bell)
                    events.hush()
                    done = {future for future in pending if future.done()}
                    events.drain(on_event)  # what the tasks done sent came before them
                for future in done:
                    task = pending.pop(future)
                    try:
                        result = future.result()
                    except BrokenProcessPool:
                        raise RunFailure(
                            "a sweep worker process died (out of memory, or killed); "
                            "rerun the same command to resume"
                        ) from None
                    except Exception as err:
                        raise TaskError(task, err) from err
                    submit(1)
                    yield result
            finished = True
        finally:
            if not (finished and self.persistent):
                self._shutdown(graceful=finished)
            if events is not None:
                events.close()

    def _shutdown(self, graceful: bool) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            stop_pool(pool, graceful)

    def close(self) -> None:
        self._shutdown(graceful=False)


def _dask_put(name: str, event: Any) -> None:
    """On a Dask worker: put ``event`` on the cluster's queue ``name``."""
    from distributed import Queue

    Queue(name).put(event)


def _worker_versions() -> dict[str, str]:
    """What a worker must share with the parent for identical results."""
    import platform
    from importlib.metadata import version

    import numpy
    import pymunk

    import sins

    return {
        "sins": sins.__version__,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "pymunk": str(pymunk.version),
        "pydantic": version("pydantic"),
    }


def check_address(address: str) -> None:
    """Refuse, at once, what cannot be a Dask scheduler's address: the form is
    ``SCHEME://HOST:PORT`` with a scheme of :data:`SCHEMES` and a port in 1..65535."""
    match = _ADDRESS.match(address)
    shown = address
    if match is None:
        raise InputError(f"{param('scheduler')} {shown!r}: expected an address like tcp://HOST:PORT")
    if match["scheme"] not in SCHEMES:
        hint = " (that is the dashboard's protocol)" if match["scheme"] in ("http", "https") else ""
        raise InputError(
            f"{param('scheduler')} {shown}: a Dask scheduler speaks {', '.join(SCHEMES)}, "
            f"not {match['scheme']}{hint}; give tcp://HOST:PORT (port 8786 by default)"
        )
    if not 1 <= int(match["port"]) <= 65535:
        raise InputError(f"{param('scheduler')} {shown}: port {match['port']} is not in 1..65535")


class DaskCluster:
    """An existing Dask distributed cluster at ``address`` (``tcp://HOST:PORT``).

    Connecting fails within ``connect_timeout`` seconds with an :class:`InputError` when
    nothing answers; a cluster without workers, or whose workers run other versions of
    sins, numpy, pymunk or Python, is refused the same way. Nothing is submitted before.
    """

    def __init__(
        self,
        address: str,
        connect_timeout: float = CONNECT_TIMEOUT,
        worker_timeout: float = WORKER_TIMEOUT,
    ) -> None:
        check_address(address)
        from distributed import Client

        self.address = address
        try:
            self._client: Any = Client(address, timeout=connect_timeout, set_as_default=False)
        except (OSError, TimeoutError) as err:
            raise InputError(
                f"{param('scheduler')} {address}: no Dask scheduler answered within "
                f"{connect_timeout:g} s ({type(err).__name__}); start one with `dask scheduler` "
                "or check the address"
            ) from None
        try:
            self._client.wait_for_workers(1, timeout=worker_timeout)
        except (OSError, TimeoutError):
            self.close()
            raise InputError(
                f"{param('scheduler')} {address}: the scheduler has no workers (waited "
                f"{worker_timeout:g} s); start some with `dask worker {address}`"
            ) from None
        self._check_versions()

    def _check_versions(self) -> None:
        mine = _worker_versions()
        theirs: dict[str, dict[str, str]] = self._client.run(_worker_versions)
        for worker, versions in sorted(theirs.items()):
            bad = [
                f"{k} {versions.get(k)} (here {v})" for k, v in mine.items() if versions.get(k) != v
            ]
            if bad:
                self.close()
                raise InputError(
                    f"{param('scheduler')} {self.address}: worker {worker} runs {', '.join(bad)}; "
                    "results would not be reproducible — install the same versions there"
                )

    @property
    def slots(self) -> int:
        workers = self._client.scheduler_info().get("workers", {})
        return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))

    @property
    def description(self) -> str:
        workers = self._client.scheduler_info().get("workers", {})
        return f"dask {self.address}, {len(workers)} workers, {self.slots} threads"

    def imap_unordered(
        self,
        fn: Callable[..., R],
        tasks: Iterable[T],
        on_event: EventCallback | None = None,
    ) -> Iterator[R]:
        import uuid

        from distributed import Queue, as_completed

        client = self._client
        source = iter(tasks)
        inputs: dict[str, T] = {}
        window = 2 * self.slots
        events: Any = None
        extra: tuple[Any, ...] = ()
        if on_event is not None:
            name = f"sins-events-{uuid.uuid4().hex}"
            events = Queue(name, client=client)
            extra = (functools.partial(_dask_put, name),)

        def submit(n: int) -> list[Any]:
            futures = []
            for task in islice(source, n):
                future = client.submit(fn, task, *extra, pure=False)
                inputs[future.key] = task
                futures.append(future)
            return futures

        def drain() -> None:
            if events is None or on_event is None:
                return
            try:
                waiting = events.get(batch=True)
            except Exception as err:  # progress only: a lost scheduler is reported below
                if self._lost(err):
                    raise self._lost_failure() from None
                log.debug("sweep events unavailable: %s", err)
                return
            for event in waiting:
                on_event(event)

        def completed(queue: Any) -> Iterator[Any]:
            if events is None:
                yield from queue
                return
            while not queue.is_empty():
                if not queue.has_ready():
                    drain()
                    time.sleep(EVENT_PERIOD)
                    continue
                future = next(queue)
                drain()  # the task's events come before its result
                yield future

        queue = as_completed(submit(window), loop=client.loop)
        try:
            for future in completed(queue):
                task = inputs.pop(future.key)
                try:
                    result = future.result()
                except Exception as err:
                    if self._lost(err):
                        raise self._lost_failure() from None
                    raise TaskError(task, err) from err
                future.release()
                try:
                    for new in submit(1):
                        queue.add(new)
                except (OSError, TimeoutError) as err:
                    if self._lost(err):
                        raise self._lost_failure() from None
                    raise
                yield result
        finally:
            if inputs:
                with contextlib.suppress(Exception):
                    client.cancel(list(queue.futures))
            if events is not None:
                with contextlib.suppress(Exception):
                    events.close()

    def _lost(self, err: BaseException) -> bool:
        """Whether ``err`` means the scheduler went away (not that a learner failed)."""
        if getattr(err, "reason", None) == "scheduler-connection-lost":
            return True
        return getattr(self._client, "status", "running") != "running"

    def _lost_failure(self) -> RunFailure:
        return RunFailure(
            f"lost the connection to the Dask scheduler {self.address} (it stopped, or the "
            "network failed); finished learners are kept: rerun the same command to resume"
        )

    def close(self) -> None:
        client = getattr(self, "_client", None)
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
            self._client = None


def make_executor(workers: int | None, scheduler: str | None) -> LocalPool | DaskCluster:
    """The executor the options ask for: a Dask cluster with ``scheduler``, else a local
    pool of ``workers`` processes (default every core)."""
    if scheduler is not None and workers is not None:
        raise InputError(
            f"give {param('workers')} or {param('scheduler')}, not both (a cluster has its "
            "own workers)"
        )
    if scheduler is not None:
        return DaskCluster(scheduler)
    return LocalPool(workers)
