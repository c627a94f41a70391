# A TurtleBot3 Burger instead of the paper's 0.68 m Denning robot, for the TurtleBot3
# world map shipped in worlds/maps/ (`sins run worlds/turtlebot3.yaml --config turtlebot3`):
# its footprint (138 x 178 mm, a 0.105 m circle) and its top speed (0.22 m/s), from
# ROBOTIS' specification. The learner's rules are the defaults. The paper's robot fits the
# map's 0.75 m gaps between pillars by about a centimetre and stalls there (docs/worlds.md).
version: 4
robot:
  radius: 0.105
  v_max: 0.22
