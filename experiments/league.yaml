# sins compare experiments/league.yaml: does SINS beat what a researcher would use instead?
# Every arm learns on every family's judging worlds (3 learners per world × 30 trials);
# each is compared with SINS on its late trials, and every family's headroom is found
# offline on its development worlds (docs/league.md). --quick: minutes.
version: 1
seed: 1
trials: 30
learners: 3
time_limit: 300
early: 5
late: 10
reference: SINS
families:
- name: clutter15
  generate: {kind: clutter, clutter: 0.15}
  development: [1, 2, 3]
  judging: [101, 102, 103, 104]
- name: clutter25
  generate: {kind: clutter, clutter: 0.25}
  development: [1, 2, 3]
  judging: [101, 102, 103, 104]
- name: dense                      # the generator reaches no 30 % world with 1 m gaps
  generate: {kind: clutter, clutter: 0.30, min_gap: 0.8}
  development: [1, 2, 3]
  judging: [101, 102, 103, 104]
- name: narrow                     # gaps from 0.8 m: 12 cm more than the robot's width
  generate: {kind: clutter, clutter: 0.20, min_gap: 0.8}
  development: [1, 2, 3]
  judging: [101, 102, 103, 104]
- name: mixed                      # sparse start, a dense band, open field, a canyon
  generate: {kind: mixed}
  development: [1, 2, 3]
  judging: [101, 102, 103, 104]
- name: traps
  generate: {kind: traps}
  development: [1, 2, 3]
  judging: [101, 102, 103, 104]
- name: turtlebot3                 # the TurtleBot3 world's ROS map (worlds/maps/),
  worlds: [../worlds/turtlebot3.yaml] # driven by a TurtleBot3 Burger
  config: {preset: turtlebot3}
- name: barn                       # BARN's Gazebo worlds, the challenge's protocol; the
  worlds: [../worlds/barn/world_1.world, ../worlds/barn/world_111.world]  # default robot
  # (0.34 m radius, 0.5 m/s) is Jackal-sized and as fast as the baseline's max_vel_x
  time_limit: 100
  config: {trial: {goal_tolerance: 1.0}}
arms:
- {label: SINS, learner: sins}
- {label: SINS (paper), learner: sins, config: {preset: paper}}
- {label: SINS (directed), learner: sins, config: {preset: directed}}   # Momentum's step in the cases
- {label: Learning Momentum, learner: momentum}
- {label: TPE, learner: tpe}
- {label: CMA-ES, learner: cmaes}
- {label: fixed, learner: fixed}
headroom:                          # found offline on each family's development worlds
  tuned: {generations: 20, population: 8, episodes: 4}      # the best fixed gains
  policy: {generations: 40, population: 16, episodes: 4}    # gains = σ(W·x + b)
quick:
  trials: 10
  learners: 1
  judging: 2
  headroom:
    tuned: {generations: 3, population: 6, episodes: 2, evaluation: 4}
    policy: {generations: 3, population: 8, episodes: 2, evaluation: 4}
