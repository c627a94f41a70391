"""The CBR cycles of a batch of SINS learners in one compiled call per step.

Alone, a SINS learner ends a control interval in one compiled call of its own
(:func:`sins.cbr.cycle.interval_end`), and the Python around it — passing ~50 arguments,
unpacking what it did into the learner's attributes — costs more than the cycle's
arithmetic. In lockstep many learners end an interval on the same step, so
:class:`LaneCycles` holds each lane's learner packed into arrays
(:meth:`~sins.cbr.learner.SinsLearner.lockstep_slot`) in a numba typed list, and
:func:`sins.cbr.cycle.interval_ends` runs the cycles of every lane due in one call, the
gains they install written straight into the lanes' arrays. A lane's learner is packed
when its trial begins and settled back (:meth:`~sins.cbr.learner.SinsLearner.lockstep_settle`)
when it ends, or around a cycle the kernel leaves to the learner (the library's first
case, a block of draws used up), which then runs as it does alone: the same functions in
the same order, so the same numbers (``tests/engine/test_engine_cycles.py``).
"""

from __future__ import annotations

from typing import Any, Protocol, cast

import numba
import numpy as np
from numba import typed
from numpy.typing import NDArray

from sins.agent.contract import Learner
from sins.agent.perception import Perceiver, PerceptionBatch
from sins.cbr import cycle


@numba.njit(cache=True)
def _new_slots(slot: Any, size: int) -> Any:  # pragma: no cover - compiled
    """A typed list of ``size`` entries, each ``slot`` (a typed list's methods compiled
    from Python are not cached: made here, they are, with this kernel)."""
    slots = typed.List()
    for _ in range(size):
        slots.append(slot)
    return slots


@numba.njit(cache=True)
def _put(slots: Any, lane: int, slot: Any) -> None:  # pragma: no cover - compiled
    """``slots[lane] = slot``, cached as :func:`_new_slots` is."""
    slots[lane] = slot


class Packable(Protocol):
    """A learner whose cycles :class:`LaneCycles` can run (SINS' learner)."""

    def lockstep_slot(self, perceiver: Perceiver) -> tuple[Any, ...] | None: ...

    def lockstep_settle(self, code: int = cycle.DONE) -> None: ...


class LaneCycles:
    """The packed learners of ``size`` lanes (see the module); a lane whose learner cannot
    be packed (not SINS, a trace, another slot type) is left to its learner."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.packed = np.zeros(size, dtype=np.bool_)
        """The lanes whose learner's cycles run here."""
        self._learners: list[Packable | None] = [None] * size
        self._slots: Any = None
        """A numba typed list of each lane's slot (made with the first: its type)."""
        self._type: Any = None
        self._kinds: dict[tuple[Any, ...], Any] = {}
        """Slot types by :meth:`_typeof`'s key."""
        self._held: list[tuple[Any, ...] | None] = [None] * size
        """The slot each lane's list entry holds (a learner packed again with the same
        arrays — its next trial — is not typed and stored again)."""
        self._lanes = np.arange(size, dtype=np.intp)
        self._status = np.zeros(size, dtype=np.int64)
        self.any = False
        """Whether any lane is packed."""

    def adopt(self, lane: int, learner: Learner, perceiver: Perceiver | None) -> bool:
        """Pack ``lane``'s learner, whose trial has begun with ``perceiver``; whether it
        was (a learner without ``lockstep_slot``, or that declines, runs its own cycles)."""
        if self.packed[lane]:
            raise RuntimeError(f"lane {lane}'s learner is packed already")
        if perceiver is None or not hasattr(learner, "lockstep_slot"):
            return False
        packable = cast(Packable, learner)
        slot = packable.lockstep_slot(perceiver)
        if slot is None:
            return False
        held = self._held[lane]
        if held is None or any(a is not b for a, b in zip(held, slot, strict=True)):
            kind = self._typeof(slot)  # not for its next trial: its arrays are the list's
            if self._slots is None:
                self._type = kind
                self._slots = _new_slots(slot, self.size)
            elif kind != self._type:  # e.g. another dtype: not one list; its own cycles
                packable.lockstep_settle()
                return False
            else:
                _put(self._slots, lane, slot)
            self._held[lane] = slot
        self._learners[lane] = packable
        self.packed[lane] = True
        self.any = True
        return True

    def _typeof(self, slot: tuple[Any, ...]) -> Any:
        """``numba.typeof(slot)``, looked up by what it depends on (each array's dtype,
        dimensions, layout and flags): a tenth of its cost, paid by each learner's first
        trial in a lane."""
        key = tuple(
            (a.dtype, a.ndim, a.flags.c_contiguous, a.flags.f_contiguous, a.flags.writeable,
             a.flags.aligned) if isinstance(a, np.ndarray) else numba.typeof(a)
            for a in slot
        )
        kind = self._kinds.get(key)
        if kind is None:
            kind = self._kinds[key] = numba.typeof(slot)
        return kind

    def release(self, lane: int, code: int = cycle.DONE) -> None:
        """Settle ``lane``'s learner back into its attributes (raising the error of a
        cycle that ended with ``code``, as the learner does alone); it is no longer packed."""
        if not self.packed[lane]:
            return
        learner = self._learners[lane]
        assert learner is not None
        self.packed[lane] = False
        self._learners[lane] = None
        self.any = bool(self.packed.any())
        learner.lockstep_settle(code)

    def release_all(self) -> None:
        """:meth:`release` every packed lane (a run that stops with trials under way
        leaves each learner its own, as of its last cycle)."""
        for lane in np.flatnonzero(self.packed).tolist():
            self.release(lane)

    def run(
        self,
        due: NDArray[np.intp],
        perception: PerceptionBatch,
        gains: NDArray[np.float64],
        persistence: NDArray[np.float64],
    ) -> NDArray[np.int64] | None:
        """The cycles of the packed lanes among ``due``, their gains into ``gains`` and
        ``persistence``. Returns ``None`` when that was every cycle due, else each due
        lane's code (a view, used before the next call): :data:`~sins.cbr.cycle.DONE`;
        :data:`~sins.cbr.cycle.SKIPPED`, a lane not packed or a cycle left to its learner
        (settle it first: :meth:`release`); another, a cycle that failed (:meth:`release`
        raises its error)."""
        status = self._status[: due.shape[0]]
        b = perception
        left = cycle.interval_ends(due, self.packed, self._slots, self._lanes, b.high, b.goal,
                                   b.start, b.last, b.sums, b.steps, b.unit_step, b.contacts,
                                   gains, persistence, status)
        return status if left else None
