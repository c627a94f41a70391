"""The league's statistics (issue 28): verdicts that agree with their numbers — a table
with a known effect and a known null gets *faster* and *no difference* — Holm's
correction across the table, intervals that resample worlds, and headroom shares."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sins.league.measures import headroom_share, holm, pairwise, summarise, verdict


def _worlds(rng: np.random.Generator, scale: float, n: int = 4) -> list[np.ndarray]:
    """Trial times of ``n`` worlds, each with its own typical time, times ``scale``."""
    return [scale * rng.normal(80 + 10 * w, 4.0, 30) for w in range(n)]


def test_a_known_effect_is_faster_a_known_null_no_difference_and_a_slowdown_slower() -> None:
    rng = np.random.default_rng(7)
    reference = np.concatenate(_worlds(rng, 1.0))
    faster = np.concatenate(_worlds(rng, 0.85))
    same = np.concatenate(_worlds(rng, 1.0))
    slower = np.concatenate(_worlds(rng, 1.2))
    table = pairwise([(reference, faster), (reference, same), (reference, slower)])
    assert [r.verdict for r in table] == ["faster", "no difference", "slower"]
    effect, null, slow = table
    assert effect.comparison.ratio == pytest.approx(0.85, abs=0.03)
    assert effect.comparison.ci[1] < 1.0 < slow.comparison.ci[0]
    assert null.comparison.ci[0] < 1.0 < null.comparison.ci[1]
    for row in table:  # the word is what the corrected p and the ratio say
        significant = row.p_holm < 0.05
        assert (row.verdict != "no difference") == significant
        if significant:
            assert (row.verdict == "faster") == (row.comparison.ratio < 1.0)


def test_holm_corrects_across_the_table_so_a_marginal_effect_among_many_is_no_difference() -> None:
    p = [0.01, 0.04, 0.03, 0.5]
    adjusted = holm(p)
    assert adjusted.tolist() == pytest.approx([0.04, 0.09, 0.09, 0.5])
    assert verdict(float(adjusted[1]), 0.9) == "no difference"
    assert verdict(0.04, 0.9) == "faster" and verdict(0.04, 1.1) == "slower"
    assert verdict(0.01, 1.0) == "no difference" and verdict(0.01, math.nan) == "no difference"
    assert holm([]).size == 0


def test_intervals_resample_worlds_deterministically_and_one_world_is_a_point() -> None:
    rng = np.random.default_rng(1)
    times = _worlds(rng, 1.0)
    reached = [t < 100 for t in times]
    a, b = summarise(times, reached, seed=3), summarise(times, reached, seed=3)
    assert a == b
    assert a.median_ci[0] < a.median < a.median_ci[1]
    assert a.median == pytest.approx(float(np.median(np.concatenate(times))))
    # worlds differ by 10 s each: the interval spans worlds, far wider than one world's
    lone = summarise(times[:1], reached[:1])
    assert lone.median_ci == (lone.median, lone.median) and lone.worlds == 1
    assert a.median_ci[1] - a.median_ci[0] > 5.0
    assert a.success_ci[0] <= a.success <= a.success_ci[1]
    with pytest.raises(ValueError, match="as many outcomes"):
        summarise([np.ones(3)], [np.ones(2, bool)])


def test_the_headroom_share_is_the_gap_closed() -> None:
    assert headroom_share(100.0, 100.0, 80.0) == 0.0
    assert headroom_share(100.0, 80.0, 80.0) == 1.0
    assert headroom_share(100.0, 90.0, 80.0) == 0.5
    assert headroom_share(100.0, 110.0, 80.0) == -0.5
    assert math.isnan(headroom_share(100.0, 90.0, 100.0))  # no gap: nothing to capture
    assert math.isnan(headroom_share(100.0, 90.0, 105.0))


def test_the_headroom_is_shared_only_where_the_policy_beats_the_start() -> None:
    """Shares of a gap within noise would be huge and meaningless (a 0.2 s gap makes a
    1 s difference 500 %): the league shows them only where the policy is faster than
    the start by the Mann–Whitney test."""
    import pandas as pd

    from sins.league.compare import _with_headroom
    from sins.league.suite import Arm, Family, Suite

    rng = np.random.default_rng(2)
    arms = (Arm("SINS", {"learner": "sins"}), Arm("fixed", {"learner": "fixed"}),
            Arm("policy", {"learner": {"kind": "policy"}}))

    def league(policy_scale: float) -> pd.DataFrame:
        family = Family("f", (), (), (), 300.0, {}, arms)
        suite = Suite(Path("s.yaml"), 0, 10, 3, 2, 5, "SINS", {}, (family,), arms, False)
        trials = pd.DataFrame([
            {"family": "f", "arm": a.label, "trial": t, "time": scale * rng.normal(90, 2)}
            for a, scale in zip(arms, (0.95, 1.0, policy_scale), strict=True)
            for t in range(1, 11) for _ in range(6)
        ])
        table = pd.DataFrame({"family": "f", "arm": [a.label for a in arms],
                              "late_median": [trials[(trials.arm == a.label) & (trials.trial > 5)]
                                              .time.median() for a in arms],
                              "headroom_share": math.nan})
        return _with_headroom(suite, table, trials).set_index("arm")["headroom_share"]

    real = league(0.8)
    assert real["policy"] == 1.0 and real["fixed"] == 0.0 and 0.0 < real["SINS"] < 1.0
    assert league(1.0).isna().all()  # no gap beyond noise: nothing to share


def test_the_headroom_is_the_faster_of_the_offline_arms() -> None:
    """The best fixed gains found offline beat the policy: the gap is to them (issue 29:
    the better of the best fixed setting and the best situation-dependent policy)."""
    import pandas as pd

    from sins.league.compare import _with_headroom
    from sins.league.suite import Arm, Family, Suite

    arms = (Arm("SINS", {"learner": "sins"}), Arm("fixed", {"learner": "fixed"}),
            Arm("policy (offline)", {"learner": {"kind": "policy"}}),
            Arm("tuned (offline)", {"learner": {"kind": "tuned"}}))
    family = Family("f", (), (), (), 300.0, {}, arms)
    suite = Suite(Path("s.yaml"), 0, 10, 3, 2, 5, "SINS", {}, (family,), arms, False)
    level = {"SINS": 85.0, "fixed": 100.0, "policy (offline)": 95.0, "tuned (offline)": 80.0}
    rng = np.random.default_rng(3)
    trials = pd.DataFrame([
        {"family": "f", "arm": label, "trial": t, "time": mean + rng.normal(0, 1)}
        for label, mean in level.items() for t in range(1, 11) for _ in range(6)
    ])
    table = pd.DataFrame({"family": "f", "arm": list(level),
                          "late_median": list(level.values()), "headroom_share": math.nan})
    shares = _with_headroom(suite, table, trials).set_index("arm")["headroom_share"]
    assert shares["tuned (offline)"] == 1.0 and shares["fixed"] == 0.0
    assert shares["SINS"] == 0.75 and shares["policy (offline)"] == 0.25
