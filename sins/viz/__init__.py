"""Pictures of runs: path plots, traces and worlds (``plots``), and the GIF of a trial
(``animation``).

* ``sins.viz.plots`` — ``plot_world``, ``plot_paths``, ``plot_trace``;
* ``sins.viz.animation`` — ``TraceRecorder`` (a step observer) and ``render_gif``.

The analysis' figures stay beside their data (``sins.analysis.plots``), as do the robot's
(``sins.robot.plots``).
"""
