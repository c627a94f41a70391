"""Occupancy-grid maps in the ROS ``map_server`` format, and the Gazebo worlds of the
BARN Challenge, imported as sins worlds.

* :mod:`sins.maps.ros` — the map YAML and its image, read as ``map_server`` reads them,
  into an :class:`~sins.maps.ros.OccupancyMap` (free / occupied / unknown cells);
* :mod:`sins.maps.geometry` — blocked cells into as few axis-aligned walls as it takes;
* :mod:`sins.maps.importer` — a map, a start and a goal into a validated
  :class:`sins.sim.world.World` (``sins world import``, ``sins.import_map``);
* :mod:`sins.maps.plot` — an imported world drawn over its map image;
* :mod:`sins.maps.gazebo` — the static cylinders of a Gazebo world file (SDF), read safely;
* :mod:`sins.maps.barn` — a BARN world's cylinders, the challenge's start and goal, as a
  validated world (``sins world import FILE.world``, ``sins.import_barn``);
* :mod:`sins.maps.barn_metric` — the challenge's optimal time of a world and score of a run.

See docs/worlds.md.
"""
