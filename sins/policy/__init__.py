"""Gains found offline: fixed gains and a situation-dependent policy, searched by CMA-ES.

The paper has no such learner (docs/policy.md): SINS tunes the navigator's four gains
on-line, from nothing, in the world it is in. What this package finds *offline*, with a
large budget of episodes on a family's development worlds, is the reference an on-line
learner is measured against — the headroom of a family (issue 28):

* **tuned** — one setting of the four gains for every step of every trial, the best
  CMA-ES finds (``learner: {kind: tuned, policy: FILE}``);
* **policy** — gains = σ(W·x + b) every control interval, where x are the interval's four
  SINS perception inputs (paper 4.1: Obstacle-Density, Absolute-Motion, Relative-Motion,
  Motion-Towards-Goal) and σ maps each gain onto its range (``learner: {kind: policy,
  policy: FILE}``). ``tuned`` is its special case W = 0.

Both are searched by :func:`sins.policy.search.train_policy` over episodes of
``sins/Navigation-v0``'s vector env (:mod:`sins.gym.vector`) and saved as one small
versioned file (:mod:`sins.policy.file`); ``sins policy train`` is its command.

Modules: ``settings`` (the two learners' ``learner:`` sections), ``linear`` (σ(W·x + b),
a pure function over arrays), ``file`` (the ``.npz`` format), ``learner``
(``PolicyLearner``, ``TunedGains``: :class:`sins.learners.Learner`), ``rollout``
(candidates' episodes in the vector env) and ``search`` (the CMA-ES loop and its budget).
Nothing is imported with the package; the search needs Gymnasium (``sins[gym]``), the
learners only numpy.
"""
