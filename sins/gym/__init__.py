"""SINS' navigation task as a Gymnasium environment: ``sins/Navigation-v0``.

``import sins.gym`` registers it, with its native vector env (:mod:`sins.gym.vector`;
``pip install sins[gym]``)::

    import gymnasium
    import sins.gym

    env = gymnasium.make("sins/Navigation-v0", world="worlds/clutter15.yaml")
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The task is the one :func:`sins.run_trials` runs, through the same trial loop
(:class:`sins.agent.trial.TrialRun`) on the same simulated robot; only who sets the gains
changes. One step is one control interval (SINS' ``learner.control_interval``, 1 s: the
interval at which SINS adapts them; the task takes SINS' settings from the configuration,
or SINS' defaults when it names another learner, :func:`sins.gym.env.task_settings`):

* **action** — the four schema gains ``obstacle_gain, goal_gain, noise_gain,
  noise_persistence`` normalised to ``Box(0, 1, (4,))`` by ``config.ranges`` (values
  outside [0, 1] are clipped), held for the whole interval;
* **observation** ``(6,)`` — the interval's SINS perception inputs
  (:mod:`sins.agent.perception`; with the default representation Obstacle-Density,
  Absolute-Motion, Relative-Motion, Motion-Towards-Goal, each in [0, 1]), then the goal's
  bearing (rad, [-π, π], odometry frame, counter-clockwise from +x) and distance (m,
  [0, arena diagonal]) from the robot's odometry at the interval's end;
* **reward** — 1 − ρ in [0, 1], with ρ the outcome the learner judges every interval by
  (``learner.alpha``·collisions + ``learner.beta``·shortfall of speed towards the goal,
  paper 4.3);
* **terminated** when the robot is within ``trial.goal_tolerance`` of the goal;
  **truncated** at ``trial.time_limit`` seconds of simulated time.

:class:`SinsPolicy` runs any learner (:class:`sins.SinsLearner`, :class:`sins.Momentum`,
:class:`sins.FixedGains`, :func:`sins.make_learner`) as the policy, so a learned policy can
be compared with SINS on the same episodes (``examples/gym_fixed_vs_learned.py``).
"""

from __future__ import annotations

import gymnasium

from sins.gym.env import NavigationEnv, SinsPolicy, interval_rho

ENV_ID = "sins/Navigation-v0"

__all__ = ["ENV_ID", "NavigationEnv", "SinsPolicy", "interval_rho"]

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="sins.gym.env:NavigationEnv",
        vector_entry_point="sins.gym.vector:NavigationVectorEnv",
    )
