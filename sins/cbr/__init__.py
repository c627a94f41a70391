"""Continuous case-based reasoning (paper 4): the SINS learner.

* ``settings`` — ``SinsSettings``, the learner's ``learner:`` section (``kind: sins``);
* ``learner`` — ``SinsLearner``: Algorithm 1's learning and adaptation module, a
  :class:`sins.learners.Learner` of the reactive navigator;
* ``retrieve`` — the exhaustive sliding-window match as a pure array kernel
  (``retrieve``, ``similarity_matrix``);
* ``history`` — the environment history E;
* ``cycle`` — the cycle's steps in one compiled call per control interval, where they
  can be;
* ``learning`` — the learning rules (``update_stats``, ``outcome``, ``reinforce``,
  ``explore``, …); ``outcome`` and ``exploration`` — the rule objects built from the
  settings;
* ``library`` — ``CaseLibrary``, ``LibraryShape`` and the versioned ``.npz`` format;
* ``trace`` and ``summary`` — what a run's cycles and a library hold, for people.

Nothing of it is imported with the package: ``import sins.cbr.settings`` (which every
configuration reads) costs no compiled kernel. The configuration is, first: its learner
registry reads ``sins.cbr.settings``, which reads the configuration's base classes, so a
module of this package imported before the configuration would meet a half-made one.
"""

import sins.config  # noqa: F401  (see above)
