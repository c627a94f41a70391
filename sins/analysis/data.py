"""Loading ``trials.csv``, finding the factors that vary, and the per-cell medians.

The input contract (one tidy row per trial) is documented in ``docs/analysis.md``. A
*factor* is a configuration column that varies; a *cell* is one combination of factor
values; the response is the median ``time`` over the learners of a cell at each
``experience`` level (paper 5.2).
"""

from __future__ import annotations

import io
import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd

from sins.agent.trials import BOOKKEEPING_COLUMNS, GAIN_COLUMNS, OUTCOME_COLUMNS
from sins.analysis.notes import Notes
from sins.analysis.options import RESPONSES, AnalysisOptions
from sins.errors import InputError
from sins.fileio import read_regular_file

log = logging.getLogger(__name__)

TRIALS_FILE = "trials.csv"
MAX_TRIALS_CSV_BYTES = 1024 * 2**20
"""Largest ``trials.csv`` read (a sweep's largest, 1,000,000 trials, is about 400 MiB)."""

#: Columns that are measurements or bookkeeping, never factors: those of ``trials.csv``
#: (:class:`sins.agent.trials.TrialRow`; ``config_digest`` differs between every two
#: configurations, so it would alias the real factors) and a sweep's ``learner``, ``cell``.
MEASUREMENT_COLUMNS: frozenset[str] = frozenset(
    {"learner", "cell", *OUTCOME_COLUMNS, *BOOKKEEPING_COLUMNS}
)
#: Columns that record the starting gains: factors when they vary, unless another column
#: (a sweep's ``params.goal_gain``) already holds the same design.
RECORDED_GAINS: frozenset[str] = frozenset(GAIN_COLUMNS)
#: Columns every analysis needs.
REQUIRED_COLUMNS: tuple[str, ...] = ("experience", "time")
#: Factors that describe the world rather than the system: never optimised over.
DOMAIN_FACTORS: frozenset[str] = frozenset({"world", "clutter"})
EXPERIENCE = "experience"
RESPONSE = "time"

Kind = Literal["numeric", "categorical"]
Role = Literal["design", "domain", "experience"]

FIXED_MODES = frozenset({"fixed", "static"})
"""``mode`` values of trials with fixed gains: the learner's kind, and its name in
``trials.csv`` files written before the learner contract."""

LEGACY_MODES = {"learning": "sins", "static": "fixed"}
"""``mode`` values of files written before the learner contract, and the learner each
names now (a library continued across the change keeps one learner)."""

LEARNER_COLUMNS = frozenset({"max_cases", "max_case_size", "representation", "adaptation",
                             "reward"})
"""Columns of SINS' own settings: empty in the rows of other learners."""


@dataclass(frozen=True)
class Factor:
    """One varying column: its kind, its role and its observed levels (sorted)."""

    name: str
    kind: Kind
    role: Role
    levels: tuple[float, ...] | tuple[str, ...]

    @property
    def numeric(self) -> bool:
        """Whether the factor enters the model standardised (else as treatment-coded levels)."""
        return self.kind == "numeric"


@dataclass(frozen=True)
class Study:
    """Validated trials with their factors.

    ``trials`` has every input column plus ``learner`` (0 when absent) and ``cell`` (an int id
    of the factor combination). ``factors`` lists the varying non-experience factors in model
    order (numeric design, categorical design, numeric domain, categorical domain);
    ``constant`` maps the configuration columns that did not vary to their single value.
    """

    trials: pd.DataFrame
    factors: tuple[Factor, ...]
    experience: Factor
    constant: dict[str, object]
    source: Path
    response: str = RESPONSE

    @property
    def unit(self) -> str:
        """The response's unit (``"s"``, ``"m"``, or ``""`` for counts)."""
        return RESPONSES.get(self.response, "")

    @property
    def static(self) -> bool:
        """Whether every trial ran with fixed gains (no learning).

        True when the ``mode`` column is constantly ``fixed`` (``static`` in the files
        of sins before the learner contract), or, without a ``mode`` column, when the
        library never held a case (``n_cases`` is 0 throughout).
        """
        mode = self.constant.get("mode")
        if mode is not None and str(mode) != "":
            return str(mode).strip().lower() in FIXED_MODES
        if "mode" in self.trials.columns or "n_cases" not in self.trials.columns:
            return False
        cases = pd.to_numeric(self.trials["n_cases"], errors="coerce")
        return bool(cases.notna().all() and (cases == 0).all())

    @property
    def factor_names(self) -> list[str]:
        """Names of the non-experience factors, in model order."""
        return [f.name for f in self.factors]

    @property
    def all_factors(self) -> tuple[Factor, ...]:
        """The non-experience factors followed by experience."""
        return (*self.factors, self.experience)

    def factor(self, name: str) -> Factor:
        """The factor called ``name`` (experience included)."""
        for f in self.all_factors:
            if f.name == name:
                return f
        raise KeyError(name)

    @property
    def n_cells(self) -> int:
        """Number of distinct factor combinations."""
        return int(self.trials["cell"].nunique())

    @property
    def n_learners(self) -> int:
        """Number of distinct learners (a learner id is local to its cell)."""
        return int(self.trials.groupby(["cell", "learner"]).ngroups)


def load_trials(results_dir: Path) -> pd.DataFrame:
    """Read ``results_dir/trials.csv``; raise :class:`InputError` if it is absent or unreadable."""
    path = Path(results_dir) / TRIALS_FILE
    if not path.exists():
        raise InputError(
            f"no {TRIALS_FILE} in {results_dir}; give a results directory that `sins run` "
            "or `sins sweep` wrote (a run's or a sweep's output directory)"
        )
    # A regular file of bounded size only: a link to /dev/zero or a FIFO is refused.
    data = read_regular_file(path, f"a {TRIALS_FILE}", MAX_TRIALS_CSV_BYTES)
    try:
        frame = pd.read_csv(io.BytesIO(data))
    except pd.errors.EmptyDataError:
        raise InputError(f"{path} is empty; re-run the experiment that writes it") from None
    except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as err:
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(
            f"{path} is not a readable CSV ({first}); expected the one-row-per-trial CSV "
            "that `sins run` or `sins sweep` writes"
        ) from None
    if frame.empty:
        raise InputError(f"{path} has a header but no trials; run some trials first")
    _refuse_truncated(data, path)
    return frame


def _refuse_truncated(data: bytes, path: Path) -> None:
    """A file whose last line is cut short (a copy or a disk that stopped mid-write; sins
    writes its files whole) is refused as truncated, not read as empty values."""
    text = data.decode("utf-8", errors="replace")
    lines = text.splitlines()
    if len(lines) < 2:
        return
    import csv

    fields = len(next(csv.reader([lines[0]])))
    last = next(csv.reader([lines[-1]]), [])
    if not text.endswith("\n") or len(last) < fields:
        raise InputError(
            f"{path} is truncated: its last row (line {len(lines)}) is incomplete "
            f"({len(last)} of {fields} columns); restore the file, or rerun what writes it"
        )


def _setting_of_others(trials: pd.DataFrame, name: str) -> bool:
    """Whether ``name`` is one of SINS' setting columns, empty exactly in the rows of
    other learners (``mode`` not ``sins``)."""
    if name not in LEARNER_COLUMNS or "mode" not in trials.columns:
        return False
    empty = trials[name].isna().to_numpy()
    return bool(np.array_equal(empty, (trials["mode"] != "sins").to_numpy()))


def _integer_column(frame: pd.DataFrame, name: str, path: Path, minimum: int) -> pd.Series:
    values = pd.to_numeric(frame[name], errors="coerce")
    bad = values.isna() | ~np.isfinite(values) | (values != np.round(values)) | (values < minimum)
    if bad.any():
        rows = ", ".join(str(int(i) + 2) for i in np.flatnonzero(bad.to_numpy())[:5])
        raise InputError(
            f"{path}: column '{name}' must hold integers >= {minimum}; bad values on line(s) "
            f"{rows} — fix or drop those rows"
        )
    return values.astype(np.int64)


def _classify(name: str, series: pd.Series) -> Kind:
    if pd.api.types.is_bool_dtype(series):
        return "categorical"
    if pd.api.types.is_numeric_dtype(series):
        return "numeric"
    return "categorical"


def _levels(series: pd.Series, kind: Kind) -> tuple[float, ...] | tuple[str, ...]:
    if kind == "numeric":
        return tuple(float(v) for v in np.unique(series.to_numpy(dtype=float)))
    return tuple(sorted({str(v) for v in series}))


def _model_order(factors: Sequence[Factor], order: Sequence[str]) -> tuple[Factor, ...]:
    rank = {"design": 0, "domain": 1}
    kind_rank = {"numeric": 0, "categorical": 1}
    position = {name: i for i, name in enumerate(order)}
    return tuple(
        sorted(factors, key=lambda f: (rank[f.role], kind_rank[f.kind], position[f.name]))
    )


def describe_study(
    frame: pd.DataFrame,
    source: Path,
    options: AnalysisOptions | None = None,
    notes: Notes | None = None,
) -> Study:
    """Validate raw trials and identify factors and cells.

    Raises :class:`InputError` (one line: what is wrong, what would fix it) for missing
    required columns, bad values, a requested factor with one level, a single experience
    level, or a "factor" that varies within a learner's trials (a measurement).
    """
    options = options or AnalysisOptions()
    notes = notes if notes is not None else Notes()
    path = Path(source)
    response = options.response
    required = list(dict.fromkeys((EXPERIENCE, response)))
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise InputError(
            f"{path} has no column(s) {', '.join(repr(c) for c in missing)} (it has: "
            f"{', '.join(map(str, frame.columns))}); trials.csv needs one row per trial with "
            f"'experience' and the response '{response}'"
        )
    trials = frame.copy()
    if "mode" in trials.columns:
        legacy = trials["mode"].isin(list(LEGACY_MODES))
        if legacy.any():
            trials["mode"] = trials["mode"].replace(LEGACY_MODES)
            notes.add("data", f"{int(legacy.sum())} trial(s) of an older sins name their "
                      "learner 'learning' or 'static': read as 'sins' and 'fixed'.")
    trials[EXPERIENCE] = _integer_column(trials, EXPERIENCE, path, 1)
    values = pd.to_numeric(trials[response], errors="coerce")
    bad = values.isna() | ~np.isfinite(values) | (values < 0)
    if bad.any():
        rows = ", ".join(str(int(i) + 2) for i in np.flatnonzero(bad.to_numpy())[:5])
        hint = (" (the time limit on failure)" if response == RESPONSE else "")
        raise InputError(
            f"{path}: column '{response}' has {int(bad.sum())} empty, negative, infinite or "
            f"non-numeric value(s) (line(s) {rows}); every trial needs a {response}{hint}"
        )
    trials[response] = values.astype(float)
    if "learner" in trials.columns:
        trials["learner"] = _integer_column(trials, "learner", path, 0)
    else:
        trials["learner"] = 0
        notes.add("data", "trials.csv has no 'learner' column: treated as a single learner 0.")

    for name in options.ignore:
        if name not in trials.columns:
            raise InputError(f"ignore names column '{name}', which trials.csv does not have")
    if options.factors is not None:
        unknown = [c for c in options.factors if c not in trials.columns]
        if unknown:
            usable = ", ".join(str(c) for c in trials.columns if c not in MEASUREMENT_COLUMNS)
            raise InputError(
                f"requested factor(s) {', '.join(unknown)} are not columns of {path}; "
                f"choose from: {usable}"
            )
        candidates = [c for c in options.factors if c != EXPERIENCE]
    else:
        candidates = [
            str(c)
            for c in trials.columns
            if c not in MEASUREMENT_COLUMNS and c not in options.ignore
        ]

    factors: list[Factor] = []
    constant: dict[str, object] = {}
    for name in candidates:
        series = trials[name]
        if series.isna().all():
            constant[name] = ""
            continue
        if series.isna().any() and _setting_of_others(trials, name):
            if series.dropna().nunique() > 1:
                raise InputError(
                    f"{path}: '{name}' varies among SINS' trials and is empty in the other "
                    "learners' (a setting of SINS alone): analyse SINS' rows on their own"
                )
            notes.add("data", f"'{name}' is a setting of SINS alone (empty in the trials of "
                      "the other learners); it is not used as a factor.")
            constant[name] = series.dropna().iloc[0]
            continue
        if series.isna().any():
            if name in DOMAIN_FACTORS | RECORDED_GAINS and options.factors is None:
                # e.g. clutter is blank for hand-made worlds (the world column still says
                # which world a trial ran in), gains for rows of an older sins.
                notes.add("data", f"'{name}' is empty for {int(series.isna().sum())} trial(s); "
                          "it is not used as a factor.")
                continue
            rows = ", ".join(str(int(i) + 2) for i in np.flatnonzero(series.isna())[:5])
            raise InputError(
                f"{path}: factor column '{name}' has {int(series.isna().sum())} empty value(s) "
                f"(line(s) {rows}); fill them, or leave the column out of the analysis "
                "(AnalysisOptions.ignore)"
            )
        kind = _classify(name, series)
        if kind == "numeric":
            numbers = pd.to_numeric(series, errors="coerce").to_numpy(dtype=float)
            bad = ~np.isfinite(numbers)
            if bad.any():
                raise InputError(
                    f"{path}: factor column '{name}' has {int(bad.sum())} value(s) that are not "
                    f"finite numbers (e.g. {numbers[bad][0]:g}); fix them or pass it in ignore"
                )
        levels = _levels(series, kind)
        if len(levels) < 2:
            if options.factors is not None:
                raise InputError(
                    f"factor '{name}' has a single level ({levels[0]}); it cannot be analysed — "
                    "sweep it over at least two values or leave it out of factors"
                )
            constant[name] = levels[0]
            continue
        if kind == "categorical":
            trials[name] = series.astype(str)
        role: Role = "domain" if name in DOMAIN_FACTORS else "design"
        factors.append(Factor(name, kind, role, levels))
    if options.factors is None:
        factors = _drop_recorded_duplicates(trials, factors, notes)
    ordered = _model_order(factors, list(trials.columns))

    exp_levels = tuple(float(v) for v in np.unique(trials[EXPERIENCE].to_numpy()))
    if len(exp_levels) < 2:
        raise InputError(
            f"{path}: every trial has experience {int(exp_levels[0])}; the learning model needs "
            "at least two experience levels (three for the E² term) — run more trials per learner"
        )
    experience = Factor(EXPERIENCE, "numeric", "experience", exp_levels)

    names = [f.name for f in ordered]
    own = trials.groupby(names, sort=True).ngroup().astype(np.int64) if names else None
    given = pd.to_numeric(frame["cell"], errors="coerce") if "cell" in frame.columns else None
    if given is not None and given.notna().all() and _same_cells(given, own):
        trials["cell"] = given.astype(np.int64)  # the sweep's own numbering (cells.csv)
    else:
        if given is not None:
            notes.add("data", "the input column 'cell' does not match the factors' cells; "
                      "the analysis numbers its own.")
        trials["cell"] = own if own is not None else np.int64(0)
    _check_learner_sequences(trials, ordered, path, notes)
    log.debug("factors %s, %d cells", names, trials["cell"].nunique())
    return Study(trials, ordered, experience, constant, path, response)


def _same_cells(given: pd.Series, own: pd.Series | None) -> bool:
    """Whether the input's cell numbers group the trials as the factors do (one number
    per combination of factor levels, and back)."""
    if own is None:
        return bool(given.nunique() == 1)
    pairs = pd.DataFrame({"given": given.to_numpy(), "own": own.to_numpy()}).drop_duplicates()
    return bool(pairs["given"].is_unique and pairs["own"].is_unique)


def _same_partition(trials: pd.DataFrame, a: str, b: str) -> bool:
    """Whether columns ``a`` and ``b`` determine each other (one level of ``a`` for each
    level of ``b`` and back)."""
    pairs = trials[[a, b]].drop_duplicates()
    return bool(pairs[a].is_unique and pairs[b].is_unique)


def _drop_recorded_duplicates(
    trials: pd.DataFrame, factors: list[Factor], notes: Notes
) -> list[Factor]:
    """Factors without a recorded gain that another factor already spans (a sweep over
    ``params.goal_gain`` also varies the ``goal_gain`` record)."""
    kept = []
    for f in factors:
        twin = None
        if f.name in RECORDED_GAINS:
            twin = next(
                (
                    g.name
                    for g in factors
                    if g.name not in RECORDED_GAINS and _same_partition(trials, f.name, g.name)
                ),
                None,
            )
        if twin is not None:
            notes.add("data", f"'{f.name}' varies with the factor '{twin}'; only '{twin}' is used.")
            continue
        kept.append(f)
    return kept


def _check_learner_sequences(
    trials: pd.DataFrame, factors: Sequence[Factor], path: Path, notes: Notes
) -> None:
    per_learner = trials.groupby(["cell", "learner"])[EXPERIENCE].nunique()
    if float(per_learner.median()) < 2.0 and factors:
        suspects = sorted(factors, key=lambda f: -len(f.levels))
        raise InputError(
            f"{path}: most learners have a single experience level once cells are formed, so a "
            f"'factor' varies from trial to trial — likely '{suspects[0].name}' "
            f"({len(suspects[0].levels)} values); leave it out of the analysis "
            "(AnalysisOptions.ignore), or list the factors (AnalysisOptions.factors)"
        )
    dup = trials.duplicated(["cell", "learner", EXPERIENCE]).sum()
    if dup:
        notes.add(
            "data",
            f"{int(dup)} trial(s) repeat a (cell, learner, experience) triple; learner ids are "
            "assumed unique within a cell, so the mixed model merges them.",
        )


def cell_medians(study: Study) -> pd.DataFrame:
    """Per cell and experience level: ``median, mean, q1, q3, iqr, n`` of the response.

    Columns: ``cell``, the factor columns (model order), ``experience``, then the statistics.
    Quartiles use linear interpolation (R's type 7, ``quantile()``'s default). Sorted by
    cell then experience.
    """
    keys = ["cell", *study.factor_names, EXPERIENCE]
    grouped = study.trials.groupby(keys, sort=True)[study.response]
    out = grouped.agg(["median", "mean", "count"]).rename(columns={"count": "n"})
    out["q1"] = grouped.quantile(0.25)
    out["q3"] = grouped.quantile(0.75)
    out["iqr"] = out["q3"] - out["q1"]
    out = out.reset_index()[[*keys, "median", "mean", "q1", "q3", "iqr", "n"]]
    out["n"] = out["n"].astype(np.int64)
    return out


def censored_share(study: Study) -> tuple[float, int]:
    """Share of trials that did not reach the goal, and how many medians sit at a failure time.

    A median is "at a failure" when at least half of its learners failed, so the median is
    the time limit rather than a time to goal. Returns ``(nan, 0)`` without ``reached``.
    """
    trials = study.trials
    if "reached" not in trials.columns:
        return float("nan"), 0
    reached = trials["reached"].map(
        lambda v: str(v).strip().lower() in {"true", "1", "1.0", "yes"}
    ).astype(bool)
    failed = ~reached
    keys = ["cell", EXPERIENCE]
    share_failed = failed.groupby([trials[k] for k in keys]).mean()
    return float(failed.mean()), int((share_failed >= 0.5).sum())


def lowest_median(
    medians: pd.DataFrame, where: Mapping[str, object], experience: float
) -> pd.Series:
    """The observed cell with the lowest median: one row of :func:`cell_medians`' table.

    Only rows whose factor columns equal ``where`` (``{factor: value}``, empty for all) at
    the observed experience level nearest ``experience`` compete; ties go to the lowest
    cell id. This is data, not a model prediction.
    """
    rows = medians
    for name, value in where.items():
        rows = rows[rows[name] == value]
    levels = rows[EXPERIENCE].to_numpy(dtype=float)
    nearest = levels[int(np.argmin(np.abs(levels - float(experience))))]
    rows = rows[rows[EXPERIENCE] == nearest].sort_values(["median", "cell"], kind="stable")
    return rows.iloc[0]
