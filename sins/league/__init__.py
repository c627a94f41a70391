"""The league (``sins compare``): learners across world families, each arm against a
reference, and the share of each family's headroom an arm captures.

* :func:`~sins.league.suite.load_suite` — a suite file (families, arms, trials),
  validated before anything runs;
* :func:`~sins.league.compare.run_compare` — every arm on every family's judging worlds,
  as resumable sweeps, then ``league.csv``, ``report.md`` and the figures;
* :mod:`sins.league.measures` — the statistics: intervals over worlds, Mann–Whitney with
  Holm's correction, the Hodges–Lehmann ratio, verdicts, headroom shares.
"""

from sins.league.compare import CompareProgress, LeagueResult, run_compare
from sins.league.suite import Suite, load_suite

__all__ = ["CompareProgress", "LeagueResult", "Suite", "load_suite", "run_compare"]
