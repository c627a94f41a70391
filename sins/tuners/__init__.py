"""Black-box tuners: the four gains tuned across trials, each trial one evaluation of one
setting — what a researcher would use instead of SINS without knowing anything of robots.

* ``tpe`` — Optuna's Tree-structured Parzen Estimator (Bergstra et al., NeurIPS 2011;
  Akiba et al., KDD 2019), :class:`~sins.tuners.learner.TpeTuner`;
* ``cmaes`` — CMA-ES (Hansen & Ostermeier 2001; the ``cma`` package),
  :class:`~sins.tuners.learner.CmaesTuner`.

A tuner sets one fixed setting of the four gains for a whole trial (it never decides
within one), hears the trial's time (the time limit for a trial that did not reach the
goal) and proposes the next setting. Its first trial runs the configuration's ``params``
(TPE's first evaluation, CMA-ES' initial mean), so a run shows how far it gets from
where it started.

What it holds is the history of settings tried and their times
(:class:`~sins.tuners.evaluations.TunerHistory`): the optimiser is rebuilt from it before
every proposal, so a tuner saved after any trial (``sins run --library``, a sweep's
checkpoint) continues exactly as if it had never stopped, and the same seed gives the
same settings.

Modules: ``settings`` (``TpeSettings``, ``CmaesSettings``), ``evaluations`` (the
history and its file) and ``learner``. Nothing is imported with the package (Optuna is
imported by the first TPE proposal).
"""
