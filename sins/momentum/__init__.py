"""Learning Momentum: the lineage's on-line gain adjustment, a learner beside SINS.

Learning Momentum (LM) was introduced by Clark, Arkin & Ram, "Learning momentum: on-line
performance enhancement for reactive systems", ICRA 1992 (Georgia Tech report
GIT-CC-91/37), and carried into MissionLab by Lee & Arkin, "Learning Momentum:
Integration and Experimentation", ICRA 2001 (also Lee & Arkin, "Adaptive multi-robot
behavior via learning momentum", IROS 2003). Its rule, in those papers' words: if you
are doing well, keep doing what you are doing and try it a bit more; if not, try
something a little different. Every control interval the robot

1. **identifies its situation** from a short history of its own motion
   (:mod:`sins.momentum.situation`): no movement, progress towards the goal, no
   progress with obstacles near, no progress without obstacles near;
2. **moves each gain** by a random amount from that situation's row of a *delta table*
   (:mod:`sins.momentum.rules`), clamped to the gain's limits (``config.ranges``).

The change accumulates — the "momentum": stuck for a few intervals, the noise gain keeps
growing until the robot moves. Lee & Arkin give two tables that differ in the situation
"no progress with obstacles": **ballooning** pushes obstacles away (larger sphere of
influence and obstacle gain: out of box canyons), **squeezing** minds them less (smaller
sphere: between close obstacles).

Where this implementation chooses (docs/design.md, *Learning Momentum*): the four gains
are SINS' (the sphere of influence is not tuned, so the strategies act on the obstacle
gain); deltas are fractions of each gain's range, so one table serves any ranges; the
numbers of the tables are this project's, in the papers' pattern, not copied from them;
each trial starts from ``params`` (LM adapts within a trial and keeps nothing between
trials: no case library).


Modules: ``settings`` (``MomentumSettings``, ``learner: {kind: momentum}``), ``situation``,
``rules`` (the delta tables) and ``learner`` (``MomentumLearner``, a
:class:`sins.learners.Learner`). Nothing is imported with the package.
"""
