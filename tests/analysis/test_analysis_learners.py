"""``sins analyze`` on a folder of several learners (issue 28): the league's pairwise
table, each learner's late trials against SINS', with verdicts that agree with the
numbers."""

from __future__ import annotations

import numpy as np
import pandas as pd

from sins.analysis.learners import late_levels, learners_table


def _trials(scales: dict[str, float], experience: int = 9, learners: int = 5) -> pd.DataFrame:
    rng = np.random.default_rng(3)
    rows = [
        {"mode": mode, "learner": k, "experience": e,
         "time": scale * float(rng.normal(90.0, 3.0))}
        for mode, scale in scales.items()
        for k in range(learners)
        for e in range(1, experience + 1)
    ]
    return pd.DataFrame(rows)


def test_each_learner_is_compared_with_sins_on_its_late_trials() -> None:
    table = learners_table(_trials({"momentum": 1.0, "sins": 1.0, "fixed": 0.8, "tpe": 1.2}))
    assert table is not None
    assert table["learner"].tolist() == ["sins", "momentum", "fixed", "tpe"]  # reference first
    verdicts = dict(zip(table["learner"], table["verdict"], strict=True))
    assert verdicts == {"sins": "reference", "momentum": "no difference", "fixed": "faster",
                        "tpe": "slower"}
    assert table.attrs["late_from"] == 7 and (table["late_trials"] == 15).all()
    fixed = table[table["learner"] == "fixed"].iloc[0]
    assert fixed["ratio_hi"] < 1.0 and fixed["p_holm"] >= fixed["p"]


def test_one_learner_has_no_table_and_late_is_the_last_third() -> None:
    assert learners_table(_trials({"sins": 1.0})) is None
    assert learners_table(_trials({"sins": 1.0}).drop(columns="mode")) is None
    assert late_levels(pd.Series([1, 2, 3, 4, 5, 6, 7, 8, 9, 10])) == 8
    assert late_levels(pd.Series([1, 2])) == 2
