# A quick check that sweeps work: 2 cells × 2 learners × 3 trials, short trials.
# sins sweep experiments/smoke.yaml   (a few seconds; results in out/smoke)
version: 2
worlds:
  - ../worlds/clutter15.yaml
factors:
  learner.max_cases: [10, 40]
learners: 2
trials: 3
seed: 1
time_limit: 200
