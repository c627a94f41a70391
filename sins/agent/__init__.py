"""The agent: the reactive navigator, what it senses, and the loop that drives it (paper 3,
Algorithm 1) — everything a learner tunes, and nothing of how it learns.

* ``body`` — the ``Body`` protocol (sense / act / clock) and the ``Percept``;
* ``params`` — the four schema parameters, their ranges and normalisation;
* ``navigator`` — the AuRA motor schemas (paper 3.1) and their noise directions;
* ``avoid_past`` — the fourth schema's memory of places, and the dead ends a learner keeps;
* ``perception`` — a control interval's sensor values as the J = 4 inputs (paper 4.1);
* ``contract`` — the learner contract: what the trial loop drives, and ``IntervalSpec``;
* ``intervals`` — the loop's control intervals, for every learner at once;
* ``trial`` — one trial of Algorithm 1 over any body (``TrialRun``, ``run_trial``);
* ``trials`` — trials of one learner, their rows and ``trials.csv``.
"""
