"""``make bench-variants``: every learning variant tried while designing the default,
measured on the ``dev`` worlds. Results in ``benchmarks/variants.md``.

Each variant is a set of configuration overrides on the ``paper`` configuration (or the
default), run as 8 learners × 30 trials in each of the four ``dev`` worlds (15 %
clutter, seeds 201–204) — the worlds the variants were chosen on. The final choice is
judged on other worlds by ``make bench-learning``. Every row runs on the paper's three
schemas (:data:`THREE_SCHEMAS`: the rules were chosen before the avoid-past schema
existed). Runs are deterministic: the same command gives the same numbers, whatever the
worker count.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from benchmarks.learnlab import DEFAULT_GAINS, Arm, run_arm, world_set
from sins import __version__
from sins.fileio import atomic_write_text

ROOT = Path(__file__).resolve().parent.parent
P = {"preset": "paper"}
TRIAL = {**P, "learner.exploration": "trial"}
NEW = {**TRIAL, "learner.reward_prior": 1.0}
CAUTIOUS = {"preset": "cautious"}
TUNED = (0.3, 2.0, 0.5, 10.0)
THREE_SCHEMAS = {"navigator.avoid_past.gain": 0.0, "learner.stuck_window": 0}
"""The learner's rules were chosen on the paper's three schemas, before the avoid-past
schema and the default stuck outcome existed (docs/design.md): every row runs so, as it
was measured (rows that set ``stuck_window`` keep theirs)."""

# Variants of switches configuration version 4 removed are no longer here; their rows
# stay in ``variants.md`` as measured: confidence-scaled exploration steps
# (``explore_step``), the relative outcome (``good_outcome: expected``), probes
# (``probe_rate``, ``probe_step``) and pooled rewards (``reward_pooling``).

VARIANTS: list[tuple[str, dict[str, object], tuple[float, ...] | None, str]] = [
    ("paper", P, None, "the paper's rules as first implemented"),
    (
        "paper + optimistic prior 1.0",
        {**P, "learner.reward_prior": 1.0},
        None,
        "untried bins look best",
    ),
    (
        "paper + prior 1.0 + select-best",
        {**P, "learner.reward_prior": 1.0, "learner.adaptation": "select-best"},
        None,
        "",
    ),
    ("trial exploration", TRIAL, None, "explored outputs tried at once, kept only if good"),
    ("**trial + prior 1.0 (the default)**", NEW, None, "chosen"),
    (
        "default + new cases keep the gains in use",
        {**NEW, "learner.new_case_outputs": "current"},
        None,
        "",
    ),
    ("default + select-best", {**NEW, "learner.adaptation": "select-best"}, None, ""),
    (
        "default + commit only if better than expected",
        {**NEW, "learner.commit": "better"},
        None,
        "",
    ),
    ("default + explore after 2 bad intervals", {**NEW, "learner.explore_after": 2}, None, ""),
    (
        "default + explore after 2 + commit better",
        {**NEW, "learner.explore_after": 2, "learner.commit": "better"},
        None,
        "",
    ),
    ("default, max cases 10", {**NEW, "learner.max_cases": 10}, None, ""),
    ("default, max cases 5", {**NEW, "learner.max_cases": 5}, None, ""),
    (
        "default, max cases 1",
        {**NEW, "learner.max_cases": 1},
        None,
        "one case: all evidence pooled",
    ),
    ("paper, reset every trial", {**P, "learner.memory": "reset"}, None, "adaptation only"),
    ("default, started from the tuned gains", NEW, TUNED, "do no harm?"),
    (
        "default + new cases keep the gains, from the tuned gains",
        {**NEW, "learner.new_case_outputs": "current"},
        TUNED,
        "",
    ),
    ("paper, started from the tuned gains", P, TUNED, ""),
    ("cautious (new cases keep the gains, explore after 3, commit better)", CAUTIOUS, None, ""),
    ("cautious, started from the tuned gains", CAUTIOUS, TUNED, "do no harm"),
]
FIXED: list[tuple[str, tuple[float, ...], str]] = [
    ("fixed: default gains", DEFAULT_GAINS, ""),
    ("fixed: gains tuned on clutter15", TUNED, ""),
    ("fixed: SINS' late median gains", (0.32, 1.40, 0.36, 9.1), "what switching costs"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "variants.md")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--learners", type=int, default=8)
    args = parser.parse_args()
    worlds = world_set("dev")
    t0 = time.perf_counter()
    lines = [
        "# Learning variants (development worlds)",
        "",
        f"`make bench-variants`: sins {__version__}; {args.learners} learners × 30 trials in "
        f"each of the `dev` worlds (seeds {', '.join(str(w.seed) for w in worlds)}), root seed "
        f"{args.seed}. Medians pool {len(worlds) * args.learners * 5} trials. Times in "
        "simulated seconds, on the paper's three schemas (no avoid-past schema: the rules "
        "were chosen before it existed). The variants were chosen on these worlds; the default is "
        "judged on others in `learning.md`. With this many trials a difference under "
        "about 2.5 s between two rows is within the noise.",
        "",
        "| variant | overrides | trials 1–5 | trials 26–30 | late / early | reached | note |",
        "|---|---|---|---|---|---|---|",
    ]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [(n, Arm(n, {**THREE_SCHEMAS, **o}), g, note) for n, o, g, note in VARIANTS]
        rows += [(n, Arm(n, dict(THREE_SCHEMAS), fixed=True), g, note) for n, g, note in FIXED]
        for name, arm, gains, note in rows:
            print(f"running {name} …", flush=True)
            r = run_arm(
                pool,
                arm,
                worlds,
                learners=args.learners,
                trials=30,
                seed=args.seed,
                gains=gains,
            )
            early, late = r.early_late()
            over = ", ".join(f"`{k}={v}`" for k, v in arm.overrides.items()) or "—"
            if gains is not None and not arm.fixed:
                over += f", start gains {gains}"
            if arm.fixed:
                over = f"gains {tuple(round(g, 3) for g in gains or ())}"
            lines.append(
                f"| {name} | {over} | {early:.1f} | {late:.1f} | {late / early:.2f} | "
                f"{100 * r.reached.mean():.1f} % | {note} |"
            )
            print(lines[-1], flush=True)
    lines += ["", f"_{time.perf_counter() - t0:.0f} s on {args.workers} workers._", ""]
    atomic_write_text(args.out, "\n".join(lines))


if __name__ == "__main__":
    main()
