"""SINS — the Self-Improving Navigation System (Ram & Santamaria, 1997), as a toolkit.

The public API (``sins.__all__``; everything else is private and may change)::

    import sins
    world = sins.load_world("worlds/clutter15.yaml")
    config = sins.Config()                     # or sins.load_config("paper" | path)
    learner = sins.make_learner(config)        # config.learner: SINS, an empty library
    records = sins.run_trials(world, learner, trials=5, seed=1)
    learner.library.save("lib.npz")
    sins.analyze(records)                      # the analysis, without files

* ``load_world``, ``World`` — world files;
* ``import_map`` — a ROS ``map_server`` occupancy-grid map as a world;
* ``import_barn`` — a BARN Challenge world (Gazebo ``.world``) as a world;
* ``Config``, ``load_config`` — the run configuration (defaults, YAML files, presets);
* ``make_learner`` — the learner a configuration names (``learner: {kind: …}``);
* ``SinsLearner``, ``Momentum``, ``FixedGains`` — SINS, Learning Momentum (the lineage's
  on-line gain adjustment, no library) and the non-learning navigator at
  ``config.params``: the registered learners (``sins.learners``);
* ``CaseLibrary`` — a learner's cases, ``.save(path)`` / ``CaseLibrary.load(path)``;
* ``run_trials``, ``TrialRow``, ``BodyFactory`` — trials of one learner, one row each;
* ``analyze`` — regression / ANOVA of trials (paper 5.3–5.7), in memory;
* ``compare`` — the league (``sins compare``): learners across world families;
* ``InputError`` — what every bad input raises, with one line saying what to fix.

``import sins.gym`` registers the Gymnasium environment ``sins/Navigation-v0``
(``pip install sins[gym]``). The names above are imported on first use, so ``import
sins`` itself is instantaneous. See docs/api.md.

Where each part of the paper lives:

* ``sins.agent`` — the agent: the ``Body`` protocol, the four schema parameters, the AuRA
  motor schemas (paper 3.1) and the avoid-past memory, perception (paper 4.1), the
  learner contract and its control intervals, and the trial loop of Algorithm 1
  (``agent.trial``: one trial; ``agent.trials``: trials of one learner, ``trials.csv``);
* ``sins.config`` — the run configuration: schema, presets, identity, upgrades;
* ``sins.learners`` — the registry of learners, and fixed gains;
* ``sins.cbr`` — continuous case-based reasoning (paper 4): the SINS learner;
* ``sins.momentum`` — Learning Momentum, the lineage's learner beside SINS;
* ``sins.tuners`` — black-box tuners of the four gains (TPE, CMA-ES), a setting per trial;
* ``sins.policy`` — gains found offline (fixed, or σ(W·x + b) by situation) by CMA-ES;
* ``sins.league`` — the league (``sins compare``): every learner across world families;
* ``sins.sim`` — worlds, world generation, sonar ray casting and the pymunk body;
* ``sins.maps`` — occupancy-grid maps (ROS ``map_server``) and BARN's Gazebo worlds
  imported as worlds, and the BARN Challenge's metric;
* ``sins.engine`` — the batched engine: many learners' trials in lockstep;
* ``sins.gym`` — the Gymnasium environment and its native vector env;
* ``sins.runner`` — what ``sins run`` does: locks, the case library, resumable outputs;
* ``sins.sweep`` — batch experiments over a grid (paper 5.2);
* ``sins.analysis`` — regression / ANOVA reports (paper 5.3–5.7);
* ``sins.robot`` — an iRobot Create 2 over its serial Open Interface (paper 5.8);
* ``sins.viz`` — plots of worlds, paths and traces, and the animation of a trial;
* ``sins.cli`` — the ``sins`` command, a thin layer over the above.
"""

from __future__ import annotations

__version__ = "0.1.0"

TYPE_CHECKING = False  # not `typing.TYPE_CHECKING`: importing typing would double the cost
if TYPE_CHECKING:
    from typing import Any

    from sins.api import (
        BodyFactory,
        CaseLibrary,
        Config,
        FixedGains,
        InputError,
        Momentum,
        SinsLearner,
        TrialRow,
        World,
        analyze,
        compare,
        import_barn,
        import_map,
        load_config,
        load_world,
        make_learner,
        run_trials,
    )

__all__ = [
    "BodyFactory",
    "CaseLibrary",
    "Config",
    "FixedGains",
    "InputError",
    "Momentum",
    "SinsLearner",
    "TrialRow",
    "World",
    "__version__",
    "analyze",
    "compare",
    "import_barn",
    "import_map",
    "load_config",
    "load_world",
    "make_learner",
    "run_trials",
]


def __getattr__(name: str) -> Any:
    # The API pulls in numpy, pydantic and pymunk; load it when a name is first used,
    # so that `import sins.<module>` and `sins --help` do not pay for it.
    if name in __all__:
        from sins import api

        value = getattr(api, name)
        globals()[name] = value
        return value
    if name == "Learner":  # the name of SINS' learner before the learner contract
        import warnings

        warnings.warn(
            "sins.Learner is now sins.SinsLearner (sins.make_learner(config) builds the "
            "learner a configuration names)",
            DeprecationWarning,
            stacklevel=2,
        )
        from sins import api

        globals()[name] = api.SinsLearner  # warned once
        return api.SinsLearner
    raise AttributeError(f"module 'sins' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__} - {"TYPE_CHECKING"})
