# Study 1 (paper 5.2–5.4): max cases C × max case size S × experience E on the 15 % world.
# 16 cells × 5 learners × 30 trials = 2,400 trials. Run: sins sweep experiments/study1.yaml
version: 2
worlds:
  - ../worlds/clutter15.yaml
factors:
  learner.max_cases: [10, 20, 40, 80]
  learner.max_case_size: [5, 10, 15, 20]
learners: 5
trials: 30
seed: 1
time_limit: 300
