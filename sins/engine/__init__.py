"""The batched engine: many learners' trials advanced in lockstep in one process.

* :class:`LearnerJob` — one learner's job: a world, a configuration, a learner carried through
  ``trials`` trials seeded ``seed`` (what :func:`sins.agent.trials.iter_trials` takes).
* :func:`iter_lockstep` — every learner at once, one step for all of them per loop: each
  world's robots share one pymunk space (:class:`sins.sim.fleet.Fleet`), the sonar of all
  of them is one ray-casting call, the motor schemas one kernel call
  (:func:`sins.agent.navigator.schemas`), the bookkeeping one more
  (:func:`sins.agent.trial.arrive_kernel`). Learners see each interval as they do in
  :class:`sins.agent.trial.TrialRun`. A learner whose trial ends starts its next trial at once.

* :func:`kernels_cached`, :func:`compile_kernels` (``kernels``) — whether this machine has
  the compiled kernels in numba's cache, and compiling them all at once (before starting
  workers).

A learner's rows are identical to :func:`sins.agent.trials.iter_trials`' for the same seed,
whatever else runs beside it: the kernels are the scalar path's own, batches of one there.
"""

from sins.engine.kernels import compile_kernels, kernels_cached
from sins.engine.lanes import Lanes
from sins.engine.lockstep import MAX_BATCH, LearnerError, LearnerJob, iter_lockstep, run_lockstep

__all__ = [
    "MAX_BATCH",
    "Lanes",
    "LearnerError",
    "LearnerJob",
    "compile_kernels",
    "iter_lockstep",
    "kernels_cached",
    "run_lockstep",
]
