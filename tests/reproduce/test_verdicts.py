"""The verdict rule on hand-made cases (sins.reproduce.verdicts)."""

from __future__ import annotations

import pytest

from sins.reproduce import verdicts as v
from sins.reproduce.verdicts import Verdict


def test_same_sign_significant_and_paper_inside_the_interval_is_reproduced() -> None:
    assert v.signed_effect(-0.16, -0.15, (-0.20, -0.10), 0.001) is Verdict.REPRODUCED


def test_same_sign_significant_but_another_size_is_partly() -> None:
    assert v.signed_effect(-0.16, -0.03, (-0.04, -0.02), 1e-6) is Verdict.PARTLY


def test_significant_with_the_opposite_sign_is_reversed() -> None:
    assert v.signed_effect(-5.79, 3.5, (2.7, 4.4), 1e-9) is Verdict.REVERSED


def test_not_significant_is_not_reproduced_whatever_the_sign() -> None:
    assert v.signed_effect(-0.16, -0.15, (-0.40, 0.10), 0.2) is Verdict.NOT_REPRODUCED
    assert v.signed_effect(-0.16, 0.15, (-0.10, 0.40), 0.2) is Verdict.NOT_REPRODUCED


def test_the_significance_level_decides_at_the_boundary() -> None:
    assert v.signed_effect(1.0, 1.0, (0.5, 1.5), 0.05) is Verdict.NOT_REPRODUCED
    assert v.signed_effect(1.0, 1.0, (0.5, 1.5), 0.05, alpha=0.1) is Verdict.REPRODUCED


def test_a_claim_of_no_effect() -> None:
    assert v.no_effect(0.4) is Verdict.REPRODUCED
    assert v.no_effect(0.01) is Verdict.NOT_REPRODUCED


def test_a_choice_part_by_part() -> None:
    assert v.choice(("high", "stochastic"), ("high", "stochastic")) is Verdict.REPRODUCED
    assert v.choice(("high", "stochastic"), ("high", "select-best")) is Verdict.PARTLY
    assert v.choice(("high", "stochastic"), ("low", "select-best")) is Verdict.NOT_REPRODUCED


@pytest.mark.parametrize(
    "call",
    [
        lambda: v.signed_effect(float("nan"), 1.0, (0.0, 2.0), 0.01),
        lambda: v.signed_effect(1.0, 1.0, (0.0, float("inf")), 0.01),
        lambda: v.signed_effect(1.0, 1.0, (0.0, 2.0), 1.5),
        lambda: v.signed_effect(1.0, 1.0, (0.0, 2.0), 0.01, alpha=0.0),
        lambda: v.choice((), ()),
        lambda: v.choice(("a",), ("a", "b")),
        lambda: v.relative(1.0, 0.0),
        lambda: v.r2_interval(0.5, 5, 9),
    ],
)
def test_nonsense_is_refused(call) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError):
        call()


def test_r2_interval_contains_the_estimate_and_narrows_with_n() -> None:
    lo, hi = v.r2_interval(0.8, 480, 9)
    assert lo < 0.8 < hi
    lo2, hi2 = v.r2_interval(0.8, 60, 9)
    assert hi2 - lo2 > hi - lo


def test_the_rule_text_names_the_level() -> None:
    text = v.rule_text(0.01)
    assert "α = 0.01" in text and "99 %" in text
    for word in ("reproduced", "partly", "not reproduced", "reversed"):
        assert f"**{word}**" in text
