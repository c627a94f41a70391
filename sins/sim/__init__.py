"""Simulation: worlds, their generation, sonar ray casting and the pymunk robot body.

Public names: ``World``, ``load_world``, ``save_world``, ``world_to_yaml`` (``world``);
``generate_clutter``, ``generate_box_canyon``, ``generate_lab``, ``is_solvable``
(``generate``); ``generate_mixed`` (``mixed``); ``cast_rays`` (``sonar``); ``SimBody``
(``body``).
"""
