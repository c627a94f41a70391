"""SINS — the Self-Improving Navigation System (Ram & Santamaria, 1997), as a toolkit.

Where each part of the paper lives:

* ``sins.navigator`` — the AuRA motor schemas (paper 3.1);
* ``sins.params`` — the four schema parameters, their ranges and normalisation;
* ``sins.body`` — the ``Body`` protocol (sense / act / clock) the agent drives;
* ``sins.sim`` — worlds, world generation, sonar ray casting and the pymunk body;
* ``sins.cbr`` — continuous case-based reasoning (paper 4);
* ``sins.agent`` — Algorithm 1: one trial of navigation with on-line tuning;
* ``sins.experiment`` — trials of one learner, results rows and ``trials.csv``;
* ``sins.sweep`` — batch experiments over a grid (paper 5.2);
* ``sins.analysis`` — regression / ANOVA reports (paper 5.3–5.7);
* ``sins.robot`` — an iRobot Create 2 over its serial Open Interface (paper 5.8);
* ``sins.cli`` — the ``sins`` command, a thin layer over the above.
"""

__version__ = "0.1.0"
