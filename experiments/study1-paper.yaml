# Study 1 (paper 5.2-5.4) with the paper's learning rules (`--config paper`), for the
# side-by-side with the default configuration in benchmarks/learning.md.
# 16 cells x 5 learners x 30 trials = 2,400 trials. Run: sins sweep experiments/study1-paper.yaml
version: 2
base:
  preset: paper
worlds:
  - ../worlds/clutter15.yaml
factors:
  learner.max_cases: [10, 20, 40, 80]
  learner.max_case_size: [5, 10, 15, 20]
learners: 5
trials: 30
seed: 1
time_limit: 300
