"""The knobs of an analysis, parsed once into a frozen object.

Every default is the convention documented in ``docs/analysis.md``; the defaults reproduce
what R's ``leaps`` and ``rsm`` print for the same model.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from sins.errors import InputError

#: Trial columns that can be the response (``--response``), with their units.
RESPONSES: dict[str, str] = {
    "time": "s",
    "path_length": "m",
    "collisions": "",
    "virtual_collisions": "",
}


@dataclass(frozen=True)
class AnalysisOptions:
    """Options for :func:`sins.analysis.analyze`.

    * ``alpha`` — significance level for confidence intervals, tests and verdicts.
    * ``ridge_tol`` — an eigenvalue of the quadratic form whose magnitude is below
      ``ridge_tol × max |eigenvalue|`` counts as zero (a ridge). 0.1 is ``rsm::canonical``'s
      default threshold.
    * ``max_subset_terms`` — best subsets enumerates all ``2^m − 1`` subsets of the ``m``
      candidate terms; above this many terms it is skipped (and the report says so).
    * ``surface_experience`` — experience levels (original units, trials) at which the
      response surface is solved; default: the lowest, middle and highest observed level.
    * ``categorical_experience`` — experience level at which categorical combinations are
      compared; default: the middle observed level.
    * ``factors`` — use exactly these columns as factors (besides ``experience``) instead of
      every non-measurement column that varies.
    * ``ignore`` — columns never to treat as factors.
    * ``plots`` — write the PNG figures.
    * ``mixed_model`` — fit the per-trial mixed model (the slowest step).
    * ``response`` — the trial column modelled (its median per cell and experience level):
      one of :data:`RESPONSES`.
    * ``min_residual_df`` — below this many residual degrees of freedom the fit is
      (nearly) exact: the report warns, and the residual diagnostics and interval bands,
      which would be degenerate, are skipped.
    """

    alpha: float = 0.05
    ridge_tol: float = 0.1
    max_subset_terms: int = 15
    surface_experience: tuple[float, ...] | None = None
    categorical_experience: float | None = None
    factors: tuple[str, ...] | None = None
    ignore: tuple[str, ...] = ()
    plots: bool = True
    mixed_model: bool = True
    response: str = "time"
    min_residual_df: int = 3

    def __post_init__(self) -> None:
        if not 0.0 < self.alpha < 1.0:
            raise InputError(f"alpha must be in (0, 1), got {self.alpha}; use e.g. 0.05")
        if not 0.0 <= self.ridge_tol < 1.0:
            raise InputError(f"ridge_tol must be in [0, 1), got {self.ridge_tol}; use e.g. 0.1")
        if not 1 <= self.max_subset_terms <= 20:
            raise InputError(
                f"max_subset_terms must be between 1 and 20, got {self.max_subset_terms}"
            )
        if self.response not in RESPONSES:
            raise InputError(
                f"response must be one of {', '.join(RESPONSES)}, got {self.response!r}"
            )
        if not 1 <= self.min_residual_df <= 100:
            raise InputError(
                f"min_residual_df must be between 1 and 100, got {self.min_residual_df}"
            )
        if self.surface_experience is not None and not self.surface_experience:
            raise InputError("surface_experience is empty; give at least one experience level")

    def to_json(self) -> dict[str, Any]:
        """The options as a JSON-ready dict (tuples become lists)."""
        out = asdict(self)
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
        return out
