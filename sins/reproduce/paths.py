"""Fig. 2 of the paper, on our world: the path of the fixed navigator with its default
gains beside the paths of one SINS learner on its first and last trial.

The learner here is one more learner of study 1's world and configuration (its own
seed), run in this process: a handful of trials whose paths the sweep does not keep.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from sins.fileio import atomic_write_text
from sins.reproduce.plan import ROOT_SEED, TIME_LIMIT, Plan, Stage

PATHS_SEED = ROOT_SEED + 1000


def run_paths(plan: Plan, stage: Stage, out: Path, study1: Any) -> Any:
    """Run the fixed and the learned navigator on study 1's world; save their paths."""
    from sins.agent.trials import iter_trials
    from sins.cbr.learner import SinsLearner
    from sins.config import SinsConfig, parse_model, resolve_preset
    from sins.learners.fixed import FixedGains
    from sins.reproduce.plan import StageResult
    from sins.sim.world import load_world

    worlds = sorted((study1.directory / "worlds").glob("*.yaml"))
    world = load_world(worlds[0])
    config = parse_model(SinsConfig, resolve_preset(dict(plan.base), "plan"), "plan")
    config = config.model_copy(update={
        "trial": config.trial.model_copy(update={"time_limit": TIME_LIMIT})})
    fixed = next(iter_trials(world, config, FixedGains(config), trials=1, seed=PATHS_SEED))
    learned = list(iter_trials(world, config, SinsLearner(config), trials=plan.size.trials,
                               seed=PATHS_SEED))
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    arrays: dict[str, np.ndarray] = {}
    for label, record in [("fixed default gains", fixed), ("SINS, trial 1", learned[0]),
                          (f"SINS, trial {len(learned)}", learned[-1])]:
        r = record.result
        rows.append({"navigator": label, "experience": record.experience, "time": r.time,
                     "reached": r.reached, "collisions": r.collisions,
                     "path_length": r.path_length})
        arrays[label] = r.path
    table = pd.DataFrame(rows)
    atomic_write_text(out / "trials.csv", table.to_csv(index=False))
    return StageResult(stage, out, table, extra={"world": world, "paths": arrays})
