"""Learning variants for traps, on development worlds only (results: ``traps-variants.md``).

``python -m benchmarks.trap_variants --set canyons|dev|dev8|clutter-dev [--arm NAME …]
[--learners 3] [--trials 10]`` runs each arm (:data:`ARMS`, an avoid-past arm named
as :data:`PAST_ARM` says, or ``set:KEY=VALUE;…`` / ``fixed-set:KEY=VALUE;…@G_o,G_g,G_n,P_n``:
the current defaults with those dotted-path overrides, values read as YAML) as
``learners`` independent learners × ``trials`` trials in
every world of the set and prints, per arm, the success rate and median time (a failure
counts as the 300 s limit) of trials 1–2, 6–10 and all, and the success per world.

World sets, all for development (nothing here is judged; ``make bench-traps`` judges on
its own ``judge`` worlds, ``benchmarks/learning.md`` on its ``test`` clutter worlds):

* ``canyons`` — ``worlds/box-canyon.yaml`` and five hand-made traps without clutter
  (:func:`canyon_worlds`): box canyons 6 × 4, 7 × 5 (off the line), 9 × 3 and 5 × 6 m
  facing the start, and a 2.4 m wide dead-end corridor 9 m deep beside a wall;
* ``dev`` — the first four development worlds of ``make bench-traps``
  (``generate_traps`` seeds 401–404, named ``trap401`` …: traps in a row in 5 % clutter);
  ``dev8`` — all eight (401–408);
* ``clutter-dev`` — the 15 % clutter ``dev`` worlds of :mod:`benchmarks.learnlab`
  (seeds 201–204), to see what a trap variant costs in clutter; ``clutter-extra`` —
  eight more 15 % worlds (``generate_clutter`` seeds 601–608), for failures too rare to
  show in four.

Learners are seeded as in :mod:`benchmarks.learnlab` (common random numbers: every arm
sees the same trial seeds).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
import pydantic

from benchmarks.learnlab import ROOT, Arm, arm_seed, map_learners, parse_overrides
from benchmarks.learnlab import world_set as learnlab_worlds
from sins.sim.generate import generate_clutter
from sins.sim.traps import generate_traps
from sins.sim.world import World, load_world, world_from_dict

TRIALS = 10
SEED = 2026
WIDE = {"ranges.goal_gain": [0.0, 2.0], "ranges.noise_persistence": [1.0, 100.0]}
"""Ranges that can express an escape: goal gain down to 0, noise held up to 10 s."""
STUCK = {"learner.stuck_window": 10}
THREE_SCHEMAS = {"navigator.avoid_past.gain": 0.0, "learner.stuck_window": 0}
"""The defaults before the avoid-past schema: the paper's navigator, no stuck outcome."""


def _past(gain: float, radius: float, saturation: float, cell: float) -> dict[str, Any]:
    return {
        "navigator.avoid_past.gain": float(gain),
        "navigator.avoid_past.radius": float(radius),
        "navigator.avoid_past.saturation": float(saturation),
        "navigator.avoid_past.cell": float(cell),
    }


ARMS: dict[str, dict[str, Any]] = {
    "default": {},
    "paper": {"preset": "paper"},
    "wide": WIDE,
    "stuck5": {"learner.stuck_window": 5},
    "stuck10": STUCK,
    "stuck20": {"learner.stuck_window": 20},
    "stuck10reset": {**STUCK, "learner.memory": "reset"},
    "stuck10+wide": {**STUCK, **WIDE},
    "wide@1.0,1.0,1.0,100": WIDE,
    "cautious+wide@1.0,1.0,1.0,100": {"preset": "cautious", **WIDE},
    "fixed@1.0,1.0,1.0,100": WIDE,
    "fixed@1.0,0.5,1.0,20": {},
    "fixed@0.3,2.0,0.5,10": {},
}
"""Arms by name; ``fixed@G_o,G_g,G_n,P_n`` is the fixed navigator with those gains (and
the ranges of its overrides); ``NAME@G_o,…`` a learner started from them. Every arm runs
the paper's three schemas (the rows before the avoid-past schema existed were measured
so); :func:`arm_overrides` adds the arms with it. The arms of switches configuration
version 4 removed (``motion: best``, ``stuck_hold``, ``stuck_table``, ``reward_pooling``:
``best``, ``best+wide``, ``stuck10best``, ``stuck10+hold…``) are gone; their rows stay
in ``traps-variants.md`` as measured."""

PAST_ARM = re.compile(
    r"(?P<fixed>fixed-)?past-G(?P<g>[\d.]+)-r(?P<r>[\d.]+)-s(?P<s>[\d.]+)(?:-c(?P<c>[\d.]+))?"
    r"(?:-f(?P<f>[\d.]+))?"
    r"(?:\+(?P<base>\w+))?(?:@(?P<at>[\d.,]+))?"
)
"""Arms with the avoid-past schema (navigator.avoid_past; docs/design.md, "Traps"):
``past-G2-r4-s3`` is the default learner from before (``stuck_window`` 0) with gain 2,
radius 4 m, saturation 3 s (cell
0.5 m unless ``-cC``; fading within ``F`` m of the goal with ``-fF``, else not); ``+NAME``
on the base :data:`PAST_BASES` names;
``fixed-past-…@G_o,G_g,G_n,P_n`` the fixed navigator with those gains."""
PAST_BASES: dict[str, dict[str, Any]] = {
    "paper": {"preset": "paper"},
    "reset": {"learner.memory": "reset"},
    "momentum": {"learner.kind": "momentum"},
    "wide": WIDE,
    "cautious": {"preset": "cautious"},
    "stuck5": {"learner.stuck_window": 5},
    "stuck10": STUCK,
    "stuck20": {"learner.stuck_window": 20},
    "stuck10reset": {**STUCK, "learner.memory": "reset"},
    "frozen1": {"learner.memory": "frozen", "learner.freeze_after": 1},
}
"""Bases of the avoid-past arms (``+NAME``); ``momentum`` is Learning Momentum (which has
no ``stuck_window``). The bases of removed switches (``best``, ``stuck10best``,
``stuck10hold30``, ``stuck10hold30shared``) are gone."""


def arm_overrides(name: str) -> tuple[dict[str, Any], bool]:
    """The overrides of arm ``name`` and whether it is a fixed navigator."""
    if name in ARMS:
        return {**THREE_SCHEMAS, **ARMS[name]}, name.startswith("fixed@")
    if re.fullmatch(r"fixed@[\d.]+(,[\d.]+){3}", name):
        return dict(THREE_SCHEMAS), True
    if name.startswith(("set:", "fixed-set:")):
        return _set_arm(name), name.startswith("fixed-")
    m = PAST_ARM.fullmatch(name)
    if m is None:
        raise ValueError(f"unknown arm {name!r}")
    if m["fixed"] and not m["at"]:
        raise ValueError(f"{name!r}: a fixed-past arm needs its gains (@G_o,G_g,G_n,P_n)")
    if m["base"] and m["base"] not in PAST_BASES:
        raise ValueError(f"{name!r}: unknown base {m['base']!r}; known: {', '.join(PAST_BASES)}")
    past = _past(float(m["g"]), float(m["r"]), float(m["s"]), float(m["c"] or 0.5))
    past["navigator.avoid_past.goal_fade"] = float(m["f"] or 0.0)
    extra = PAST_BASES.get(m["base"] or "", {})
    # The default learner from before (stuck_window 0); another learner has no stuck window.
    base = extra if "learner.kind" in extra else {"learner.stuck_window": 0, **extra}
    return {**base, **past}, bool(m["fixed"])


def _set_arm(name: str) -> dict[str, Any]:
    """``set:KEY=VALUE;KEY=VALUE[@G_o,G_g,G_n,P_n]`` (``fixed-set:…@…``): the current
    defaults with those overrides (values read as YAML)."""
    try:
        overrides = parse_overrides(name.partition(":")[2].partition("@")[0], sep=";")
    except ValueError as error:
        raise ValueError(f"{name!r}: {error}") from None
    if name.startswith("fixed-") and "@" not in name:
        raise ValueError(f"{name!r}: a fixed arm needs its gains (@G_o,G_g,G_n,P_n)")
    try:
        Arm(name, overrides).config()
    except pydantic.ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ValueError(f"{name!r}: {where}: {first['msg']}") from None
    return overrides


def _canyon(name: str, width: float, depth: float, cx: float, bottom: float) -> World:
    half = width / 2
    wall = [[cx - half, bottom], [cx - half, bottom + depth]]
    wall += [[cx + half, bottom + depth], [cx + half, bottom]]
    return _world(name, [wall])


def _world(name: str, walls: list[list[list[float]]]) -> World:
    data = {
        "format": "sins-world",
        "version": 1,
        "units": "m",
        "meta": {"kind": "hand-trap"},
        "arena": {"width": 30.0, "height": 30.0},
        "start": [15.0, 3.0],
        "goal": [15.0, 27.0],
        "obstacles": [],
        "walls": walls,
    }
    return world_from_dict(data, name, name=name)


def canyon_worlds() -> list[World]:
    """The ``canyons`` set (start (15, 3), goal (15, 27) in a 30 × 30 m arena)."""
    corridor = [[[13.8, 9.0], [13.8, 18.0], [16.2, 18.0], [16.2, 9.0]], [[10.8, 8.0], [10.8, 14.0]]]
    return [
        load_world(ROOT / "worlds" / "box-canyon.yaml"),
        _canyon("c6x4", 6.0, 4.0, 15.0, 12.0),
        _canyon("c7x5off", 7.0, 5.0, 16.5, 12.0),
        _canyon("c9x3", 9.0, 3.0, 15.0, 13.0),
        _canyon("c5x6", 5.0, 6.0, 14.0, 11.0),
        _world("corridor", corridor),
    ]


def world_set(name: str) -> list[World]:
    if name == "canyons":
        return canyon_worlds()
    if name == "clutter-dev":
        return learnlab_worlds("dev")
    if name == "clutter-fresh":
        return [
            dataclasses.replace(generate_clutter(0.15, s, min_gap=1.0), name=f"clutter{s}")
            for s in range(701, 781)
        ]
    if name == "narrow-fresh":
        return [
            dataclasses.replace(generate_clutter(0.20, s, min_gap=1.0), name=f"narrow{s}")
            for s in range(801, 809)
        ]
    if name == "clutter-extra":
        # Named by seed (generate_clutter names every world "world").
        return [
            dataclasses.replace(generate_clutter(0.15, s, min_gap=1.0), name=f"clutter{s}")
            for s in range(601, 609)
        ]
    # Named by seed: learners are seeded by world name (and the results name worlds).
    seeds = range(401, 409) if name == "dev8" else range(401, 405)
    return [dataclasses.replace(generate_traps(s), name=f"trap{s}") for s in seeds]


def run(
    pool: ProcessPoolExecutor, name: str, worlds: list[World], learners: int, trials: int = TRIALS
) -> str:
    """One arm's line of results: success and median time of trials 1–2, 6–10 (when run)
    and all trials, the success per world over all trials, and the median time of each
    trial (1, 2, …) over every world and learner."""
    overrides, fixed = arm_overrides(name)
    start = name.partition("@")[2]
    gains = tuple(float(g) for g in start.split(",")) if start else None
    arm = Arm(name, overrides, fixed=fixed)
    tasks = [
        (arm, gains, w, arm_seed(SEED, w.name, i), trials) for w in worlds for i in range(learners)
    ]
    results = map_learners(pool, tasks)
    shape = (len(worlds), learners, trials)
    t = np.array([r["time"] for r in results]).reshape(shape)
    ok = np.array([r["reached"] for r in results]).reshape(shape)
    spans = [slice(0, 2), slice(5, 10), slice(None)] if trials >= 6 else [slice(0, 2), slice(None)]
    per_world = " ".join(f"{w.name}:{ok[i].mean():.0%}" for i, w in enumerate(worlds))
    rates = " | ".join(f"{ok[..., s].mean():.0%}" for s in spans[:-1])
    rates += f" | {ok.mean():.1%} ({int((~ok.astype(bool)).sum())} failed)"
    medians = " | ".join(f"{np.median(t[..., s]):.1f}" for s in spans)
    curve = " ".join(f"{np.median(t[..., k]):.0f}" for k in range(trials))
    return f"| {name} | {rates} | {medians} | {per_world} | {curve} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sets = ["canyons", "dev", "dev8", "clutter-dev", "clutter-extra", "clutter-fresh"]
    sets.append("narrow-fresh")
    parser.add_argument("--set", default="canyons", choices=sets)
    parser.add_argument("--trials", type=int, default=TRIALS)
    parser.add_argument(
        "--arm", action="append", default=[], help="an arm of ARMS, PAST_ARM, or set:K=V;…[@gains]"
    )
    parser.add_argument("--learners", type=int, default=3)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    for name in args.arm:
        try:
            arm_overrides(name)
        except ValueError as err:
            parser.error(str(err))
    worlds = world_set(args.set)
    cols = ["1–2", "6–10", "all"] if args.trials >= 6 else ["1–2", "all"]
    print(
        "| arm | "
        + " | ".join(f"success {c}" for c in cols)
        + " | "
        + " | ".join(f"median {c} (s)" for c in cols)
        + " | per world (all trials) | median per trial (s) |"
    )
    print("|---" * (3 + 2 * len(cols)) + "|")
    with ProcessPoolExecutor(args.workers) as pool:
        for name in args.arm or list(ARMS):
            t0 = time.perf_counter()
            line = run(pool, name, worlds, args.learners, args.trials)
            print(line, f"<!-- {time.perf_counter() - t0:.0f} s -->", flush=True)


if __name__ == "__main__":
    main()
