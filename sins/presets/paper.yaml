# The paper's algorithm (Ram & Santamaria 1997, sections 3-4) with the readings
# documented in docs/design.md, as the project first implemented it. Every learning
# key is written out, so this configuration does not move when the defaults do.
# Use it with `sins run --config paper`, or `preset: paper` in a config or grid base.
version: 4
learner:
  kind: sins
  max_cases: 20
  max_case_size: 10
  representation: high
  adaptation: stochastic
  reward: external
  control_interval: 1.0
  history_depth: 20
  alpha: 0.5
  beta: 1.0
  learning_rate: 0.9
  temperature: 0.1
  reward_bins: 8
  reward_prior: 0.5
  reward_rate: 0.3
  good_threshold: 0.5
  stuck_window: 0
  obstacle_density_radius: 2.0
  exploration: case
  commit: good
  explore_after: 1
  momentum: "off"
  momentum_sum: one
  new_case_outputs: random
  memory: learn
  freeze_after: 0
navigator:
  # The paper's three schemas: no avoid-past memory (docs/design.md, "Traps").
  noise: true
  avoid_past:
    gain: 0.0
