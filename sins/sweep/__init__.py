"""Batch experiments over a grid of configurations and worlds (paper 5.2).

Public names:

* ``run_sweep``, ``SweepSummary``, ``SweepProgress``, ``CellSummary``, ``WorkerStats``
  (``run``) — run or resume a sweep into a results directory;
* ``load_grid``, ``Grid``, ``Cell``, ``Factor``, ``GridFile`` (``grid``) — the grid file,
  validated; ``identity_diff``;
* ``GridWorld``, ``ClutterWorlds``, ``world_digest`` (``worlds``) — world files and
  generator specs;
* ``learner_seed``, ``cell_identity`` (``seeding``) — identity-based learner seeds;
* ``LearnerTask``, ``LearnerResult``, ``run_learner``, ``sweep_columns`` (``tasks``) — the
  one task function;
* ``Executor``, ``LocalPool``, ``DaskCluster``, ``make_executor`` (``executors``) — where
  tasks run;
* ``ResultsDir`` (``results``), ``cell_stats`` (``cells``), ``new_manifest``
  (``manifest``) — the results directory, ``cells.csv`` and ``manifest.json``.

The ``sins sweep`` command lives in ``sins.cli.sweep`` (``python -m sins.sweep`` runs it).

The format of grid files and results is documented in ``docs/sweep.md``.
"""

from sins.sweep.cells import cell_stats
from sins.sweep.execute import CellSummary, SweepProgress, SweepSummary, WorkerStats, run_sweep
from sins.sweep.executors import DaskCluster, Executor, LocalPool, make_executor
from sins.sweep.grid import Cell, Factor, Grid, GridFile, identity_diff, load_grid
from sins.sweep.manifest import new_manifest
from sins.sweep.results import ResultsDir
from sins.sweep.seeding import cell_identity, learner_seed
from sins.sweep.tasks import LearnerResult, LearnerTask, run_learner, sweep_columns
from sins.sweep.worlds import ClutterWorlds, GridWorld, world_digest

__all__ = [
    "Cell",
    "CellSummary",
    "ClutterWorlds",
    "DaskCluster",
    "Executor",
    "Factor",
    "Grid",
    "GridFile",
    "GridWorld",
    "LearnerResult",
    "LearnerTask",
    "LocalPool",
    "ResultsDir",
    "SweepProgress",
    "SweepSummary",
    "WorkerStats",
    "cell_identity",
    "cell_stats",
    "identity_diff",
    "learner_seed",
    "load_grid",
    "make_executor",
    "new_manifest",
    "run_learner",
    "run_sweep",
    "sweep_columns",
    "world_digest",
]
