"""Statistical analysis of experiment results (paper 5.3–5.7): ``sins analyze DIR``.

Entry point:

* :func:`analyze` — ``DIR/trials.csv`` in, ``report.md`` + CSVs + PNGs + ``report.json``
  out; returns an :class:`AnalysisResult`. :class:`AnalysisOptions` holds the knobs.
* :func:`run_analysis` — the same computation on a :class:`~sins.analysis.data.Study`
  without writing files (for notebooks), returning an
  :class:`~sins.analysis.result.Outcome`.

Modules, one concept each:

* ``data`` — ``load_trials``, ``describe_study`` (factors, cells), ``cell_medians``;
* ``design`` — ``standardise``, model terms (``second_order_terms``, ``curve_terms``),
  ``ModelSpec`` (design matrices with stable column names), ``aliased_columns``;
* ``ols`` — ``fit_ols``, ``coefficient_table``, ``regression_anova``, ``term_anova``,
  ``nested_f_test``, ``predict``;
* ``subsets`` — ``all_subsets``, ``best_subsets`` (R ``leaps`` conventions),
  ``is_hierarchical``;
* ``diagnostics`` — ``run_diagnostics`` (Breusch–Pagan, Shapiro–Wilk, Durbin–Watson,
  lag-1 autocorrelation), ``residual_summary``;
* ``surface`` — ``quadratic_form``, ``canonical``, ``classify``, ``box_minimum``,
  ``stationary_law`` (R ``rsm`` conventions);
* ``dependence`` — ``dependence_table`` (cluster-robust and mixed-model inference);
* ``single`` — ``single_factor_fits``, ``compare_curves``;
* ``categorical`` — ``categorical_tests``, ``combination_table``;
* ``profiles`` — ``learning_curve``, ``case_profile``;
* ``natural`` — ``natural_coefficients`` (the fit in original units);
* ``summary`` — ``summary_items`` (the plain-language summary); ``verdicts`` — the
  plain-words readings; ``markdown`` — formatting and escaping (``text``, ``name``,
  ``csv_safe``);
* ``plots`` — the PNG figures; ``report`` — writing the outputs; ``terminal`` — rich output;
* ``synthetic`` — ``make_study1``, ``make_study2``, ``make_single_run``: trials from known
  models, for tests and benchmarks.
"""

from sins.analysis.options import AnalysisOptions
from sins.analysis.pipeline import AnalysisResult, analyze, run_analysis
from sins.analysis.result import Outcome

__all__ = ["AnalysisOptions", "AnalysisResult", "Outcome", "analyze", "run_analysis"]
