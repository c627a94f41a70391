# Study 1, second experiment (paper 5.5): one configuration (the paper's optimum near
# E = 20: 43 cases of size 11) on a fixed randomly generated 20 % world.
version: 2
worlds:
  - ../worlds/clutter20.yaml
base:
  learner: {max_cases: 43, max_case_size: 11}
learners: 5
trials: 30
seed: 1
time_limit: 300
