"""What an analysis computed, before anything is written: tables, fits and verdict inputs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from sins.analysis.data import Study
from sins.analysis.design import Standardisation
from sins.analysis.notes import Notes
from sins.analysis.ols import OLSFit
from sins.analysis.options import AnalysisOptions
from sins.analysis.surface import SurfacePoint

#: Every analysis the pipeline knows, in report order, with a one-line description.
ANALYSES: dict[str, str] = {
    "model": "the model (full second-order; the E + E² curve when only experience varies): "
    "coefficients, regression ANOVA, per-term ANOVA",
    "best_subsets": "best subsets (paper Table 1)",
    "diagnostics": "residual diagnostics (paper Fig. 5)",
    "surface": "response surface: stationary point, eigenvalues, constrained optimum",
    "dependence": "cluster-robust and mixed-model inference",
    "single_factor": "single-factor learning curves and their comparison",
    "categorical": "categorical study (paper 5.7)",
    "profiles": "learning curve and case profile (paper Figs. 6–7)",
}


@dataclass
class Outcome:
    """Everything :func:`sins.analysis.pipeline.run_analysis` produced.

    ``tables`` maps a CSV stem (``coefficients`` → ``coefficients.csv``) to its table, in
    report order; ``info`` holds JSON-ready scalars; ``skipped`` maps an analysis name of
    :data:`ANALYSES` to the reason it did not run. ``observed_best`` is parallel to
    ``surface_points``: the observed cell with the lowest median in each solved context
    (data, beside the model's predictions in the surface points).
    """

    study: Study
    options: AnalysisOptions
    medians: pd.DataFrame
    std: Standardisation
    fit: OLSFit
    model_kind: str
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    surface_points: list[SurfacePoint] = field(default_factory=list)
    contour_points: list[SurfacePoint] = field(default_factory=list)
    observed_best: list[dict[str, Any]] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)
    ran: list[str] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)
    notes: Notes = field(default_factory=Notes)
