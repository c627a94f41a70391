"""A family's headroom: the offline searches on its development worlds (the best fixed
gains, ``tuned``; the best situation-dependent policy, ``policy``;
:func:`sins.policy.search.train_policy`), each found once into
``DIR/headroom/FAMILY/KIND.npz`` and then an arm of the family like any other.

A search's file is written when it finishes and never replaced, so an interrupted league
trains again only what it had not finished, and a rerun trains nothing. Its arm names the
file by its absolute path (the configuration's ``learner.policy``): move a league's
directory only once it is finished.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from sins.config import SinsConfig, parse_model
from sins.league.suite import Arm, Family, Suite, slug

SEARCHES = {"tuned": ("fixed", "tuned (offline)"), "policy": ("linear", "policy (offline)")}
"""Each search: the policy file's kind and the label of its arm."""


def headroom_arms(
    suite: Suite,
    family: Family,
    out: Path,
    on_search: Callable[[str, int], None] | None = None,
) -> tuple[Arm, ...]:
    """The arms of ``family``'s offline searches, each trained first if its file is not in
    ``out`` yet (``on_search(name, generation)`` hears of its progress); none for a family
    without development worlds or a suite without ``headroom``."""
    if suite.headroom is None or not family.development:
        return ()
    from sins.policy.file import load_policy, save_policy
    from sins.policy.search import (
        Generation,
        SearchBudget,
        check_judging_worlds,
        train_policy,
    )

    config = parse_model(SinsConfig, suite.family_config(family), f"{family.name}")
    cache = out / "worlds" / ".generated"
    arms = []
    for name, (kind, label) in SEARCHES.items():
        budget = getattr(suite.headroom, name)
        if budget is None:
            continue
        path = (out / "headroom" / slug(family.name) / f"{name}.npz").resolve()
        if not path.exists():
            worlds = [recipe.build(cache).world for recipe in family.development]

            def told(generation: Generation, name: str = name) -> None:
                if on_search is not None:
                    on_search(name, generation.index)

            found = train_policy(
                worlds, kind=kind, budget=SearchBudget(**budget.model_dump()),
                seed=suite.seed, config=config, on_generation=told,
            )
            path.parent.mkdir(parents=True, exist_ok=True)
            save_policy(found.policy, path)
        check_judging_worlds(load_policy(path, kind), [w.world for w in family.judging])
        arms.append(Arm(label, {"learner": {"kind": name, "policy": str(path)}}))
    return tuple(arms)
